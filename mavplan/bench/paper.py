"""The paper bench: every planner on every query of one scenario, many seeds, with ratios to the optimum.

run_bench() validates the planners and their parameters, computes the exact optimum of every
query once (visibility graph), runs planners x queries x seeds through an executor and returns
a Bench; mavplan.bench.report and mavplan.bench.figures turn it into files.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from mavplan.bench.executors import Execution, Progress, run_specs
from mavplan.bench.ompl import check_ompl_name, is_ompl, parse_ompl_params
from mavplan.bench.runs import BenchError, RunRecord, RunSpec, ScenarioSource, remember_world, warm_up
from mavplan.planning.pipeline import run_planner
from mavplan.progress import step
from mavplan.planners import available, get_planner
from mavplan.planners.base import parse_params
from mavplan.errors import ScenarioError
from mavplan.scenario.model import Scenario
from mavplan.world.free_space import World

# What the paper reports (section 3.3, Figs. 22-23; MATLAB, hardware not stated): averages only.
PAPER = {
    "prm": {"label": "PRM, 1500 nodes", "roadmap_s": 24.0},
    "voronoi": {"label": "Voronoi + Dijkstra, 1000 points", "roadmap_s": 30.0},
    "lengths": "no large differences between the two planners",
}


# ------------------------------------------------------------------------------ the paper bench


@dataclass
class Optimum:
    query: int
    length_m: float | None
    path: np.ndarray | None


@dataclass
class Bench:
    """One finished bench: what ran, how, and every record."""

    scenario: Scenario
    world: World
    source: ScenarioSource
    planners: list[str]
    runs: int
    seed: int
    optimum: list[Optimum]
    records: list[RunRecord]
    execution: Execution
    memory: bool


def resolve_planners(names: Iterable[str]) -> list[str]:
    """Validate planner names before anything runs (unknown names, OMPL not installed)."""
    out: list[str] = []
    for name in names:
        name = name.strip()
        if not name or name in out:
            continue
        if is_ompl(name):
            check_ompl_name(name)
        else:
            get_planner(name)
        out.append(name)
    if not out:
        raise BenchError("--planners: no planner given")
    return out


def check_params(scenario: Scenario, planners: Sequence[str], overrides: dict[str, dict[str, Any]]) -> None:
    """Parameter overrides must name a planner being run and parse as that planner's parameters."""
    for name in overrides:
        if name not in planners:
            raise BenchError(f"--param {name}.*: planner {name!r} is not being run (running: {', '.join(planners)})")
    known = set(available())
    for name in scenario.planners:
        if not is_ompl(name) and name not in known:
            raise ScenarioError(scenario.file, f"planners.{name}",
                                f"unknown planner (known: {', '.join(sorted(known))}, ompl:NAME)")
    for name in planners:
        # Each source of parameters under its own name: the message says which one is wrong.
        if is_ompl(name):
            parse_ompl_params(scenario, name)
            parse_ompl_params(scenario, name, overrides.get(name), where=f"--param {name}")
        else:
            parse_params(get_planner(name), scenario.planners.get(name, {}), f"{scenario.file}: planners.{name}")
            parse_params(get_planner(name), overrides.get(name, {}), f"--param {name}")


def compute_optimum(scenario: Scenario, world: World) -> list[Optimum]:
    """The exact shortest collision-free length of every query (visibility graph, once)."""
    results = run_planner(scenario, world, "visibility", None, 0).results
    return [Optimum(r.query, r.length_m if r.found else None, r.path if r.found else None) for r in results]


def with_ratios(records: list[RunRecord], optimum: Sequence[Optimum]) -> list[RunRecord]:
    by_query = {o.query: o.length_m for o in optimum}
    for r in records:
        best = by_query.get(r.query)
        r.optimum_m = best
        if best and best > 0:
            r.ratio = r.length_m / best if r.length_m is not None else None
            r.smoothed_ratio = r.smoothed_length_m / best if r.smoothed_length_m is not None else None
    return records


def bench_specs(source: ScenarioSource, planners: Sequence[str], n_queries: int, runs: int, seed: int,
                overrides: dict[str, dict[str, Any]], memory: bool = True) -> list[RunSpec]:
    """planners x queries x runs, seeds seed..seed+runs-1 (planners interleaved for load balance)."""
    specs = []
    for q in range(n_queries):
        for r in range(runs):
            for name in planners:
                specs.append(RunSpec(source, name, seed + r, (q,), tuple(sorted(overrides.get(name, {}).items())),
                                     memory=memory))
    return specs


def run_bench(source: ScenarioSource, planners: Sequence[str], runs: int = 10, seed: int = 0,
              overrides: dict[str, dict[str, Any]] | None = None, workers: int = 1, executor: str = "process",
              scheduler: str | None = None, memory: bool = True, progress: bool | None = None) -> Bench:
    """Every planner on every query ``runs`` times, with ratios to the optimum."""
    if runs < 1:
        raise BenchError(f"--runs: must be at least 1, got {runs}")
    t0 = time.perf_counter()
    scenario, world = source.load()  # messages name the file as the user gave it
    if source.path is not None:  # workers (possibly elsewhere, on Dask) get an absolute path
        source = dataclasses.replace(source, path=str(Path(source.path).resolve()))
    remember_world(source, scenario, world, time.perf_counter() - t0)
    planners = resolve_planners(planners)
    overrides = overrides or {}
    check_params(scenario, planners, overrides)
    with step("optimum (visibility graph)"):
        optimum = compute_optimum(scenario, world)
    specs = bench_specs(source, planners, len(scenario.queries), runs, seed, overrides, memory)
    if executor == "process":  # forked workers inherit the warm planners along with the world
        for spec in {s.planner: s for s in reversed(specs)}.values():
            warm_up(spec, scenario, world)
    bar = Progress(len(specs), "bench", enabled=progress)
    records, execution = run_specs(specs, workers, executor, scheduler, bar)
    order = {name: i for i, name in enumerate(planners)}
    records.sort(key=lambda r: (order[r.planner], r.query, r.seed))
    return Bench(scenario, world, source, list(planners), runs, seed, optimum, with_ratios(records, optimum),
                 execution, memory)
