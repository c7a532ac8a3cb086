"""The lane angle for ``angle: auto``: the heading, among the directions of the polygon's edges
and a sweep every SWEEP_DEG degrees, whose layout costs least in lanes flown, turns and cells.

Each candidate is laid out and decomposed for real (a few milliseconds each); its cost is the
length of its lanes, a turn between neighbouring lanes (one spacing each), TURN_S seconds of
flight for every lane end (the vehicle slows, stops and speeds up again there), and
CELL_SPACINGS spacings for every cell (a transit between cells, and the turns that do not fit
a cell's shape), and UNCOVERED_WEIGHT times the lane length it would take to cover what its
lanes leave uncovered (lanes a degree off an edge leave a wedge along it). Ties go to an edge's
direction.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from mavplan.planning.survey.cells import decompose
from mavplan.planning.survey.lanes import LaneFrame, lay_lanes

SWEEP_DEG = 10.0
TURN_S = 4.0
CELL_SPACINGS = 4.0
EDGE_MIN_SPACINGS = 1.0  # edges shorter than this many spacings give no candidate
SAME_DEG = 1.0
UNCOVERED_WEIGHT = 4.0  # ground left uncovered counts as this many times the lane length it would take


def candidate_headings(polygon, spacing: float) -> list[float]:
    """The polygon's edge directions (longest first, each once within SAME_DEG) and the sweep."""
    ring = np.asarray(polygon.exterior.coords)
    d = np.diff(ring, axis=0)
    length = np.hypot(d[:, 0], d[:, 1])
    heading = np.degrees(np.arctan2(d[:, 0], d[:, 1])) % 180.0
    out: list[float] = []
    for k in np.argsort(-length):
        if length[k] < EDGE_MIN_SPACINGS * spacing:
            continue
        if all(_apart(heading[k], h) >= SAME_DEG for h in out):
            out.append(float(heading[k]))
    for h in np.arange(0.0, 180.0, SWEEP_DEG):
        if all(_apart(h, x) >= SAME_DEG for x in out):
            out.append(float(h))
    return out


def _apart(a: float, b: float) -> float:
    d = abs(a - b) % 180.0
    return min(d, 180.0 - d)


def layout_cost(target, flyable, heading: float, spacing: float, speed: float) -> float:
    """What the layout at ``heading`` costs, in metres (see the module docstring)."""
    from mavplan.planning.survey.coverage import coverage

    lanes = lay_lanes(target, flyable, LaneFrame(heading), spacing)
    if not len(lanes):
        return math.inf
    cells = decompose(lanes, flyable)
    a, b = lanes.all_ends()
    missed = coverage(target, np.stack([a, b], axis=1), spacing / 2).uncovered_m2
    return float(lanes.lengths.sum()) + spacing * (len(lanes) - len(cells)) + \
        2 * len(lanes) * TURN_S * speed + CELL_SPACINGS * spacing * len(cells) + UNCOVERED_WEIGHT * missed / spacing


def ranked_headings(region, spacing: float, speed: float) -> list[float]:
    """The candidate headings for the survey's lanes (``angle: auto``), cheapest first (a stable
    sort: an edge's direction before the sweep's at the same cost)."""
    target, flyable = region.target, region.flyable
    polygon = region.polygon if region.polygon.geom_type == "Polygon" else shapely.convex_hull(region.polygon)
    rated = [(layout_cost(target, flyable, h, spacing, speed), k, h)
             for k, h in enumerate(candidate_headings(polygon, spacing))]
    return [h for cost, _, h in sorted(rated) if math.isfinite(cost)]


__all__ = ["ranked_headings", "candidate_headings", "layout_cost", "UNCOVERED_WEIGHT"]
