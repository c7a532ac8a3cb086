"""Lanes: parallel lines at the survey's spacing laid across the target, cut by the flyable
region into straight pieces, all in one vectorised intersection.

A lane frame turns a compass heading into two axes: ``along`` the lanes and ``across`` them.
The lines sit at across = c0 + k x spacing, centred on the target's extent across the lanes,
so that the outermost lanes are at most half a spacing inside its edges and their swaths
reach them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

MIN_LANE_M = 0.01  # shorter pieces (a line grazing a corner) are no lanes
END_INSET_M = 1e-3  # lane ends are pulled this far inside the flyable region: strictly free


@dataclass(frozen=True)
class LaneFrame:
    """Axes for lanes along a compass heading (degrees, 0 north, clockwise)."""

    heading_deg: float

    @property
    def along(self) -> np.ndarray:
        h = math.radians(self.heading_deg)
        return np.array([math.sin(h), math.cos(h)])

    @property
    def across(self) -> np.ndarray:
        a = self.along
        return np.array([a[1], -a[0]])

    def to_frame(self, xy: np.ndarray) -> np.ndarray:
        """Local metres -> (along, across)."""
        xy = np.asarray(xy, float).reshape(-1, 2)
        return np.c_[xy @ self.along, xy @ self.across]

    def to_local(self, ac: np.ndarray) -> np.ndarray:
        ac = np.asarray(ac, float).reshape(-1, 2)
        return ac[:, :1] * self.along + ac[:, 1:] * self.across


@dataclass
class Lanes:
    """The lane pieces of one layout: ``line[i]`` the line each is on (0, 1, ... across),
    ``a0[i] < a1[i]`` its ends along, ``c[i]`` its across value; sorted by line, then along."""

    frame: LaneFrame
    spacing: float
    offsets: np.ndarray  # across value of every line
    line: np.ndarray
    a0: np.ndarray
    a1: np.ndarray

    @property
    def c(self) -> np.ndarray:
        return self.offsets[self.line]

    def __len__(self) -> int:
        return len(self.line)

    @property
    def lengths(self) -> np.ndarray:
        return self.a1 - self.a0

    def ends(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Local metres of lane i's two ends (its a0 end, its a1 end)."""
        pts = self.frame.to_local(np.array([[self.a0[i], self.c[i]], [self.a1[i], self.c[i]]]))
        return pts[0], pts[1]

    def all_ends(self) -> tuple[np.ndarray, np.ndarray]:
        """(M, 2) local metres of every lane's a0 end, and of its a1 end."""
        return (self.frame.to_local(np.c_[self.a0, self.c]), self.frame.to_local(np.c_[self.a1, self.c]))

    def segments(self) -> np.ndarray:
        """Every lane as a shapely LineString (local metres)."""
        a, b = self.all_ends()
        return shapely.linestrings(np.stack([a, b], axis=1)) if len(a) else np.empty(0, dtype=object)


def line_offsets(target, frame: LaneFrame, spacing: float) -> np.ndarray:
    """Across values of the lines: ceil(extent / spacing) of them, centred on the target."""
    ac = frame.to_frame(shapely.get_coordinates(target))
    lo, hi = float(ac[:, 1].min()), float(ac[:, 1].max())
    n = max(1, math.ceil((hi - lo) / spacing - 1e-9))
    return lo + 0.5 * ((hi - lo) - (n - 1) * spacing) + spacing * np.arange(n)


def lay_lanes(target, flyable, frame: LaneFrame, spacing: float) -> Lanes:
    """The lane pieces: every line across ``target`` cut by ``flyable`` (one shapely call)."""
    offsets = line_offsets(target, frame, spacing)
    ac = frame.to_frame(shapely.get_coordinates(flyable))
    lo, hi = float(ac[:, 0].min()) - 1.0, float(ac[:, 0].max()) + 1.0
    starts = frame.to_local(np.c_[np.full(len(offsets), lo), offsets])
    ends = frame.to_local(np.c_[np.full(len(offsets), hi), offsets])
    lines = shapely.linestrings(np.stack([starts, ends], axis=1))
    cut = shapely.line_merge(shapely.intersection(lines, flyable))
    parts, which = shapely.get_parts(cut, return_index=True)
    keep = (shapely.get_type_id(parts) == 1) & (shapely.length(parts) > MIN_LANE_M)
    parts, which = parts[keep], which[keep]
    if not len(parts):
        return Lanes(frame, spacing, offsets, np.zeros(0, int), np.zeros(0), np.zeros(0))
    first = frame.to_frame(shapely.get_coordinates(shapely.get_point(parts, 0)))[:, 0]
    last = frame.to_frame(shapely.get_coordinates(shapely.get_point(parts, -1)))[:, 0]
    a0, a1 = np.minimum(first, last) + END_INSET_M, np.maximum(first, last) - END_INSET_M
    order = np.lexsort((a0, which))
    return Lanes(frame, spacing, offsets, which[order].astype(int), a0[order], a1[order])


__all__ = ["LaneFrame", "Lanes", "lay_lanes", "line_offsets", "MIN_LANE_M"]
