"""Paths between two points of a survey (a detour round an obstacle on a lane, a turn round a
bulge of the boundary, a transit between cells): the straight line where it is free, else a
path from one of mavplan's planners, built once for the whole survey and smoothed as `mavplan
plan` smooths, so that it keeps the wingspan. Answers are kept: the lane layout asks for a
detour's length, and the route then flies the same path."""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from mavplan.errors import MavplanError
from mavplan.planning.smoothing.smooth import SmoothOptions
from mavplan.scenario.model import Query, Scenario
from mavplan.world.free_space import World


class NoJoin(MavplanError):
    """No path joins two parts of a survey (exit code 3)."""

    exit_code = 3


class Joiner:
    """Straight lines or planned paths between points of ``world``, each asked once."""

    def __init__(self, scenario: Scenario, world: World, planner: str, seed: int = 0,
                 params: dict[str, Any] | None = None, turn_radius: float | None = None):
        self.scenario, self.world, self.planner_name = scenario, world, planner
        self.seed, self.params = seed, params
        self.smoothing = SmoothOptions(turn_radius=turn_radius)
        self.planner = None
        self.cache: dict[tuple, np.ndarray | None] = {}
        self.lengths: list[tuple[np.ndarray, np.ndarray, float]] = []  # planned: (a, b, length)
        self.planned = 0  # paths the planner found (not straight lines)
        self.seconds = 0.0
        self._graph: Any = None  # the visibility graph shortest() measures on

    @staticmethod
    def _key(a: np.ndarray, b: np.ndarray) -> tuple:
        return tuple(np.round(np.r_[a, b], 6))

    def paths(self, a: np.ndarray, b: np.ndarray) -> list[np.ndarray | None]:
        """The path from each a[i] to b[i] (None where there is none), straight where free."""
        a, b = np.asarray(a, float).reshape(-1, 2), np.asarray(b, float).reshape(-1, 2)
        keys = [self._key(p, q) for p, q in zip(a, b)]
        todo = [i for i, k in enumerate(keys) if k not in self.cache]
        if todo:
            idx = np.asarray(todo)
            straight = self.world.segments_free(a[idx], b[idx])
            for i, ok in zip(todo, straight):
                if ok:
                    self.cache[keys[i]] = np.array([a[i], b[i]])
            need = [i for i, ok in zip(todo, straight) if not ok]
            for i, path in zip(need, self._plan(a[need], b[need])):
                self.cache[keys[i]] = path
                self.lengths.append((a[i], b[i], length(path)))
        return [self.cache[k] for k in keys]

    def known(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The length of each planned path a[i] -> b[i] (either way) already asked for; inf
        where there is none (a straight line's length is its distance anyway)."""
        a, b = np.asarray(a, float).reshape(-1, 2), np.asarray(b, float).reshape(-1, 2)
        out = np.full(len(a), np.inf)
        for p, q, d in self.lengths:
            for u, v in ((p, q), (q, p)):
                hit = (np.abs(a - u).max(axis=1) < 1e-6) & (np.abs(b - v).max(axis=1) < 1e-6)
                out[hit] = d
        return out

    def shortest(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The length of the shortest way a[i] -> b[i] that keeps the wingspan (on the visibility
        graph of free space's corners: what the default planner flies, before its smoothing
        rounds the corners), the straight line's where it is free; inf where there is none. One
        Dijkstra from each distinct start, so that the order of a few cells can be judged by
        the lengths of all its possible transits, not by estimates."""
        a, b = np.asarray(a, float).reshape(-1, 2), np.asarray(b, float).reshape(-1, 2)
        out = np.hypot(*(b - a).T)
        blocked = np.flatnonzero(~self.world.segments_free(a, b)) if len(a) else np.zeros(0, int)
        if not len(blocked):
            return out
        t0 = time.perf_counter()
        vis = self._visibility()
        starts, which = np.unique(np.round(a[blocked], 6), axis=0, return_inverse=True)
        which = np.asarray(which).reshape(-1)
        goal_links = {}
        for k, start in enumerate(starts):
            dist = vis.graph.distances(vis.links(start))
            for i in blocked[which == k]:
                key = tuple(np.round(b[i], 6))
                if key not in goal_links:
                    goal_links[key] = vis.links(b[i])
                nodes, weights = goal_links[key]
                out[i] = float(np.min(dist[nodes] + weights)) if len(nodes) else np.inf
        self.seconds += time.perf_counter() - t0
        return out

    def _visibility(self):
        """The visibility planner on this world, built once (the joiner's own, where it is one)."""
        if self._graph is None:
            from mavplan.planners.base import get_planner
            from mavplan.planners.visibility import VisibilityPlanner

            if self.planner is None and self.planner_name == "visibility":
                from mavplan.planning.pipeline import run_planner

                # the joiner's own planner, built now (once) rather than a second one beside it
                sub = dataclasses.replace(self.scenario, queries=())
                self.planner = run_planner(sub, self.world, self.planner_name, [], self.seed, self.params,
                                           self.smoothing).planner
            if isinstance(self.planner, VisibilityPlanner):
                self._graph = self.planner
            else:
                vis = get_planner("visibility").from_dict(self.world, {}, "planners.visibility")
                vis.build(np.random.default_rng(self.seed))
                self._graph = vis
        return self._graph

    def path(self, a: np.ndarray, b: np.ndarray, what: str = "transit") -> np.ndarray:
        """The path from a to b, or the error that there is none."""
        found = self.paths(a, b)[0]
        if found is None:
            raise NoJoin(f"{self.scenario.file}: survey: no {what} from ({a[0]:.1f}, {a[1]:.1f}) to ({b[0]:.1f}, "
                         f"{b[1]:.1f}) m keeps the wingspan from the obstacles")
        return found

    def plain(self, a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
        """The path from a to b smoothed without a turn radius (a plane's join rounded later
        with the legs round it), straight where free; None where there is none."""
        key = ("plain",) + self._key(a, b)
        if key not in self.cache:
            if bool(self.world.segments_free(a[None], b[None])[0]):
                self.cache[key] = np.array([a, b], float)
            else:
                turn, self.smoothing = self.smoothing, SmoothOptions()
                try:
                    self.cache[key] = self._plan(a[None], b[None])[0]
                finally:
                    self.smoothing = turn
        return self.cache[key]

    def _plan(self, a: np.ndarray, b: np.ndarray) -> list[np.ndarray | None]:
        """Planned paths: the planner built on first use, then asked one query at a time."""
        if not len(a):
            return []
        from mavplan.planning.pipeline import answer_query, run_planner

        t0 = time.perf_counter()
        out: list[np.ndarray | None] = []
        queries = tuple(Query(tuple(map(float, p)), tuple(map(float, q))) for p, q in zip(a, b))
        sub = dataclasses.replace(self.scenario, queries=queries)
        if self.planner is None:
            run = run_planner(sub, self.world, self.planner_name, None, self.seed, self.params, self.smoothing)
            self.planner = run.planner
            results = run.results
        else:
            results = [answer_query(sub, self.world, self.planner, self.planner_name, i, self.seed, self.smoothing)
                       for i in range(len(queries))]
        for r in results:
            out.append(np.asarray(r.smoothed, float) if r.found else None)
            self.planned += int(r.found)
        if self.smoothing.turn_radius:
            out = [self._wider(p, q, path) for p, q, path in zip(a, b, out)]
        self.seconds += time.perf_counter() - t0
        return out

    def _wider(self, a: np.ndarray, b: np.ndarray, path: np.ndarray | None) -> np.ndarray | None:
        """A plane's path that turns tighter than its radius (the obstacles leave the arcs no
        room), planned again keeping half a radius, then a whole one, more from the obstacles
        (as `mavplan plan` does for a plane's query); the first that turns wide enough."""
        from mavplan.planning.pipeline import run_planner
        from mavplan.scenario.vehicles import flyable_radius

        radius = float(self.smoothing.turn_radius)
        if path is None or flyable_radius(path)[0] >= radius * (1 - 1e-3):
            return path
        sub = dataclasses.replace(self.scenario, queries=(Query(tuple(map(float, a)), tuple(map(float, b))),))
        for extra in (0.5 * radius, radius):
            wide = World(self.world.area, self.world.obstacles, self.world.inflation + extra)
            if not (wide.points_free(a[None])[0] and wide.points_free(b[None])[0]):
                # the ends keep only the wingspan: from the nearest points that keep the berth
                continue
            r = run_planner(sub, wide, self.planner_name, None, self.seed, self.params, self.smoothing).results[0]
            if r.found and flyable_radius(r.smoothed)[0] >= radius * (1 - 1e-3) and self.world.path_free(r.smoothed):
                return np.asarray(r.smoothed, float)
        return path


def length(path: np.ndarray | None) -> float:
    if path is None:
        return float("inf")
    return float(np.sum(np.hypot(*np.diff(np.asarray(path, float), axis=0).T))) if len(path) > 1 else 0.0


__all__ = ["Joiner", "NoJoin", "length"]
