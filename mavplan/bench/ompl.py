"""OMPL's planners on mavplan's world, so that `mavplan bench` compares both on the same queries.

``ompl:NAME`` runs ``ompl.geometric.NAME`` over a 2-D RealVectorStateSpace bounded by the
scenario's area. Validity is mavplan's: the state validity checker asks whether a point lies in
the world's free space, and the motion validator tests each straight motion exactly with
``World.segments_free`` (``motion: exact``, the default). ``motion: discrete`` keeps OMPL's own
DiscreteMotionValidator, which samples states along a motion at ``resolution`` (a fraction of
the space's extent) and can therefore cut corners that fall between two samples.

Roadmap planners (PRM, PRMstar, LazyPRM...) are grown to ``milestones`` states in the build step
(by default the node count of mavplan's ``prm`` for the same scenario, for the speed
comparison). Feasibility planners (PRM, RRTConnect, ...) stop at the first exact solution of
each query, or after ``time`` seconds; optimizing ones (PRMstar, RRTstar, BITstar, ...) use
all of ``time`` to improve it. Raw paths are
simplified with OMPL's ``PathSimplifier.simplifyMax``. Paths are returned as they are: the
bench checks them against the world and reports any collision instead of hiding it.

OMPL seeds its random generators itself, once per process, so ``seed`` does not make OMPL runs
reproducible; it only labels them.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from types import ModuleType
from typing import Any, Sequence

import numpy as np
import shapely

from mavplan.errors import MavplanError
from mavplan.planners.graph import path_length
from mavplan.planning.pipeline import QueryResult, planner_params
from mavplan.planners.base import PlannerError, param, parse_params
from mavplan.scenario.model import Scenario
from mavplan.world.free_space import World

PREFIX = "ompl:"
INSTALL_HINT = "pip install -e '.[ompl]'"
ROADMAP_PLANNERS = ("PRM", "PRMstar", "LazyPRM", "LazyPRMstar", "SPARS", "SPARStwo")
OPTIMIZING = ("PRMstar", "LazyPRMstar", "RRTstar", "InformedRRTstar", "SORRTstar", "BITstar", "ABITstar",
              "AITstar", "EITstar", "AORRTC", "FMT", "BFMT", "LBTRRT", "RRTXstatic", "CForest")
DEFAULT_MILESTONES = 1500


class OmplUnavailable(MavplanError):
    """An ``ompl:*`` planner was asked for but the ompl Python package is not installed."""


def is_ompl(name: str) -> bool:
    return name.startswith(PREFIX)


def load_ompl(name: str = "ompl:*") -> tuple[ModuleType, ModuleType, ModuleType]:
    """ompl.base, ompl.geometric and ompl.util, or a one-line error that says how to install them."""
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError:
        raise OmplUnavailable(f"planner {name!r} needs the ompl Python package, which is not installed: "
                              f"{INSTALL_HINT}") from None
    ou.setLogLevel(ou.LOG_ERROR)
    return ob, og, ou


def ompl_planners(asked: str = "ompl:*") -> list[str]:
    """Every geometric planner the installed bindings provide, as ``ompl:NAME``."""
    ob, og, _ = load_ompl(asked)
    names = [n for n in dir(og) if isinstance(getattr(og, n), type) and issubclass(getattr(og, n), ob.Planner)]
    return [PREFIX + n for n in sorted(names)]


def check_ompl_name(name: str) -> None:
    """Fail early (before any run) on a missing package or an unknown OMPL planner."""
    known = ompl_planners(name)
    if name not in known:
        raise PlannerError(f"unknown OMPL planner {name!r} (available: {', '.join(known)})")


@dataclass(frozen=True)
class OmplParams:
    milestones: int | None = param(None, minimum=2, maximum=10_000_000, whole=True,
                                   doc="roadmap planners: states grown in the build (default: mavplan prm's nodes)")
    time: float = param(1.0, minimum=1e-3, maximum=3600.0, doc="seconds per query (feasibility planners: at most)")
    motion: str = param("exact", choices=("exact", "discrete"), doc="exact segment tests, or OMPL's sampling")
    resolution: float = param(0.01, minimum=1e-6, maximum=1.0,
                              doc="discrete motion checks: step as a fraction of the space's extent")
    simplify: bool = param(True, doc="simplify with PathSimplifier.simplifyMax")


class _ParamsOwner:
    """What parse_params needs from a planner class: its name and Params."""

    Params = OmplParams

    def __init__(self, name: str):
        self.name = name


def parse_ompl_params(scenario: Scenario, name: str, overrides: dict[str, Any] | None = None,
                      where: str | None = None) -> OmplParams:
    values = planner_params(scenario, name, overrides)
    return parse_params(_ParamsOwner(name), values, where or f"{scenario.file}: planners.{name}")  # type: ignore[arg-type]


def default_milestones(scenario: Scenario) -> int:
    """The node count mavplan's prm uses on this scenario (what OMPL's PRM is grown to)."""
    return int(planner_params(scenario, "prm").get("nodes", DEFAULT_MILESTONES))


def space_information(ob: ModuleType, world: World):
    """A 2-D RealVectorStateSpace bounded by the world's area, and a SpaceInformation over it
    (with no validity checker yet); the three objects, which must be kept alive together."""
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    x0, y0, x1, y1 = world.area.bounds
    bounds.setLow(0, x0), bounds.setLow(1, y0), bounds.setHigh(0, x1), bounds.setHigh(1, y1)
    space.setBounds(bounds)
    return space, bounds, ob.SpaceInformation(space)


class _Space:
    """One OMPL SpaceInformation over a world: bounds, validity checker and motion validator."""

    def __init__(self, ob: ModuleType, world: World, p: OmplParams):
        space, bounds, si = space_information(ob, world)
        free = world.free  # prepared: a scalar test is one GEOS call
        si.setStateValidityChecker(lambda s: bool(shapely.intersects_xy(free, s[0], s[1])))
        if p.motion == "exact":
            self.validator = _exact_validator(ob, si, world)
            si.setMotionValidator(self.validator)
        else:
            si.setStateValidityCheckingResolution(p.resolution)
        si.setup()
        self.space, self.bounds, self.si = space, bounds, si

    def state(self, xy: Sequence[float]):
        s = self.si.allocState()
        s[0], s[1] = float(xy[0]), float(xy[1])
        return s


def _exact_validator(ob: ModuleType, si, world: World):
    class ExactMotionValidator(ob.MotionValidator):
        """A motion is valid when the straight segment lies in free space (one exact test)."""

        def checkMotion(self, a, b) -> bool:  # noqa: N802 - OMPL's name
            return bool(world.segments_free(np.array([[a[0], a[1]]]), np.array([[b[0], b[1]]]))[0])

    return ExactMotionValidator(si)


def run_ompl(scenario: Scenario, world: World, name: str, queries: Sequence[int] | None = None,
             seed: int = 0, params: dict[str, Any] | None = None) -> list[QueryResult]:
    """Build OMPL planner ``name`` once and answer the chosen queries, timing each stage."""
    ob, og, _ = load_ompl(name)
    check_ompl_name(name)
    p = parse_ompl_params(scenario, name, params)
    short = name[len(PREFIX):]
    t0 = time.perf_counter()
    space = _Space(ob, world, p)
    planner = getattr(og, short)(space.si)
    planner.setProblemDefinition(ob.ProblemDefinition(space.si))  # setup() needs one
    planner.setup()
    roadmap = short in ROADMAP_PLANNERS and hasattr(planner, "growRoadmapPtc")
    if roadmap:
        target = p.milestones or default_milestones(scenario)
        planner.growRoadmapPtc(ob.PlannerTerminationCondition(lambda: planner.milestoneCount() >= target))
    build_s = time.perf_counter() - t0
    chosen = range(len(scenario.queries)) if queries is None else queries
    out = []
    for index in chosen:
        out.append(_answer(ob, og, space, planner, name, scenario, world, index, p, roadmap, build_s))
    return out


def _answer(ob, og, space: _Space, planner, name: str, scenario: Scenario, world: World, index: int,
            p: OmplParams, roadmap: bool, build_s: float) -> QueryResult:
    q = scenario.queries[index]
    si = space.si
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(space.state(q.start), space.state(q.goal))
    short = name[len(PREFIX):]
    if short in OPTIMIZING:
        pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    if roadmap:
        planner.clearQuery()  # keep the roadmap, forget the last query
    else:
        planner.clear()  # trees start afresh for every query
    planner.setProblemDefinition(pdef)
    if short in OPTIMIZING:
        stop = ob.timedPlannerTerminationCondition(p.time)
    else:
        stop = ob.plannerOrTerminationCondition(ob.timedPlannerTerminationCondition(p.time),
                                                ob.exactSolnPlannerTerminationCondition(pdef))
    t0 = time.perf_counter()
    planner.solve(stop)
    query_s = time.perf_counter() - t0
    stats = {"nodes": int(planner.milestoneCount()), "edges": int(planner.edgeCount())} if roadmap else None
    common = dict(query=index, planner=name, start=q.start, goal=q.goal, build_s=build_s, query_s=query_s,
                  roadmap=stats)
    if not pdef.hasExactSolution():
        why = "only an approximate solution" if pdef.hasApproximateSolution() else "no solution"
        return QueryResult(found=False, path=None, smoothed=None, length_m=None, smoothed_length_m=None,
                           min_clearance_m=None, smooth_s=0.0, reason=f"OMPL found {why} in {p.time:g} s", **common)
    solution = pdef.getSolutionPath()
    raw = _coords(solution)
    t0 = time.perf_counter()
    simplified = og.PathGeometric(solution)
    if p.simplify:
        og.PathSimplifier(si).simplifyMax(simplified)
    smooth_s = time.perf_counter() - t0
    smoothed = _coords(simplified)
    return QueryResult(found=True, path=raw, smoothed=smoothed, length_m=path_length(raw),
                       smoothed_length_m=path_length(smoothed), min_clearance_m=world.path_clearance(smoothed),
                       smooth_s=smooth_s, **common)


def _coords(path) -> np.ndarray:
    return np.array([[s[0], s[1]] for s in path.getStates()], float).reshape(-1, 2)
