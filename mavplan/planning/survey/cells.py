"""Boustrophedon cells from the lanes: a cell is a run of lanes on consecutive lines, one per
line, each joined to the next through the flyable region and to nothing else.

Sweeping across the lanes, the slice of the region is one lane per connected piece; a cell
ends where the slices split or merge (an obstacle begins or ends, the boundary turns back) -
Choset's boustrophedon decomposition, taken at the lanes themselves. Every cell is monotone
across the lanes, so flying its lanes back and forth covers it with one short turn between
each lane and the next.

Two lanes on neighbouring lines are joined when one connected part of the flyable region
between their lines touches both: the strips between every pair of lines are cut from the
region in one intersection, and a spatial index finds the lanes each part touches.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from mavplan.planning.survey.lanes import Lanes

TOUCH_M = 1e-6  # a lane on a strip's edge touches the strip's part within this


@dataclass(frozen=True)
class Cell:
    slices: tuple[int, ...]  # slice indices (mavplan.planning.survey.slices), on consecutive lines in order across


def lane_links(lanes: Lanes, flyable) -> list[tuple[int, int]]:
    """(lane on line k, lane on line k + 1) pairs joined through the region between the lines."""
    if len(lanes.offsets) < 2 or not len(lanes):
        return []
    frame = lanes.frame
    ac = frame.to_frame(shapely.get_coordinates(flyable))
    lo, hi = float(ac[:, 0].min()) - 1.0, float(ac[:, 0].max()) + 1.0
    c = lanes.offsets
    corners = np.stack([np.c_[np.full(len(c) - 1, lo), c[:-1]], np.c_[np.full(len(c) - 1, hi), c[:-1]],
                        np.c_[np.full(len(c) - 1, hi), c[1:]], np.c_[np.full(len(c) - 1, lo), c[1:]]], axis=1)
    strips = shapely.polygons(frame.to_local(corners.reshape(-1, 2)).reshape(-1, 4, 2))
    parts, strip_of = shapely.get_parts(shapely.intersection(strips, flyable), return_index=True)
    keep = shapely.get_type_id(parts) == 3
    parts, strip_of = parts[keep], strip_of[keep]
    if not len(parts):
        return []
    tree = shapely.STRtree(lanes.segments())
    part_idx, lane_idx = tree.query(parts, predicate="dwithin", distance=TOUCH_M)
    line = lanes.line[lane_idx]
    strip = strip_of[part_idx]
    below = line == strip  # the lane is on the strip's lower line
    above = line == strip + 1
    pairs: set[tuple[int, int]] = set()
    by_part: dict[int, tuple[list[int], list[int]]] = {}
    for p, lane, lower, upper in zip(part_idx, lane_idx, below, above):
        if lower or upper:
            by_part.setdefault(int(p), ([], []))[0 if lower else 1].append(int(lane))
    for lows, highs in by_part.values():
        pairs.update((a, b) for a in lows for b in highs)
    return sorted(pairs)


def decompose(lanes: Lanes, flyable, slice_of: np.ndarray | None = None, count: int | None = None) -> list[Cell]:
    """The cells: runs of slices (``slice_of[piece]``; without: one slice per piece) joined one
    to one, in the order of their first slice."""
    if slice_of is None:
        slice_of, count = np.arange(len(lanes)), len(lanes)
    links = {(int(slice_of[a]), int(slice_of[b])) for a, b in lane_links(lanes, flyable)}
    succ: dict[int, list[int]] = {}
    pred: dict[int, list[int]] = {}
    for a, b in sorted(links):
        if a != b:
            succ.setdefault(a, []).append(b)
            pred.setdefault(b, []).append(a)
    nxt = {a: bs[0] for a, bs in succ.items() if len(bs) == 1 and len(pred.get(bs[0], ())) == 1}
    has_prev = set(nxt.values())
    cells = []
    for first in range(int(count)):
        if first in has_prev:
            continue
        run = [first]
        while run[-1] in nxt:
            run.append(nxt[run[-1]])
        cells.append(Cell(tuple(run)))
    return cells


__all__ = ["Cell", "decompose", "lane_links"]
