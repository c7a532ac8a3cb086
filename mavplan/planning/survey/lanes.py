"""Lanes: parallel lines at the survey's spacing laid across the target, cut by the flyable
region into straight pieces, all in one vectorised intersection.

A lane frame turns a compass heading into two axes: ``along`` the lanes and ``across`` them.
The lines sit at across = c0 + k x spacing, centred on the target's extent across the lanes,
so that the outermost lanes are at most half a spacing inside its edges and their swaths
reach them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely

MIN_LANE_M = 0.01  # shorter pieces (a line grazing a corner) are no lanes
END_INSET_M = 1e-3  # lane ends are pulled this far inside the flyable region: strictly free
# An extent at most this many spacings over a whole number of them takes no extra line: a part
# of a polygon as wide as five lanes, its corners rounded, is flown in five (the sliver left is
# a hundredth of a spacing wide)
EXTENT_SLACK_SPACINGS = 0.01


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
    """The lane pieces of one layout: ``line[i]`` the line each is on (0, 1, ... across; a fill
    lane off the lines, -1 - k, has its own across value ``extra[k]``), ``a0[i] < a1[i]`` its ends
    along, ``c[i]`` its across value; sorted by line, then along (the fill lanes last)."""

    frame: LaneFrame
    spacing: float
    offsets: np.ndarray  # across value of every line
    line: np.ndarray
    a0: np.ndarray
    a1: np.ndarray
    extra: np.ndarray = field(default_factory=lambda: np.zeros(0))  # across values of the fill lanes

    @property
    def c(self) -> np.ndarray:
        on = self.line >= 0
        out = np.empty(len(self.line))
        out[on] = self.offsets[self.line[on]]
        out[~on] = self.extra[-1 - self.line[~on]]
        return out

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
    """Across values of the lines: ceil(extent / spacing) of them (less EXTENT_SLACK_SPACINGS),
    centred on the target."""
    ac = frame.to_frame(shapely.get_coordinates(target))
    lo, hi = float(ac[:, 1].min()), float(ac[:, 1].max())
    n = max(1, math.ceil((hi - lo) / spacing - EXTENT_SLACK_SPACINGS))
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


def make_room(lanes: Lanes, reach, need: float) -> Lanes:
    """The lanes shortened where an end has less than ``need`` metres of free space straight on
    beyond it (a plane's turnaround and the turn after it; ``reach(a, b)``: how far from a[i]
    towards b[i] the free space reaches, mavplan.planning.survey.tours.free_reach); lanes left
    shorter than MIN_LANE_M are dropped."""
    if need <= 0 or not len(lanes):
        return lanes
    a, b = lanes.all_ends()
    u = lanes.frame.along
    back = np.hypot(*(reach(a, a - need * u) - a).T)
    ahead = np.hypot(*(reach(b, b + need * u) - b).T)
    a0 = lanes.a0 + np.maximum(0.0, need - back)
    a1 = lanes.a1 - np.maximum(0.0, need - ahead)
    keep = a1 - a0 > MIN_LANE_M
    return Lanes(lanes.frame, lanes.spacing, lanes.offsets, lanes.line[keep], a0[keep], a1[keep], lanes.extra)


def fill_lanes(lanes: Lanes, flyable, uncovered, min_m2: float) -> Lanes:
    """The lanes with a short lane added in each gap the lines leave of at least ``min_m2``
    (beside an obstacle, where the next line is cut by it): along the middle of the gap, across
    its extent along the lanes, where that is flyable (else a quarter of the way in from either
    side), kept where it covers at least ``min_m2`` of the gap."""
    import shapely

    parts = [p for p in shapely.get_parts(uncovered) if p.area >= min_m2]
    if not parts:
        return lanes
    frame, half = lanes.frame, lanes.spacing / 2
    new_c, new_a0, new_a1 = [], [], []
    for part in parts:
        ac = frame.to_frame(shapely.get_coordinates(part))
        (a_lo, c_lo), (a_hi, c_hi) = ac.min(axis=0), ac.max(axis=0)
        best = None
        for c in (0.5 * (c_lo + c_hi), 0.75 * c_lo + 0.25 * c_hi, 0.25 * c_lo + 0.75 * c_hi):
            line = shapely.linestrings(frame.to_local(np.array([[a_lo, c], [a_hi, c]])))
            pieces = [g for g in shapely.get_parts(shapely.intersection(line, flyable))
                      if g.geom_type == "LineString" and g.length > MIN_LANE_M]
            if not pieces:
                continue
            gained = float(shapely.intersection(part, shapely.union_all(shapely.buffer(pieces, half))).area)
            if best is None or gained > best[0]:
                best = (gained, c, pieces)
        if best is None or best[0] < min_m2:
            continue
        for g in best[2]:
            along = frame.to_frame(np.asarray(g.coords))[:, 0]
            new_c.append(best[1])
            new_a0.append(float(along.min()) + END_INSET_M)
            new_a1.append(float(along.max()) - END_INSET_M)
    if not new_c:
        return lanes
    k = len(lanes.extra)
    ids = -1 - (k + np.arange(len(new_c)))
    return Lanes(frame, lanes.spacing, lanes.offsets, np.r_[lanes.line, ids].astype(int), np.r_[lanes.a0, new_a0],
                 np.r_[lanes.a1, new_a1], np.r_[lanes.extra, new_c])


__all__ = ["LaneFrame", "Lanes", "lay_lanes", "fill_lanes", "make_room", "line_offsets", "MIN_LANE_M"]
