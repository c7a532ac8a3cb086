"""Starts and goals that leave less room than the autopilot's tracking error.

A query's start or goal is valid when it keeps the wingspan from every obstacle, and the plan
holds it to that. A real vehicle strays from its setpoints by a tracking margin that depends on
the autopilot (mavplan.scenario.vehicles.TRACKING_MARGINS_M, measured on SITL: docs/flying.md): PX4 SIH
overshoots a goal it stops at by 0.7 to 1.2 m. An end point closer to an obstacle than the
wingspan plus that margin can be flown, but whether the overshoot stays outside the wingspan is
then luck: `check` and `plan` say so before anything is flown, and `fly` comes into such a
point along the obstacle's edge, slowly (mavplan.fly.plan.Hops).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from mavplan.scenario.model import CircleObstacle, Scenario


@dataclass(frozen=True)
class TightEnd:
    """One end point within the wingspan plus the tracking margin of an obstacle."""

    query: int
    end: str  # "start" | "goal"
    obstacle: str  # the obstacle's source, e.g. "obstacles[1].polygon"
    distance_m: float  # from the point to the raw obstacle
    spare_m: float  # distance_m - wingspan: the room left for tracking error

    def describe(self, wingspan: float, margin: float, who: str) -> str:
        return (f"queries[{self.query}].{self.end} is {self.distance_m:.2f} m from {self.obstacle}: "
                f"{self.spare_m:.2f} m to spare beyond the {wingspan:g} m wingspan, less than {who}'s tracking "
                f"margin of {margin:g} m, so an overshoot there may come closer than the wingspan")


def tight_ends(scenario: Scenario, obstacles, margin: float, queries=None) -> list[TightEnd]:
    """Every end of ``queries`` (default: all) closer than wingspan + ``margin`` to one of
    ``obstacles`` (those that block where it is flown), with the nearest such obstacle."""
    chosen = range(len(scenario.queries)) if queries is None else queries
    ends = [(i, name, xy) for i in chosen for name, xy in (("start", scenario.queries[i].start),
                                                           ("goal", scenario.queries[i].goal))]
    if margin <= 0 or not obstacles or not ends:
        return []
    xy = np.asarray([p for _, _, p in ends], float)
    geoms = [shapely.Point(ob.center).buffer(ob.radius, quad_segs=32) if isinstance(ob, CircleObstacle)
             else ob.polygon() for ob in obstacles]
    d = np.asarray(shapely.distance(shapely.points(xy)[:, None], np.asarray(geoms, dtype=object)[None, :]), float)
    for k, ob in enumerate(obstacles):
        if isinstance(ob, CircleObstacle):  # exact, not the polygon's
            d[:, k] = np.hypot(*(xy - np.asarray(ob.center, float)).T) - ob.radius
    wingspan = scenario.vehicle.wingspan
    out = []
    for row, (i, name, _) in enumerate(ends):
        k = int(np.argmin(d[row]))
        if d[row, k] < wingspan + margin:
            out.append(TightEnd(i, name, obstacles[k].source, float(d[row, k]), float(d[row, k] - wingspan)))
    return out


def tight_end_warnings(scenario: Scenario, worlds) -> list[str]:
    """One line per tight end for the scenario's own autopilot and vehicle type, each judged
    against the obstacles that block at its query's altitude (``worlds``: mavplan.world.worlds.Worlds)."""
    from mavplan.autopilots import autopilot
    from mavplan.scenario.vehicles import tracking_margin

    v = scenario.vehicle
    margin = tracking_margin(v.autopilot, v.type)
    by_world: dict[int, tuple[object, list[int]]] = {}
    for i in range(len(scenario.queries)):
        world = worlds.for_query(i)
        by_world.setdefault(id(world), (world, []))[1].append(i)
    found = [t for world, queries in by_world.values() for t in tight_ends(scenario, world.obstacles, margin, queries)]
    found.sort(key=lambda t: (t.query, t.end != "start"))
    return [f"{scenario.file}: {t.describe(v.wingspan, margin, autopilot(v.autopilot).title)}" for t in found]


__all__ = ["TightEnd", "tight_ends", "tight_end_warnings"]
