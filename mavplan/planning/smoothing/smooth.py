"""Path simplification that every planner's raw path passes through, without losing clearance.

Stages, each collision-checked in batches:

1. ``shortcut``: greedy line-of-sight jumps between raw vertices (one batched check per
   kept vertex).
2. ``tauten``: pull the path taut against the free-space corners near it. A vertex-only
   shortcut stops about 1 % above the optimum because roadmap nodes sit a little away from
   the obstacle corners the optimal path wraps; here the corners near the path (within a
   corridor, and within the triangle at each vertex where the path is slack, so that the
   search reaches as far as the raw path strays from taut) join the path's own vertices in a
   small visibility graph, and the shortest path there is taken, repeatedly, until it stops
   improving. Since the current path is always in that graph, the result is never longer.
3. ``merge_short_legs`` (on by default, ``min_leg``): runs of very short legs round the
   many-sided approximation of a rounded obstacle corner become a few corners just outside
   it. The only stage that may lengthen the path (by at most ``merge_budget``, 0.1 %).
4. ``round_corners`` (optional): circular arcs of a minimum turn radius, sampled into
   waypoints that circumscribe the arc; corners that touch an obstacle are pushed outward
   (with their neighbours) so the arc swings wide of it; where no push frees an arc, that
   corner's radius is reduced. The path may then be longer than the raw one. The smallest
   radius flown is reported.
5. ``split_legs`` (optional): no leg longer than ``max_leg``.

The result is verified against the world (free, at least the inflation distance from every
raw obstacle, and no longer than the raw path plus what the merge added, unless rounded)
before it is returned.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mavplan.errors import MavplanError
from mavplan.planners.graph import path_length
from mavplan.planning.smoothing.arcs import round_corners
from mavplan.planning.smoothing.legs import split_legs
from mavplan.planning.smoothing.merge import merge_short_legs
from mavplan.planning.smoothing.paths import CLEARANCE_TOL, dedupe
from mavplan.planning.smoothing.shortcut import shortcut
from mavplan.planning.smoothing.tauten import tauten
from mavplan.world.free_space import World

class SmoothingError(MavplanError):
    """The smoother could not produce a path it can vouch for (never silently unsafe)."""


@dataclass(frozen=True)
class SmoothOptions:
    shortcut: bool = True
    tauten: bool = True
    corridor: float | None = None  # m around the path to look for corners; default from the world
    max_tauten_rounds: int = 6
    min_leg: float | None = 1.0  # m; runs of shorter legs round a corner are merged; None or 0: off
    merge_budget: float = 1e-3  # the merge adds at most this fraction of the path's length
    turn_radius: float | None = None  # m; None: keep sharp corners
    arc_step_deg: float = 15.0  # heading change per sampled arc waypoint
    max_leg: float | None = None  # m; None: legs of any length
    # A planner's routes round different sides of the obstacles: this many are smoothed in
    # full, those with the shortest shortcut first (see mavplan.planning.pipeline).
    candidates: int = 5


@dataclass
class SmoothReport:
    """What the smoother did, for results and notes."""

    stages: dict[str, float] = field(default_factory=dict)  # stage -> length after it
    min_turn_radius: float | None = None
    merge_added: float = 0.0  # m the short-leg merge added (the only stage that may lengthen
    # the path, apart from rounding with a turn radius)


def smooth(world: World, path: np.ndarray, options: SmoothOptions = SmoothOptions(),
           report: SmoothReport | None = None) -> np.ndarray:
    """Smoothed copy of a collision-free raw path (same start and goal)."""
    path = dedupe(np.asarray(path, float).reshape(-1, 2))
    raw_length = path_length(path)
    report = report if report is not None else SmoothReport()
    report.stages["raw"] = raw_length
    if len(path) > 2 and options.shortcut:
        path = shortcut(world, path)
        report.stages["shortcut"] = path_length(path)
    if len(path) > 2 and options.tauten:
        path = tauten(world, path, options.corridor, options.max_tauten_rounds)
        report.stages["tauten"] = path_length(path)
    unmerged, before = path, path_length(path)
    # The short-leg merge unchecked first, as the final check tests the whole path anyway; if
    # that fails, the merges checked one by one; if that fails too, no merge.
    for checked in ((False, True, None) if len(path) > 2 and options.min_leg else (None,)):
        merged = unmerged if checked is None else merge_short_legs(
            world, unmerged, options.min_leg, max_added=options.merge_budget * before, checked=checked)
        added = 0.0 if merged is unmerged else max(0.0, path_length(merged) - before)
        if added > options.merge_budget * before + 1e-12:
            # The budget is spread over the runs by estimates; when a long --min-leg lets runs
            # span whole legs the total can still exceed it: then no merge rather than more.
            merged, added = unmerged, 0.0
        try:
            path = _round_and_verify(world, merged, options, raw_length + added, report)
        except SmoothingError:
            if merged is unmerged:
                raise
            continue
        break
    if merged is not unmerged:
        report.stages["merge"] = before + added
        report.merge_added = added
    if options.max_leg:
        # The inserted points lie on verified legs: re-testing them would only see rounding
        # noise (on a leg along the free-space boundary they fall 1e-15 m either side of it).
        path = split_legs(path, options.max_leg)
    return path


def _round_and_verify(world: World, path: np.ndarray, options: SmoothOptions, max_length: float,
                      report: SmoothReport) -> np.ndarray:
    """Round the corners if a turn radius is asked for, then the final check. With a turn
    radius the path may be longer than the raw one (swinging wide of the obstacles)."""
    if options.turn_radius and len(path) > 2:
        path, report.min_turn_radius = round_corners(world, path, options.turn_radius, options.arc_step_deg)
        report.stages["round"] = path_length(path)
        max_length = math.inf
    verify(world, path, max_length)
    return path


def verify(world: World, path: np.ndarray, max_length: float) -> None:
    """Refuse to return a path that is not free, too close to an obstacle, or longer than
    ``max_length`` (the raw length, plus what the short-leg merge added; inf with a radius)."""
    if not world.path_free(path):
        raise SmoothingError("smoothed path leaves free space (internal check failed)")
    clearance = world.path_clearance(path)
    if clearance < world.inflation - CLEARANCE_TOL:
        raise SmoothingError(f"smoothed path comes {clearance:.6f} m from an obstacle, "
                             f"less than the wingspan {world.inflation:g} m")
    if math.isfinite(max_length) and path_length(path) > max_length + 1e-9 * max(1.0, max_length):
        raise SmoothingError("smoothed path is longer than the raw path (internal check failed)")


