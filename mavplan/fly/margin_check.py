"""What the tracking margin costs a flight: the detour it forces, or the gap it closes.

`mavplan fly` plans with the wingspan plus a tracking margin (mavplan.scenario.vehicles.tracking_margin);
`mavplan plan` with the wingspan alone. Where the margin closes a gap the plan flies through
(a 7 m gap, a 2 m wingspan and PX4's 1.5 m margin leave 7 - 2 x 3.5 = 0 m), the flight takes a
longer way round, or has none. That is said before take-off, with the gap's two sides and the
largest margin that keeps it open, so the user can choose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from mavplan.scenario.model import CircleObstacle
from mavplan.world.free_space import SAFETY_EPS

LONGER_BY = 0.05  # a flight more than 5 % longer than the plan's route is reported
SAMPLE_M = 0.25  # the plan's route is looked at every this many metres for where the margin closes it
ADVICE_STEP_M = 0.05  # the margin advised is rounded down to this


@dataclass(frozen=True)
class Gap:
    """Where the plan's route passes between two things closer than wingspan + margin allows."""

    sides: tuple[str, str]  # obstacle sources, or "the area's edge"
    width_m: float  # between the two sides
    at: tuple[float, float]  # local metres, on the plan's route

    def largest_margin(self, wingspan: float) -> float:
        """The largest margin, in steps of ADVICE_STEP_M, that leaves the gap open."""
        room = (self.width_m - 2 * wingspan) / 2 - 1e-3
        return max(0.0, math.floor(room / ADVICE_STEP_M) * ADVICE_STEP_M)


def _length(path: np.ndarray) -> float:
    return float(np.sum(np.hypot(*np.diff(np.asarray(path, float), axis=0).T))) if len(path) > 1 else 0.0


class _Sides:
    """The raw obstacles and the area's edge, to find what lies on either side of a point."""

    def __init__(self, scenario, obstacles):
        self.geoms = [shapely.Point(ob.center).buffer(ob.radius, quad_segs=32) if isinstance(ob, CircleObstacle)
                      else ob.polygon() for ob in obstacles]
        self.names = [ob.source for ob in obstacles]
        self.geoms.append(shapely.LinearRing(np.asarray(scenario.area, float)))
        self.names.append("the area's edge")
        self.tree = shapely.STRtree(self.geoms)

    def around(self, xy: np.ndarray, reach: float) -> tuple[tuple[str, str], float] | None:
        """The nearest thing to ``xy`` and the nearest one beyond ``xy`` from it, both within
        ``reach``, and the distance between them; None when nothing lies beyond."""
        here = shapely.Point(xy)
        close = [int(k) for k in self.tree.query(here, predicate="dwithin", distance=reach)]
        if len(close) < 2:
            return None
        near = {k: np.asarray(shapely.shortest_line(here, self.geoms[k]).coords[-1], float) for k in close}
        dist = {k: float(np.hypot(*(near[k] - xy))) for k in close}
        first = min(close, key=dist.get)
        toward = (near[first] - xy) / max(dist[first], 1e-9)
        beyond = [k for k in close if k != first and float(np.dot(near[k] - xy, toward)) < 0]
        if not beyond:
            return None
        second = min(beyond, key=dist.get)
        return (self.names[first], self.names[second]), float(shapely.distance(self.geoms[first], self.geoms[second]))


MAX_LOOKED_AT = 400  # closed samples of a route looked at for a gap (spread along it)


def find_gap(scenario, bare_world, margin_world, route: np.ndarray) -> Gap | None:
    """The narrowest gap that ``route`` (planned keeping the wingspan) passes through and that
    the margin closes: a place, away from the route's two ends (which hops reach:
    mavplan.fly.plan.Hops), where the route leaves the margin's free space between two things
    less than 2 (wingspan + margin) apart. None where the route only runs along obstacles."""
    route = np.asarray(route, float)
    if len(route) < 2:
        return None
    line = shapely.LineString(route)
    n = max(int(line.length / SAMPLE_M), 2)
    xy = shapely.get_coordinates(shapely.line_interpolate_point(line, np.linspace(0, line.length, n + 1)))
    reach = margin_world.inflation + 1.0  # the hops at either end lie within this
    away = (np.hypot(*(xy - route[0]).T) > reach) & (np.hypot(*(xy - route[-1]).T) > reach)
    closed = np.flatnonzero(away & ~margin_world.points_free(xy))
    if not len(closed):
        return None
    closed = closed[np.linspace(0, len(closed) - 1, min(len(closed), MAX_LOOKED_AT)).astype(int)]
    sides = _Sides(scenario, list(bare_world.obstacles))
    width_closed = 2 * (margin_world.inflation + SAFETY_EPS)  # the world grows obstacles by this much more
    best: Gap | None = None
    for k in closed:
        found = sides.around(xy[k], width_closed)
        if found is not None and found[1] < width_closed and (best is None or found[1] < best.width_m):
            best = Gap(found[0], found[1], (float(xy[k, 0]), float(xy[k, 1])))
    return best


def detour_note(scenario, query: int, margin: float, flown: np.ndarray, planned: np.ndarray,
                gap: Gap | None) -> str | None:
    """The line to say when the flight's route for ``query`` is more than LONGER_BY longer than
    the plan's, or None."""
    a, b = _length(flown), _length(planned)
    if b <= 0 or a <= (1 + LONGER_BY) * b:
        return None
    text = (f"the tracking margin of {margin:g} m makes query {query}'s route {a:.0f} m, against the {b:.0f} m "
            f"that mavplan plan flies ({100 * (a / b - 1):.0f} % longer)")
    return text + _gap_words(scenario, gap)


def closed_note(scenario, query: int, margin: float, planned: np.ndarray, gap: Gap | None) -> str:
    """Why a query the plan reaches has no path with the margin."""
    text = (f"the tracking margin of {margin:g} m leaves query {query} no path, where mavplan plan flies "
            f"{_length(planned):.0f} m keeping the wingspan")
    return text + _gap_words(scenario, gap)


def _gap_words(scenario, gap: Gap | None) -> str:
    if gap is None:
        return "; a smaller --margin may find the plan's route"
    wingspan = scenario.vehicle.wingspan
    keep = gap.largest_margin(wingspan)
    sides = f"{gap.sides[0]} and {gap.sides[1]}"
    return (f": it closes the {gap.width_m:.1f} m gap between {sides} at ({gap.at[0]:.0f}, {gap.at[1]:.0f}), "
            f"which a {wingspan:g} m wingspan and a {gap.width_m / 2 - wingspan:.2f} m margin fill; --margin "
            f"{keep:g} keeps it open, with less room for the autopilot's tracking error")


__all__ = ["Gap", "find_gap", "detour_note", "closed_note", "LONGER_BY"]
