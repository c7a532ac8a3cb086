"""Planning a scenario's queries as the vehicle will fly them: each at its own altitude (in the
world of the obstacles that block there), a plane's with its turn radius, and replanned where
a plane's climb or glide would pass too low over an obstacle it was meant to fly over.

A plane's path is also planned again from a point straight ahead of its start where it turns
before the plane could have climbed out, and farther from the obstacles where a corner leaves
no room for its turn radius.

A plane climbs out after take-off and glides down to land, so near the ends of its path it is
lower than its cruise altitude. When that puts it within ``vertical_clearance`` of an obstacle
below the cruise altitude (mavplan.planning.profile), the query is planned again with that obstacle
blocking too, until no such conflict is left (at most MAX_REPLANS times).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable, Sequence

from mavplan.errors import MavplanError
from mavplan.scenario.heights import has_heights
from mavplan.world.worlds import Worlds
from mavplan.scenario.legs import leg_settings
from mavplan.planning.pipeline import PlannerRun, QueryResult, run_planner
from mavplan.planning.profile import conflicts, vertical_profile
from mavplan.scenario.model import Scenario
from mavplan.planning.smoothing.paths import MIN_ARC_RADIUS
from mavplan.planning.smoothing.smooth import SmoothOptions

MAX_REPLANS = 8


def query_smoothing(scenario: Scenario, query: int, smoothing: SmoothOptions, options: Any = None) -> SmoothOptions:
    """The smoothing for a query: a plane or VTOL without --turn-radius gets the radius of its
    speed and bank limit (v^2 / (g tan(bank)), mavplan.scenario.vehicles)."""
    if smoothing.turn_radius is not None or not scenario.vehicle.is_plane:
        return smoothing
    radius = scenario.vehicle.turn_radius(leg_settings(scenario, query, options).speed) or 0.0
    return dataclasses.replace(smoothing, turn_radius=max(radius, MIN_ARC_RADIUS))


def plan_queries(scenario: Scenario, worlds: Worlds, planner: str, queries: Sequence[int], seed: int = 0,
                 params: dict[str, Any] | None = None, smoothing: SmoothOptions = SmoothOptions(),
                 options: Any = None, on_roadmap: Callable[[Any], None] | None = None,
                 on_result: Callable[[QueryResult], None] | None = None) -> PlannerRun:
    """One planner's results for ``queries``, each planned in the world of its altitude. The run
    returned carries the planner built on the vehicle's own altitude (for the figures) where a
    query flies there, else the first one built; ``on_roadmap`` is given that planner's roadmap
    as soon as it is built, and ``on_result`` each final result as soon as it and those of the
    queries before it in ``queries`` are done (so in that order)."""
    groups: dict[tuple[bytes, float | None], list[int]] = {}
    for q in queries:
        world = worlds.for_query(q)
        key = (world.blocking_mask.tobytes(), query_smoothing(scenario, q, smoothing, options).turn_radius)
        groups.setdefault(key, []).append(q)
    main = worlds.at()
    in_order = list(groups.values())
    # the group whose planner the run carries: the first at the vehicle's own altitude
    shown = next((i for i, qs in enumerate(in_order) if worlds.for_query(qs[0]) is main), 0)
    runs: list[PlannerRun] = []
    by_query: dict[int, QueryResult] = {}
    told = 0  # how many of ``queries`` on_result has been given

    def done(r: QueryResult, world) -> None:
        nonlocal told
        by_query[r.query] = _clear_of_low_obstacles(scenario, worlds, world, planner, r, seed, params, smoothing,
                                                     options)
        while on_result is not None and told < len(queries) and queries[told] in by_query:
            on_result(by_query[queries[told]])
            told += 1

    for i, qs in enumerate(in_order):
        world = worlds.for_query(qs[0])
        built = (lambda p: on_roadmap(p.roadmap)) if on_roadmap is not None and i == shown else None
        runs.append(run_planner(scenario, world, planner, qs, seed, params,
                                query_smoothing(scenario, qs[0], smoothing, options), on_built=built,
                                on_result=lambda r, world=world: done(r, world)))
    chosen = runs[shown]
    return PlannerRun(chosen.planner, [by_query[q] for q in queries], chosen.build_s)


def _depart_straight(scenario: Scenario, world, planner: str, result: QueryResult, seed: int, params,
                     smoothing: SmoothOptions, options) -> QueryResult:
    """A plane climbs straight ahead after take-off (mavplan.profile): where the path turns
    before it could have climbed out (and turned), plan again from a point straight ahead of
    the start - in the direction of the first leg, of the goal, or of any heading every 15
    degrees round from it - far enough for the climb-out and the turn onto the new path, and
    round the corner there."""
    import numpy as np

    from mavplan.planners.graph import path_length
    from mavplan.scenario.model import Query
    from mavplan.planning.smoothing.arcs import round_corners
    from mavplan.scenario.vehicles import PLANE_MIN_TAKEOFF_ALT_M, climb_out_distance

    v = scenario.vehicle
    if v.type != "plane" or not result.found or len(result.smoothed) < 2:
        return result
    legs = leg_settings(scenario, result.query, options)
    radius = query_smoothing(scenario, result.query, smoothing, options).turn_radius or 0.0
    path = np.asarray(result.smoothed, float)
    start, goal = path[0], path[-1]
    need = climb_out_distance(min(legs.altitude, PLANE_MIN_TAKEOFF_ALT_M))
    first = float(np.hypot(*(path[1] - start)))
    if first >= need + radius:
        return result
    ahead = need + radius  # room for the climb-out and a fillet of up to 90 degrees
    to_goal = np.arctan2(*(goal - start)[::-1])
    # the first leg's heading, the goal's, then every 15 degrees either side of the goal's, nearest
    # first (on a small field the only free climb-out may point away from the goal)
    headings = [np.arctan2(*(path[1] - start)[::-1]), to_goal] + [to_goal + np.radians(s * a) for a in
                                                                   range(15, 181, 15) for s in (1, -1)]
    def climb_out(unit: np.ndarray, reach: float):
        """The sub-path from ``reach`` m ahead and the joined, rounded path, or None."""
        depart = start + reach * unit
        if not (world.points_free(depart[None])[0] and world.segments_free(start[None], depart[None])[0]):
            return None
        sub_scenario = dataclasses.replace(scenario, queries=(Query(tuple(depart), tuple(goal)),))
        sub = run_planner(sub_scenario, world, planner, [0], seed, params,
                          dataclasses.replace(query_smoothing(scenario, result.query, smoothing, options),
                                              turn_radius=None)).results[0]
        if not sub.found or len(sub.smoothed) < 2:
            return None
        joined, tightest = round_corners(world, np.vstack([start, sub.smoothed]), radius)
        return depart, sub, joined, tightest

    for h in headings:
        unit = np.array([np.cos(h), np.sin(h)])
        tried = climb_out(unit, ahead)
        if tried is None:
            continue
        depart, sub, joined, tightest = tried
        if float(np.hypot(*(joined[1] - start))) < need:
            # farther out, by what the turn's fillet takes of the climb-out (not for a turn back on itself)
            out = sub.smoothed[1] - depart
            turn = float(np.arccos(np.clip(unit @ out / max(float(np.hypot(*out)), 1e-9), -1.0, 1.0)))
            if turn > np.radians(150):
                continue
            tried = climb_out(unit, need + radius * (1.0 + np.tan(turn / 2)))
            if tried is None:
                continue
            depart, sub, joined, tightest = tried
        if not world.path_free(joined) or float(np.hypot(*(joined[1] - start))) < need \
                or tightest < radius * (1 - 1e-3):
            continue
        raw = np.vstack([start, sub.path])
        return dataclasses.replace(result, path=raw, smoothed=joined, length_m=path_length(raw),
                                   smoothed_length_m=path_length(joined), min_clearance_m=world.path_clearance(joined),
                                   min_turn_radius_m=tightest, query_s=result.query_s + sub.query_s,
                                   smooth_s=result.smooth_s + sub.smooth_s)
    return result


def _room_to_turn(scenario: Scenario, world, planner: str, result: QueryResult, seed: int, params,
                  smoothing: SmoothOptions, options) -> QueryResult:
    """A plane whose path has a corner it cannot turn at its radius (the obstacles leave the arc
    no room there): plan again keeping farther from the obstacles - half a turn radius, then a
    whole one, beyond the wingspan - so that the route takes gaps wide enough to turn in. The
    new path keeps more than the wingspan from every obstacle, so it is free in ``world`` too."""
    from mavplan.world.free_space import World

    v = scenario.vehicle
    sm = query_smoothing(scenario, result.query, smoothing, options)
    radius = sm.turn_radius
    if not v.is_plane or not result.found or not radius or result.min_turn_radius_m is None \
            or result.min_turn_radius_m >= radius - 1e-6:
        return result
    for extra in (0.5 * radius, radius):
        wide = World(world.area, world.obstacles, v.wingspan + extra)
        wider = dataclasses.replace(scenario, vehicle=dataclasses.replace(v, wingspan=v.wingspan + extra))
        try:
            again = run_planner(wider, wide, planner, [result.query], seed, params, sm).results[0]
        except MavplanError:  # e.g. a start or goal too near an obstacle for the wider berth
            continue
        if again.found and (again.min_turn_radius_m is None or again.min_turn_radius_m >= radius - 1e-6) \
                and world.path_free(again.smoothed):
            return dataclasses.replace(again, min_clearance_m=world.path_clearance(again.smoothed),
                                       build_s=result.build_s + again.build_s,
                                       query_s=result.query_s + again.query_s, smooth_s=result.smooth_s + again.smooth_s)
    return result


def _clear_of_low_obstacles(scenario: Scenario, worlds: Worlds, world, planner: str, result: QueryResult, seed: int,
                            params, smoothing: SmoothOptions, options) -> QueryResult:
    """The result, replanned with more obstacles blocking while the vehicle's climb or glide
    would pass too low over one of those it flies over."""
    q = result.query
    legs = leg_settings(scenario, q, options)
    # result.json gives the altitude where it matters: obstacles with heights, or query altitudes
    altitude = legs.altitude if has_heights(scenario) or any(x.alt is not None for x in scenario.queries) else None
    extra: set[int] = set()
    for _ in range(MAX_REPLANS):
        # room to turn first: it plans the query again from its start, which would undo a departure
        result = _room_to_turn(scenario, world, planner, result, seed, params, smoothing, options)
        result = _depart_straight(scenario, world, planner, result, seed, params, smoothing, options)
        result.world = world
        result.altitude_m = altitude
        if not result.found:
            return result
        profile = vertical_profile(scenario.vehicle, legs.altitude, result.smoothed, legs.end)
        found = conflicts(world, profile, scenario.vehicle.vertical_clearance)
        if not found:
            return result
        low = world.overflown_indices()
        extra |= {int(low[c.obstacle]) for c in found}
        world = worlds.for_query(q, extra)
        result = run_planner(scenario, world, planner, [q], seed, params,
                             query_smoothing(scenario, q, smoothing, options)).results[0]
    result.world = world
    result.altitude_m = altitude
    return result


__all__ = ["plan_queries", "query_smoothing", "MAX_REPLANS"]
