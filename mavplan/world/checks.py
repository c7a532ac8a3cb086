"""Points a mission must reach or stand on: every start, goal and rally point inside the area
and outside every grown obstacle, take-off and landing points clear of what is flown over;
each problem one error naming the field and how far it is from the obstacle."""

from __future__ import annotations

import math

import numpy as np
import shapely

from mavplan.errors import ScenarioError
from mavplan.scenario.model import CircleObstacle, Scenario
from mavplan.world.free_space import SAFETY_EPS, World


def check_queries(world: World, scenario: Scenario) -> None:
    """Every start, goal and rally point must be inside the area and outside every inflated
    obstacle, the ones flown over included: the vehicle takes off and lands there."""
    for i, q in enumerate(scenario.queries):
        for end, xy in (("start", q.start), ("goal", q.goal)):
            check_endpoint(world, scenario.file, f"queries[{i}].{end}", xy)
    for i, xy in enumerate(scenario.rally):  # a vehicle sent to a rally point must be able to reach it
        check_endpoint(world, scenario.file, f"rally[{i}]", xy)
    if world.overflown:
        ends = [(f"queries[{i}].{end}", xy) for i, q in enumerate(scenario.queries)
                for end, xy in (("start", q.start), ("goal", q.goal))] + \
               [(f"rally[{i}]", xy) for i, xy in enumerate(scenario.rally)]
        check_ground_points(world, scenario.file, ends)


def check_fleet(world: World, scenario: Scenario) -> None:
    """A fleet member with a wingspan of its own must find its starts and goals free with it."""
    for m in scenario.fleet:
        if m.vehicle.wingspan == scenario.vehicle.wingspan:
            continue
        own = World(world.area, world.obstacles, m.vehicle.wingspan)
        for q in m.queries:
            for end in ("start", "goal"):
                try:
                    check_endpoint(own, scenario.file, f"queries[{q}].{end}", getattr(scenario.queries[q], end))
                except ScenarioError as exc:
                    raise ScenarioError(exc.file, exc.field, f"{exc.problem} ({m.name} flies it: "
                                                             f"{m.source}.wingspan)") from None


def check_ground_points(world: World, file: str, points: list[tuple[str, tuple[float, float]]]) -> None:
    """Take-off and landing points keep the wingspan (plus the 1 cm margin) from every obstacle
    the vehicle flies over: it climbs and descends there."""
    from mavplan.humanize import metres, point

    if not points or not world.overflown:
        return
    xy = np.asarray([p for _, p in points], float).reshape(-1, 2)
    need = world.inflation + SAFETY_EPS
    hits: list[tuple[int, int]] = []  # (point, overflown obstacle)
    circles = [k for k, ob in enumerate(world.overflown) if isinstance(ob, CircleObstacle)]
    polygons = [k for k, ob in enumerate(world.overflown) if not isinstance(ob, CircleObstacle)]
    if circles:
        c = np.array([[*world.overflown[k].center, world.overflown[k].radius] for k in circles])
        d = np.linalg.norm(xy[:, None, :] - c[None, :, :2], axis=2) - c[None, :, 2]
        hits += [(int(p), circles[int(k)]) for p, k in zip(*np.nonzero(d < need))]
    if polygons:
        tree = shapely.STRtree([world.overflown[k].polygon() for k in polygons])
        p_idx, k_idx = tree.query(shapely.points(xy), predicate="dwithin", distance=need * (1 - 1e-12))
        hits += [(int(p), polygons[int(k)]) for p, k in zip(p_idx, k_idx)]
    if hits:
        p, k = min(hits)
        ob = world.overflown[k]
        fld, at = points[p]
        d = _raw_distance(ob, at)
        where = "inside" if d <= 0 else f"{metres(d)} from"
        raise ScenarioError(file, fld, f"{point(at)} is {where} {ob.source} ({metres(ob.height)} high), closer "
                                       f"than the wingspan plus the 1 cm margin ({metres(need)}): the vehicle "
                                       "flies over it, but takes off and lands here")


def check_endpoint(world: World, file: str, fld: str, xy: tuple[float, float]) -> None:
    """A start, goal or rally point must be in free space. The message gives the point's real
    distance and the real limit: the wingspan plus the 1 cm margin, and near a curve the
    polygon that the planners draw outside it, which reaches a little farther."""
    from mavplan.humanize import metres, point

    if world.points_free(np.asarray([xy]))[0]:
        return
    where = point(xy)
    need = world.inflation + SAFETY_EPS
    limit = f"the wingspan plus the 1 cm margin ({metres(need)})"
    hit = world.obstacle_containing(xy)
    if hit is not None:
        ob = world.obstacles[hit]
        src = world.obstacle_name(hit)
        raw = shapely.Point(ob.center).buffer(ob.radius, quad_segs=64) if isinstance(ob, CircleObstacle) \
            else ob.polygon()
        away = _raw_distance(ob, xy)
        if away <= 0:
            raise ScenarioError(file, fld, f"{where} is inside {src}")
        # where the outline passes near the point: its distance from the raw obstacle there
        outline = world.inflated[hit].exterior
        near = shapely.ops.nearest_points(outline, shapely.Point(xy))[0]
        there = float(raw.exterior.distance(near)) if isinstance(ob, CircleObstacle) else float(raw.distance(near))
        detail = (f"; the planners' outline, a polygon drawn outside the curve, passes {metres(there)} from it "
                  "there" if there > need + 5e-4 else "")
        raise ScenarioError(file, fld, f"{where} is inside {src} grown by {limit}: it is {metres(away)} from it"
                                       f"{detail}")
    if not world.area.contains(shapely.points(xy)):
        raise ScenarioError(file, fld, f"{where} is outside the area")
    to_edge = float(world.area.exterior.distance(shapely.points(xy)))
    if to_edge < need:
        raise ScenarioError(file, fld, f"{where} is {metres(to_edge)} from the area's boundary, closer than "
                                       f"{limit} (the wingspan: {metres(world.inflation)})")
    raise ScenarioError(file, fld, f"{where} is closer than the wingspan ({metres(world.inflation)}) plus the 1 cm "
                                   "margin to the area boundary or an obstacle (where grown obstacles meet)")


def _raw_distance(ob, xy) -> float:
    """Distance from a point to a raw obstacle (negative or 0 inside)."""
    if isinstance(ob, CircleObstacle):
        return float(math.hypot(xy[0] - ob.center[0], xy[1] - ob.center[1]) - ob.radius)
    return float(ob.polygon().distance(shapely.points(xy)))


__all__ = ["check_queries", "check_endpoint", "check_ground_points", "check_fleet"]
