"""Scenario -> planner -> smoother, timed: the library call behind `mavplan plan` and the bench.

Each planner's roadmap is built once per seed (``build_s``) and then serves every query
(``query_s``); smoothing is timed on its own (``smooth_s``). Random streams are derived from
(seed, planner name, query), so a run is reproducible and adding a planner or a query does
not change the others' results.
"""

from __future__ import annotations

import dataclasses
import math
import time
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from mavplan.errors import MavplanError
from mavplan.planners.graph import path_length
from mavplan.planners import get_planner
from mavplan.planners.base import Planner, Roadmap, parse_params
from mavplan.progress import step
from mavplan.scenario.model import Scenario
from mavplan.planning.smoothing.paths import dedupe
from mavplan.planning.smoothing.shortcut import shortcut
from mavplan.planning.smoothing.smooth import SmoothOptions, SmoothReport, smooth
from mavplan.world.free_space import World


class PlannerFault(MavplanError):
    """A planner returned a path that its own world says is not free: a bug, never hidden."""

    exit_code = 1


@dataclass
class QueryResult:
    query: int
    planner: str
    found: bool
    start: tuple[float, float]
    goal: tuple[float, float]
    path: np.ndarray | None
    smoothed: np.ndarray | None
    length_m: float | None
    smoothed_length_m: float | None
    min_clearance_m: float | None
    build_s: float
    query_s: float
    smooth_s: float
    roadmap: dict[str, int] | None
    reason: str | None = None
    # Smallest turn radius flown when a turn radius was asked for (0: some corner stayed sharp;
    # inf: no corner needed rounding); None without --turn-radius.
    min_turn_radius_m: float | None = None
    # Length the short-leg merge added (m): the smoothed path is at most this much longer than
    # the raw one (without a turn radius), and it is at most 0.1 % of the path by default.
    merge_added_m: float = 0.0
    # The world it was planned in (which obstacles block: mavplan.scenario.heights) and its cruise
    # altitude, m above home; set by mavplan.planning.queries.
    world: Any = field(default=None, repr=False, compare=False)
    altitude_m: float | None = None
    # Without a path: "unreachable" (no collision-free path exists at all) or "planner" (one
    # exists, and the planner's roadmap missed it).
    no_path_reason: str | None = None

    def to_json(self) -> dict[str, Any]:
        """The result contract (see README): plain JSON types, local metres."""
        out: dict[str, Any] = {
            "query": self.query, "planner": self.planner, "found": self.found,
            "start": list(self.start), "goal": list(self.goal),
            "path": _points(self.path), "smoothed": _points(self.smoothed),
            "length_m": _num(self.length_m), "smoothed_length_m": _num(self.smoothed_length_m),
            "min_clearance_m": _num(self.min_clearance_m),
            "build_s": self.build_s, "query_s": self.query_s, "smooth_s": self.smooth_s,
            "roadmap": self.roadmap,
        }
        if not self.found:
            out["reason"] = self.reason
            out["no_path_reason"] = self.no_path_reason
        if self.min_turn_radius_m is not None:
            out["min_turn_radius_m"] = _num(self.min_turn_radius_m)
        if self.altitude_m is not None:
            out["altitude_m"] = float(self.altitude_m)
        if self.world is not None and self.world.overflown:
            # the scenario's obstacles (by index) that this path goes round; the others it flies over
            out["blocking"] = [int(i) for i in self.world.blocking_indices()]
        return out


@dataclass
class PlannerRun:
    """One planner built for one seed, and its results on the chosen queries."""

    planner: Planner
    results: list[QueryResult]
    build_s: float

    @property
    def roadmap(self) -> Roadmap | None:
        return self.planner.roadmap


def build_rng(seed: int, planner: str) -> np.random.Generator:
    return np.random.default_rng([seed, zlib.crc32(planner.encode())])


def query_rng(seed: int, planner: str, query: int) -> np.random.Generator:
    return np.random.default_rng([seed, zlib.crc32(planner.encode()), query + 1])


def planner_params(scenario: Scenario, planner: str, overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """Scenario file parameters for a planner, overridden by command-line ones."""
    return {**scenario.planners.get(planner, {}), **(overrides or {})}


def run_planner(scenario: Scenario, world: World, planner: str, queries: Sequence[int] | None = None,
                seed: int = 0, params: dict[str, Any] | None = None,
                smoothing: SmoothOptions = SmoothOptions(),
                on_built: Callable[[Planner], None] | None = None,
                on_result: Callable[["QueryResult"], None] | None = None) -> PlannerRun:
    """Build one planner and answer the chosen queries (default: all), timing each stage.
    ``on_built`` is given the planner once it is built, before the queries (figures start
    drawing its roadmap then), and ``on_result`` each query's result as soon as it is smoothed."""
    cls = get_planner(planner)
    # Check each source of parameters under its own name, so that a message says whether the
    # scenario file or the command line is wrong; then merge.
    parse_params(cls, scenario.planners.get(planner, {}), f"{scenario.file}: planners.{planner}")
    parse_params(cls, params or {}, f"--param {planner}")
    instance = cls.from_dict(world, planner_params(scenario, planner, params), f"planners.{planner}")
    with step("preparing the world's indexes"):
        world.prepare()  # world set-up (indexes, distance field) is not the planner's build time
    if instance.taut_paths:
        # Already shortest in their class: only rounding, leg splitting and the final check apply.
        smoothing = dataclasses.replace(smoothing, shortcut=False, tauten=False)
    with step(f"{planner}: building the roadmap"):
        t0 = time.perf_counter()
        instance.build(build_rng(seed, planner))
        build_s = time.perf_counter() - t0
    if on_built is not None:
        on_built(instance)
    stats = instance.roadmap.stats() if instance.roadmap is not None else None
    chosen = range(len(scenario.queries)) if queries is None else queries
    results = []
    for q in chosen:
        results.append(_answer(scenario, world, instance, planner, q, seed, smoothing, build_s, stats))
        if on_result is not None:
            on_result(results[-1])
    return PlannerRun(instance, results, build_s)


def plan_scenario(scenario: Scenario, world: World, planner: str = "prm", queries: Sequence[int] | None = None,
                  seed: int = 0, params: dict[str, Any] | None = None,
                  smoothing: SmoothOptions = SmoothOptions()) -> list[QueryResult]:
    """Results of one planner on the chosen queries (the short form of run_planner)."""
    return run_planner(scenario, world, planner, queries, seed, params, smoothing).results


def _answer(scenario: Scenario, world: World, planner: Planner, name: str, index: int, seed: int,
            smoothing: SmoothOptions, build_s: float, stats: dict[str, int] | None) -> QueryResult:
    q = scenario.queries[index]
    start, goal = np.asarray(q.start, float), np.asarray(q.goal, float)
    t0 = time.perf_counter()
    outcome = planner.query(start, goal, query_rng(seed, name, index))
    query_s = time.perf_counter() - t0
    common = dict(query=index, planner=name, start=q.start, goal=q.goal, build_s=build_s, query_s=query_s,
                  roadmap=stats)
    if not outcome.found:
        kind, reason = explain_no_path(world, planner, start, goal, outcome.reason)
        return QueryResult(found=False, path=None, smoothed=None, length_m=None, smoothed_length_m=None,
                           min_clearance_m=None, smooth_s=0.0, reason=reason, no_path_reason=kind, **common)
    report = SmoothReport()
    t0 = time.perf_counter()
    best = None
    for candidate in _worth_smoothing(world, name, index, (outcome.path, *outcome.alternatives), smoothing):
        raw = np.asarray(candidate, float)
        candidate_report = SmoothReport()
        smoothed = smooth(world, raw, smoothing, candidate_report)
        if best is None or _better(smoothed, candidate_report, best[1], report, smoothing.turn_radius):
            best, report = (raw, smoothed), candidate_report
    smooth_s = time.perf_counter() - t0
    raw, smoothed = best
    return QueryResult(found=True, path=raw, smoothed=smoothed, length_m=path_length(raw),
                       smoothed_length_m=path_length(smoothed), min_clearance_m=world.path_clearance(smoothed),
                       smooth_s=smooth_s, min_turn_radius_m=report.min_turn_radius,
                       merge_added_m=report.merge_added, **common)


def answer_query(scenario: Scenario, world: World, planner: Planner, name: str, index: int, seed: int,
                 smoothing: SmoothOptions) -> QueryResult:
    """One more query on a planner that run_planner built (a flight that plans leg after leg
    from where the last one left the vehicle)."""
    if planner.taut_paths:
        smoothing = dataclasses.replace(smoothing, shortcut=False, tauten=False)
    return _answer(scenario, world, planner, name, index, seed, smoothing, 0.0, None)


def _better(path: np.ndarray, rep: SmoothReport, best: np.ndarray, best_rep: SmoothReport,
            turn_radius: float | None) -> bool:
    """Whether a smoothed candidate beats the best so far: with a turn radius asked for (a
    plane), one that flies every turn at that radius first; then the shorter."""
    if turn_radius:
        def falls_short(r: SmoothReport) -> bool:
            return r.min_turn_radius is not None and r.min_turn_radius < turn_radius - 1e-6

        short, best_short = falls_short(rep), falls_short(best_rep)
        if short != best_short:
            return not short
    return path_length(path) < path_length(best) - 1e-9


def _worth_smoothing(world: World, name: str, index: int, candidates: Sequence[np.ndarray],
                     smoothing: SmoothOptions) -> list[np.ndarray]:
    """The routes to smooth in full: all of them when they are few, else the
    ``smoothing.candidates`` whose greedy shortcut is shortest (a cheap first stage of the
    smoothing, within a few per cent of what tautening reaches in each route's class)."""
    paths = [np.asarray(c, float) for c in candidates]
    for raw in paths:
        if not world.path_free(raw):
            raise PlannerFault(f"planner {name} returned a path that is not collision-free (query {index})")
    if len(paths) <= smoothing.candidates or not smoothing.shortcut:
        return paths
    shortcut_lengths = [path_length(shortcut(world, dedupe(p))) if len(dedupe(p)) > 2 else path_length(p)
                        for p in paths]
    keep = sorted(np.argsort(shortcut_lengths, kind="stable")[: max(smoothing.candidates, 1)])
    return [paths[k] for k in keep]


def explain_no_path(world: World, planner: Planner, start: np.ndarray, goal: np.ndarray,
                    reason: str | None) -> tuple[str, str]:
    """("unreachable" | "planner", message) for a query the planner found no path for.

    Free space decides, not the planner: if start and goal are in different regions of it, no
    path exists, and the message names what walls them apart; otherwise the roadmap missed a
    path, and the message says what to change."""
    separation = world.regions.separation(start, goal)
    if separation is not None:
        return "unreachable", separation.describe(world)
    advice = f": try {planner.missed_path_advice}" if planner.missed_path_advice else ""
    return "planner", f"{reason or 'no route found'}; a path exists in free space, so the roadmap missed it{advice}"


def result_document(scenario: Scenario, seed: int, results: Sequence[QueryResult]) -> dict[str, Any]:
    return {"scenario": scenario.name, "scenario_file": scenario_reference(scenario), "seed": seed,
            "results": [r.to_json() for r in results]}


def scenario_reference(scenario: Scenario) -> str:
    """How a result file points back at its scenario: an absolute path or "<builtin>/NAME"."""
    if scenario.file.startswith("<builtin>/"):
        return scenario.file
    return str(Path(scenario.file).resolve())


def _points(path: np.ndarray | None) -> list[list[float]] | None:
    return None if path is None else [[float(x), float(y)] for x, y in path]


def _num(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)
