"""A plane's route leg by leg: every leg starts where the last one left the plane, flying the way
it was flying.

The planners plan from point to point. A plane passes each point it must reach (the end of its
climb-out, a query's start, a goal) in the direction it came from, so the next leg cannot
begin with a corner there: it begins with a turn of the plane's radius, to one side or the
other, and leaves the turning circle along the tangent towards the first point of a path
planned from the tangent point (found again until that point stops moving). Where the next
point is too close to turn to, the plane flies on straight ahead first. Every arc is sampled as
the smoother samples its own (waypoints circumscribing the arc, every ARC_STEP_DEG).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from mavplan.fly.plane import ARC_STEP_DEG
from mavplan.scenario.model import Query, Scenario
from mavplan.world.free_space import World

ITERATIONS = 4  # tangent point -> planned path -> its first point, until that point settles
SETTLED_M = 0.5


def unit(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, float)
    return v / max(float(np.hypot(*v)), 1e-12)


def heading_vector(bearing_deg: float) -> np.ndarray:
    """Compass bearing (0 north, clockwise) as a unit vector in local metres (x east, y north)."""
    b = math.radians(bearing_deg)
    return np.array([math.sin(b), math.cos(b)])


def bearing_of(v: np.ndarray) -> float:
    return float(math.degrees(math.atan2(v[0], v[1])) % 360.0)


def length(path: np.ndarray) -> float:
    return float(np.sum(np.hypot(*np.diff(path, axis=0).T))) if len(path) > 1 else 0.0


class Router:
    """One planner built once for the flight's world, asked for one path after another."""

    def __init__(self, scenario: Scenario, world: World, planner: str, seed: int, params, smoothing):
        from mavplan.planning.pipeline import run_planner

        self.scenario, self.world, self.name, self.seed, self.smoothing = scenario, world, planner, seed, smoothing
        self.planner = run_planner(dataclasses.replace(scenario, queries=()), world, planner, [], seed, params,
                                   smoothing).planner
        self.asked = 0
        self.last_reason: str | None = None
        self._known: dict[tuple, tuple] = {}  # the same ends asked again (a search asks often)

    def path(self, a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
        """The smoothed path from a to b, or None (last_reason says why)."""
        if float(np.hypot(*(b - a))) < 1e-6:
            return np.asarray([a, b], float)
        key = tuple(np.round(np.r_[a, b], 6))
        if key in self._known:
            path, reason = self._known[key]
            if path is None:
                self.last_reason = reason
            return path
        path = self._ask(a, b)
        self._known[key] = (path, self.last_reason)
        return path

    def _ask(self, a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
        from mavplan.planning.pipeline import answer_query

        one = dataclasses.replace(self.scenario, queries=(Query(tuple(map(float, a)), tuple(map(float, b))),))
        result = answer_query(one, self.world, self.planner, self.name, 0, self.seed + self.asked, self.smoothing)
        self.asked += 1
        if not result.found:
            self.last_reason = result.reason
            return None
        return np.asarray(result.smoothed, float)


def circle_arc(centre: np.ndarray, radius: float, a0: float, sweep: float, step_deg: float = ARC_STEP_DEG) -> np.ndarray:
    """Waypoints of an arc from angle a0 turning by ``sweep`` radians (negative: clockwise):
    its ends on the circle, the points between at mid-angles on radius / cos(step / 2), so that
    every chord is tangent to the arc (mavplan.smoothing's arcs)."""
    steps = max(1, int(math.ceil(math.degrees(abs(sweep)) / step_deg - 1e-9)))
    step = sweep / steps
    angles = np.empty(steps + 2)
    angles[0], angles[-1] = a0, a0 + sweep
    angles[1:-1] = a0 + step * (np.arange(steps) + 0.5)
    radii = np.full(steps + 2, radius / math.cos(abs(step) / 2))
    radii[0] = radii[-1] = radius
    out = np.empty((steps + 2, 2))
    out[:, 0] = centre[0] + radii * np.cos(angles)
    out[:, 1] = centre[1] + radii * np.sin(angles)
    return out


def tangent_turn(p: np.ndarray, d: np.ndarray, radius: float, right: bool, target: np.ndarray):
    """The turn from p (heading d) on a circle of ``radius`` to the side given, until the plane
    heads straight for ``target``: (arc waypoints from p to the tangent point, centre), or None
    where the target lies within the circle."""
    n = np.array([d[1], -d[0]]) if right else np.array([-d[1], d[0]])
    centre = p + n * radius
    rel = target - centre
    dist = float(np.hypot(*rel))
    if dist <= radius * (1 + 1e-9):
        return None
    a0 = math.atan2(p[1] - centre[1], p[0] - centre[0])
    beta = math.acos(radius / dist)
    alpha = math.atan2(rel[1], rel[0])
    # the tangent point where the circle's direction of travel points at the target
    a1 = alpha + beta if right else alpha - beta
    if right:  # clockwise: angles decrease
        sweep = -((a0 - a1) % (2 * math.pi))
    else:
        sweep = (a1 - a0) % (2 * math.pi)
    if abs(sweep) < math.radians(0.5) or abs(abs(sweep) - 2 * math.pi) < math.radians(0.5):
        return np.asarray([p], float), centre
    return circle_arc(centre, radius, a0, sweep), centre


def turn_onto(router: Router, p: np.ndarray, d: np.ndarray, target: np.ndarray, radius: float,
              extensions=(0.0, 0.5, 1.0, 1.5, 2.0, 3.0)) -> np.ndarray | None:
    """The shortest way from p, flying in direction d, to ``target``: straight on for a while
    (``extensions``, in turn radii, tried in turn while none works), a turn to one side, and a
    planned path from where the turn ends. None where nothing is free."""
    world = router.world
    p, d, target = np.asarray(p, float), unit(d), np.asarray(target, float)
    for ext in extensions:  # (in turn radii)
        best: tuple[float, np.ndarray] | None = None
        q0 = p + d * ext * radius
        if ext > 0 and not bool(world.segments_free(p[None], q0[None])[0]):
            break
        for right in (True, False):
            way = _turn_and_plan(router, q0, d, target, radius, right)
            if way is None:
                continue
            full = np.vstack([p[None], way]) if ext > 0 else way
            cost = length(full)
            if best is None or cost < best[0]:
                best = (cost, full)
        if best is not None:
            return best[1]
    return None


def _turn_and_plan(router: Router, p: np.ndarray, d: np.ndarray, target: np.ndarray, radius: float,
                   right: bool) -> np.ndarray | None:
    world = router.world
    aim = target
    path = router.path(p, target)
    if path is not None and len(path) > 1:
        aim = path[1]
    for _ in range(ITERATIONS):
        turn = tangent_turn(p, d, radius, right, aim)
        if turn is None:
            return None
        arc, _ = turn
        q = arc[-1]
        if len(arc) > 1 and not world.path_free(arc):
            return None
        path = router.path(q, target)
        if path is None:
            return None
        nxt = path[1] if len(path) > 1 else target
        if float(np.hypot(*(nxt - aim))) <= SETTLED_M:
            break
        aim = nxt
    if len(path) < 2:
        return arc
    # leave the circle exactly towards the planned path's first point (the path from there on
    # is the planner's; only its first segment changes, by the last settling step)
    turn = tangent_turn(p, d, radius, right, path[1])
    if turn is None:
        return None
    arc = turn[0]
    if len(arc) > 1 and not world.path_free(arc):
        return None
    if not bool(world.segments_free(arc[-1][None], path[1][None])[0]):
        return None
    return np.vstack([arc, path[1:]])


__all__ = ["Router", "turn_onto", "tangent_turn", "circle_arc", "heading_vector", "bearing_of", "unit", "length"]
