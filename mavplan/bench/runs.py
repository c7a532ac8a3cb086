"""One run and its record: what a worker executes.

A RunSpec names a scenario (by ScenarioSource), a planner, a seed and the queries; execute() runs
it in this process, on the World cached for that scenario, after an untimed warm-up of the
planner, and returns one RunRecord per query (with the peak memory of an untimed repeat).
Everything here is importable and picklable by reference, so process-pool and Dask workers can
run it.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
import tracemalloc
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from mavplan.bench.ompl import is_ompl, run_ompl
from mavplan.errors import MavplanError
from mavplan.scenario.generate import generate_scenario
from mavplan.planning.pipeline import QueryResult, run_planner
from mavplan.scenario.files import load_scenario
from mavplan.scenario.model import Scenario
from mavplan.planning.smoothing.smooth import SmoothOptions
from mavplan.world.checks import check_queries
from mavplan.world.free_space import World

CLEARANCE_TOL = 1e-6  # m


class BenchError(MavplanError):
    """Bad bench input, or an error raised inside a worker (re-raised as one line)."""

    def __init__(self, message: str, exit_code: int = 2):
        super().__init__(message)
        self.exit_code = exit_code

    def __reduce__(self):
        return (BenchError, (str(self), self.exit_code))


# ------------------------------------------------------------------------------ specs


@dataclass(frozen=True)
class ScenarioSource:
    """Where a worker finds its scenario: a file (None: the built-in paper scenario) or the
    arguments of mavplan.scenario.generate. Small, picklable and hashable, so it is the cache key."""

    path: str | None = None
    generate: tuple[int, float, int, int] | None = None  # (n_obstacles, size m, queries, seed)

    def load(self) -> tuple[Scenario, World]:
        if self.generate is not None:
            n, size, queries, seed = self.generate
            try:
                scenario = generate_scenario(n, size, queries, seed)
            except ValueError as exc:
                raise BenchError(f"--generate: {exc}") from None
        else:
            scenario = load_scenario(self.path)
        world = World.from_scenario(scenario)
        check_queries(world, scenario)
        return scenario, world


@dataclass(frozen=True)
class RunSpec:
    """One unit of work: a planner built with one seed, answering some queries."""

    source: ScenarioSource
    planner: str
    seed: int
    queries: tuple[int, ...] | None = None  # None: every query
    params: tuple[tuple[str, Any], ...] = ()
    smoothing: SmoothOptions = SmoothOptions()
    memory: bool = True


@dataclass
class RunRecord:
    """What one run measured on one query (lengths in m, times in s, memory in MiB)."""

    scenario: str
    planner: str
    query: int
    seed: int
    start: tuple[float, float]
    goal: tuple[float, float]
    found: bool
    success: bool
    reason: str | None
    length_m: float | None
    smoothed_length_m: float | None
    min_clearance_m: float | None
    raw_free: bool | None
    smoothed_free: bool | None
    intrusion_m: float | None  # how far the final path comes inside the wingspan margin
    build_s: float
    query_s: float
    smooth_s: float
    peak_mem_mib: float | None
    roadmap_nodes: int | None
    roadmap_edges: int | None
    params: dict[str, Any]
    obstacles: int
    world_build_s: float
    worker_pid: int  # the process that ran it
    path: np.ndarray | None = field(default=None, repr=False)
    smoothed: np.ndarray | None = field(default=None, repr=False)
    optimum_m: float | None = None
    ratio: float | None = None  # raw length / optimum
    smoothed_ratio: float | None = None  # smoothed length / optimum

    @property
    def total_s(self) -> float:
        return self.build_s + self.query_s + self.smooth_s

    def row(self) -> dict[str, Any]:
        """Flat values for bench.csv (no paths)."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name not in ("path", "smoothed")}
        out["start"], out["goal"] = " ".join(map(_g, self.start)), " ".join(map(_g, self.goal))
        out["params"] = " ".join(f"{k}={v}" for k, v in sorted(self.params.items()))
        out["total_s"] = self.total_s
        return out

    def to_json(self) -> dict[str, Any]:
        out = {f.name: _plain(getattr(self, f.name)) for f in dataclasses.fields(self)}
        out["total_s"] = self.total_s
        return out


# ------------------------------------------------------------------------------ one run (in a worker)

_WORLDS: dict[ScenarioSource, tuple[Scenario, World, float]] = {}
_WORLD_CACHE_SIZE = 4
_WARMED: set[str] = set()  # planners already run once in this process


def remember_world(source: ScenarioSource, scenario: Scenario, world: World, build_s: float = 0.0) -> None:
    """Seed this process's cache (the parent has already built the world it runs in-process)."""
    _warm(world)
    _WORLDS[source] = (scenario, world, build_s)


def world_for(source: ScenarioSource) -> tuple[Scenario, World, float]:
    """This process's World for a scenario, built on first use and then reused."""
    if source not in _WORLDS:
        while len(_WORLDS) >= _WORLD_CACHE_SIZE:
            _WORLDS.pop(next(iter(_WORLDS)))
        t0 = time.perf_counter()
        scenario, world = source.load()
        _warm(world)
        _WORLDS[source] = (scenario, world, time.perf_counter() - t0)
    return _WORLDS[source]


def _warm(world: World) -> None:
    """Compute the world's lazy parts now, so that the first run in a worker is not charged."""
    world.corners
    world.corner_tree


def plan(spec: RunSpec, scenario: Scenario, world: World) -> list[QueryResult]:
    params = dict(spec.params)
    if is_ompl(spec.planner):
        return run_ompl(scenario, world, spec.planner, spec.queries, spec.seed, params)
    return run_planner(scenario, world, spec.planner, spec.queries, spec.seed, params, spec.smoothing).results


def execute(spec: RunSpec) -> list[RunRecord]:
    """Run one spec: timed, then (if asked) repeated untimed under tracemalloc for peak memory."""
    try:
        scenario, world, world_s = world_for(spec.source)
        warm_up(spec, scenario, world)
        results = plan(spec, scenario, world)
        # tracemalloc sees Python and numpy allocations only: OMPL's are C++ and invisible to it.
        measurable = spec.memory and not is_ompl(spec.planner)
        peak = peak_memory(lambda: plan(spec, scenario, world)) if measurable else None
        return [make_record(spec, scenario, world, world_s, r, peak) for r in results]
    except MavplanError as exc:  # one picklable line, whatever the subclass's constructor takes
        raise BenchError(str(exc), exc.exit_code) from None


def warm_up(spec: RunSpec, scenario: Scenario, world: World) -> None:
    """Run a planner once, untimed, before its first timed run in this process: first calls into
    Qhull, csgraph and friends cost up to ten times a normal run and say nothing about the planner."""
    if spec.planner in _WARMED:
        return
    first = spec.queries[:1] if spec.queries else (0,)
    plan(dataclasses.replace(spec, queries=first), scenario, world)
    _WARMED.add(spec.planner)


def peak_memory(fn: Callable[[], Any]) -> float:
    """Peak traced allocation (MiB) while ``fn`` runs."""
    was_tracing = tracemalloc.is_tracing()
    if not was_tracing:
        tracemalloc.start()
    tracemalloc.reset_peak()
    base = tracemalloc.get_traced_memory()[0]
    try:
        fn()
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        if not was_tracing:
            tracemalloc.stop()
    return max(peak - base, 0) / 2**20


def make_record(spec: RunSpec, scenario: Scenario, world: World, world_s: float, r: QueryResult,
                peak: float | None) -> RunRecord:
    """A QueryResult checked against the world: any collision is recorded, never hidden."""
    raw_free = smoothed_free = intrusion = None
    if r.found:
        raw_free = world.path_free(r.path)
        smoothed_free = world.path_free(r.smoothed)
        clearance = r.min_clearance_m if r.min_clearance_m is not None else math.inf
        intrusion = max(0.0, world.inflation - clearance) if math.isfinite(clearance) else 0.0
    success = bool(r.found and smoothed_free and intrusion is not None and intrusion <= CLEARANCE_TOL)
    stats = r.roadmap or {}
    return RunRecord(
        scenario=scenario.name, planner=r.planner, query=r.query, seed=spec.seed, start=tuple(r.start),
        goal=tuple(r.goal), found=r.found, success=success, reason=r.reason, length_m=r.length_m,
        smoothed_length_m=r.smoothed_length_m, min_clearance_m=r.min_clearance_m, raw_free=raw_free,
        smoothed_free=smoothed_free, intrusion_m=intrusion, build_s=r.build_s, query_s=r.query_s,
        smooth_s=r.smooth_s, peak_mem_mib=peak, roadmap_nodes=stats.get("nodes"), roadmap_edges=stats.get("edges"),
        params=dict(spec.params), obstacles=len(scenario.obstacles), world_build_s=world_s,
        worker_pid=os.getpid(), path=r.path, smoothed=r.smoothed)


# ------------------------------------------------------------------------------ small helpers


def _plain(v: Any) -> Any:
    """JSON-ready: arrays to lists, non-finite floats to None."""
    if isinstance(v, np.ndarray):
        return [[float(x) for x in p] for p in v] if v.ndim == 2 else [float(x) for x in v]
    if isinstance(v, tuple):
        return [_plain(x) for x in v]
    if isinstance(v, (float, np.floating)):
        return float(v) if math.isfinite(v) else None
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (np.bool_,)):
        return bool(v)
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    return v


def _g(x: float) -> str:
    return f"{x:g}"
