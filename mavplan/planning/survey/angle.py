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

from mavplan.planning.survey.lanes import LaneFrame, lay_lanes

SWEEP_DEG = 15.0
TURN_S = 4.0
CELL_SPACINGS = 4.0
EDGE_MIN_SPACINGS = 1.0  # edges shorter than this many spacings give no candidate
SAME_DEG = 1.0
UNCOVERED_WEIGHT = 10.0  # ground left uncovered counts as this many times the lane length it would take


def candidate_headings(polygon, spacing: float, sweep: bool = True) -> list[float]:
    """The polygon's edge directions (longest first, each once within SAME_DEG) and the sweep."""
    ring = np.asarray(polygon.exterior.coords)
    d = np.diff(ring, axis=0)
    length = np.hypot(d[:, 0], d[:, 1])
    heading = np.degrees(np.arctan2(d[:, 0], d[:, 1])) % 180.0
    out: list[float] = []
    for k in np.argsort(-length):
        if length[k] < EDGE_MIN_SPACINGS * spacing:
            continue
        if all(apart_deg(heading[k], h) >= SAME_DEG for h in out):
            out.append(float(heading[k]))
    for h in np.arange(0.0, 180.0, SWEEP_DEG) if sweep else ():
        if all(apart_deg(h, x) >= SAME_DEG for x in out):
            out.append(float(h))
    return out


def apart_deg(a: float, b: float) -> float:
    """How far apart two lane headings are, in degrees (lanes are flown both ways)."""
    d = abs(a - b) % 180.0
    return min(d, 180.0 - d)


def layout_cost(target, flyable, heading: float, spacing: float, speed: float) -> float:
    """What the layout at ``heading`` costs, in metres (see the module docstring). Quick
    estimates: cells counted from the lanes' overlaps along (mavplan.planning.survey.cells
    joins them through the region), coverage from each lane's strip a spacing wide (the strips
    of one layout do not overlap)."""
    lanes = lay_lanes(target, flyable, LaneFrame(heading), spacing)
    if not len(lanes):
        return math.inf
    cells = _cells_estimate(lanes)
    a0 = lanes.frame.to_local(np.c_[lanes.a0, lanes.c - spacing / 2])
    a1 = lanes.frame.to_local(np.c_[lanes.a1, lanes.c - spacing / 2])
    b1 = lanes.frame.to_local(np.c_[lanes.a1, lanes.c + spacing / 2])
    b0 = lanes.frame.to_local(np.c_[lanes.a0, lanes.c + spacing / 2])
    strips = shapely.polygons(np.stack([a0, a1, b1, b0], axis=1))
    missed = max(0.0, float(target.area) - float(shapely.area(shapely.intersection(strips, target)).sum()))
    return float(lanes.lengths.sum()) + spacing * (len(lanes) - cells) + \
        2 * len(lanes) * TURN_S * speed + CELL_SPACINGS * spacing * cells + UNCOVERED_WEIGHT * missed / spacing


def _cells_estimate(lanes) -> int:
    """Runs of lanes that overlap one to one along, from line to line (the cells, roughly)."""
    line, a0, a1 = lanes.line, lanes.a0, lanes.a1
    nxt = np.searchsorted(line, line + 1)  # first lane of the next line
    end = np.searchsorted(line, line + 2)
    joined = 0
    for i in range(len(line)):
        j = np.arange(nxt[i], end[i])
        over = j[(a0[j] < a1[i]) & (a1[j] > a0[i])]
        if len(over) == 1:
            k = over[0]
            prev = np.arange(np.searchsorted(line, line[k] - 1), np.searchsorted(line, line[k]))
            if np.sum((a0[prev] < a1[k]) & (a1[prev] > a0[k])) == 1:
                joined += 1
    return len(line) - joined


def ranked_headings(region, spacing: float, speed: float, within: float = math.inf) -> list[float]:
    """The candidate headings for the survey's lanes (``angle: auto``), cheapest first (a stable
    sort: an edge's direction before the sweep's at the same cost), those rated at most
    ``within`` (a fraction) above the cheapest."""
    target, flyable = region.target, region.flyable
    polygon = region.polygon if region.polygon.geom_type == "Polygon" else shapely.convex_hull(region.polygon)
    rated = sorted((layout_cost(target, flyable, h, spacing, speed), k, h)
                   for k, h in enumerate(candidate_headings(polygon, spacing)))
    best = rated[0][0] if rated else math.inf
    return [h for cost, _, h in rated if math.isfinite(cost) and cost <= best * (1 + within)]


__all__ = ["ranked_headings", "apart_deg", "candidate_headings", "layout_cost", "UNCOVERED_WEIGHT", "TURN_S"]
