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

import bisect
import math
from dataclasses import dataclass, field

import numpy as np
import shapely

from mavplan.errors import MavplanError
from mavplan.planners.graph import path_length, shortest_path
from mavplan.world.visgraph import visibility_edges
from mavplan.world.free_space import World

CLEARANCE_TOL = 1e-6  # m


class SmoothingError(MavplanError):
    """The smoother could not produce a path it can vouch for (never silently unsafe)."""


MIN_ARC_RADIUS = 0.5  # m: below this a corner is left sharp rather than rounded ever tighter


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


def dedupe(path: np.ndarray) -> np.ndarray:
    """Drop consecutive repeated points."""
    if len(path) < 2:
        return path
    keep = np.r_[True, np.any(np.abs(np.diff(path, axis=0)) > 1e-12, axis=1)]
    return path[keep]


def shortcut(world: World, path: np.ndarray) -> np.ndarray:
    """Greedy vertex shortcut: from each kept vertex jump to the farthest vertex it sees.

    All candidates from one vertex are checked in one batched call; tautening afterwards
    removes what greed leaves, so the optimal vertex subset is not worth its O(n^2) checks.
    """
    out = [0]
    i, n = 0, len(path)
    while i < n - 1:
        j = np.arange(i + 2, n)
        seen = world.segments_free(np.repeat(path[i][None], len(j), 0), path[j]) if len(j) else j.astype(bool)
        i = int(j[seen].max()) if seen.any() else i + 1  # raw legs are free by contract
        out.append(i)
    return path[out]


def default_corridor(world: World) -> float:
    """Corners this close to the path are always considered when tautening."""
    return max(8.0, 4.0 * world.inflation)


def tauten(world: World, path: np.ndarray, corridor: float | None = None, rounds: int = 6) -> np.ndarray:
    """Pull the path taut against nearby free-space corners (see module docstring).

    Path vertices that are themselves corners enter the graph as corners (with the
    tangency pruning that makes the graph small); the others accept edges in any direction,
    so the current path is always in the graph and the result never gets longer. It stops
    when a round brings no new corner, or when the path is taut at every vertex.

    The corners looked at are those within ``corridor`` of the path (a narrower one in later
    rounds: the path is already close to taut) and those in the triangle ``u, v, w`` of each
    vertex ``v`` where the path is slack (a roadmap node rather than a corner, or a corner
    the path does not wrap). The shortest path from ``u`` to ``w`` that goes the way ``u, v, w``
    does lies in that triangle, so the corridor scales with how far the path strays from
    taut: a node 100 m off the obstacle on a 5 km map brings in the corners 100 m away, while
    on the small paper map the triangles lie inside the fixed corridor and add nothing.
    """
    corridor = default_corridor(world) if corridor is None else corridor
    corners = world.corners
    tree = world.corner_tree
    best, best_len = path, path_length(path)
    best_ids = np.full(len(path), -1)  # corner index of each vertex, -1 for none
    seen = np.zeros(0, np.int64)
    for round_ in range(rounds):
        width = corridor if round_ == 0 else corridor / 2
        near = tree.query(shapely.linestrings(best), predicate="dwithin", distance=width)
        triangles = _slack_triangles(best, best_ids, corners, width)
        if triangles is not None:
            near = np.union1d(near, tree.query(triangles, predicate="intersects")[1])
        if len(near) == 0 or np.isin(near, seen).all():
            # No new corner: this round's graph is part of the last one, whose shortest
            # path the current one already is.
            break
        seen = np.union1d(seen, near)
        free_pts = np.nonzero(best_ids < 0)[0]  # always includes start and goal
        near = np.union1d(near, best_ids[best_ids >= 0])
        xy = np.concatenate([best[free_pts], corners.xy[near]])
        is_corner = np.r_[np.zeros(len(free_pts), bool), np.ones(len(near), bool)]
        prev = np.concatenate([best[free_pts], corners.prev[near]])
        nxt = np.concatenate([best[free_pts], corners.next[near]])
        edges, lengths = visibility_edges(world, xy, is_corner, prev, nxt)
        nodes = shortest_path(len(xy), edges, lengths, 0, len(free_pts) - 1, unique=True)  # pairs i < j
        if nodes is None:
            break
        nodes = np.asarray(nodes)
        cand = xy[nodes]
        cand_len = path_length(cand)
        if cand_len >= best_len - 1e-9:
            break
        ids = np.where(nodes >= len(free_pts), near[np.maximum(nodes - len(free_pts), 0)], -1)
        best, best_len, best_ids = cand, cand_len, ids
        if not slack_vertices(best, best_ids, corners).any():
            # Taut at every vertex: the shortest path of its homotopy class (a locally
            # shortest path among polygonal obstacles is the shortest in its class).
            break
    return best


def slack_vertices(path: np.ndarray, ids: np.ndarray, corners) -> np.ndarray:
    """Interior vertices where the path is not locally taut: not a corner (``ids`` < 0), or a
    corner whose blocked wedge lies outside the turn, so that the path could cut past it."""
    n = len(path)
    out = np.zeros(n, bool)
    if n < 3:
        return out
    k = np.arange(1, n - 1)
    out[k] = ids[k] < 0
    c = k[ids[k] >= 0]
    if len(c):
        p = path[c]
        cid = ids[c]
        r1 = _unit(path[c - 1] - p)
        r2 = _unit(path[c + 1] - p)
        b = _unit(corners.prev[cid] - p) + _unit(corners.next[cid] - p)  # into the blocked wedge
        turn = _cross(r1, r2)
        # b strictly inside the cone spanned by r1 and r2 (the inside of the turn)
        wraps = (np.abs(turn) > 1e-12) & (_cross(r1, b) * turn > 0) & (_cross(b, r2) * turn > 0)
        out[c] = ~wraps
    return out


def _slack_triangles(path: np.ndarray, ids: np.ndarray, corners, width: float):
    """Triangles (previous vertex, vertex, next vertex) at the slack vertices that reach
    farther than ``width`` from the path, or None. (Every point of a triangle lies within the
    vertex's distance from the line through its neighbours of one of the vertex's legs, so
    the narrower triangles lie inside the corridor already.)"""
    if len(path) < 3:
        return None
    a, v, b = path[:-2], path[1:-1], path[2:]
    height = np.abs(_cross(v - a, b - a)) / np.maximum(np.hypot(*(b - a).T), 1e-300)
    wide = height > width
    if not wide.any():
        return None
    k = np.nonzero(wide & slack_vertices(path, ids, corners)[1:-1])[0]
    if len(k) == 0:
        return None
    return shapely.polygons(np.stack([a[k], v[k], b[k]], axis=1))


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-300)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def round_corners(world: World, path: np.ndarray, radius: float,
                  arc_step_deg: float = 15.0) -> tuple[np.ndarray, float]:
    """Replace each corner by a tangent arc of ``radius``, sampled every ``arc_step_deg``.

    The rounded path is the fillet of a polyline of corners: each arc is tangent to the two
    legs of its corner, so arcs and legs join without a kink. A taut path touches the
    obstacles at its corners, and an arc tangent to both legs cuts inside the corner by
    radius * (1 / cos(turn / 2) - 1), into the obstacle. So, corner by corner, the corner is
    first pushed outward along its bisector by up to three times that depth (the vehicle
    swings wide round the obstacle, as a fixed-wing must), alone or with the next and/or the
    previous corner pushed outward too (at an S-bend the leg between two corners that wrap
    obstacles on opposite sides would otherwise swing into one of them); only if no push
    frees the arc is the radius reduced: halved until an arc fits
    (down to radius / 16 or MIN_ARC_RADIUS, whichever is smaller; then the corner stays sharp),
    then the largest radius that fits is
    narrowed down. An arc uses at most what the previous arc left of its incoming leg and
    half of its outgoing one. Every choice is checked on the stretch of path it changes.
    Returns the path and the smallest radius flown (inf when no corner needed rounding,
    0 when one stays sharp).
    """
    pts = merge_short_turns(world, np.array(path, float), radius)
    n = len(pts)
    radii = np.zeros(n)
    turning = np.zeros(n, bool)
    for k in range(1, n - 1):
        turn = _turn(pts[k - 1], pts[k], pts[k + 1])
        if turn is None or abs(turn) < 1e-6:
            continue
        turning[k] = True
        found = _round_corner(world, pts, radii, k, radius, arc_step_deg)
        if found is not None:
            pts, radii = found
    out = _filleted(pts, radii, arc_step_deg, 0, n - 1)
    if out is None:  # cannot happen: every corner was fitted with its final neighbours
        return dedupe(pts), 0.0
    return dedupe(out), float(radii[turning].min()) if turning.any() else math.inf


def _round_corner(world: World, pts: np.ndarray, radii: np.ndarray, k: int, radius: float, step_deg: float):
    """The corners and radii with corner k rounded by the largest radius that fits (see
    round_corners), or None where it stays sharp."""
    n = len(pts)
    turn0 = abs(_turn(pts[k - 1], pts[k], pts[k + 1]))
    out_c = _outward(pts[k - 1], pts[k], pts[k + 1])
    # The neighbours that may be pushed along with the corner: the next one, and the previous
    # one (already rounded) when it has a corner of its own, each outward of its own turn.
    out_n = out_p = None
    turn_n = turn_p = 0.0
    if k + 2 < n:
        t = _turn(pts[k], pts[k + 1], pts[k + 2])
        if t is not None and abs(t) >= 1e-6:
            out_n, turn_n = _outward(pts[k], pts[k + 1], pts[k + 2]), abs(t)
    if k >= 2:
        t = _turn(pts[k - 2], pts[k - 1], pts[k])
        if t is not None and abs(t) >= 1e-6:
            out_p, turn_p = _outward(pts[k - 2], pts[k - 1], pts[k]), abs(t)
    modes = [(p, q) for p in (False, True) for q in (False, True)  # (push previous, push next)
             if (out_p is not None or not p) and (out_n is not None or not q)]

    def attempt(r: float):
        depth = r * (1.0 / math.cos(turn0 / 2) - 1.0)
        depth_n = r * (1.0 / math.cos(turn_n / 2) - 1.0)
        depth_p = max(r, radii[k - 1]) * (1.0 / math.cos(turn_p / 2) - 1.0)
        for push in (0.0, 0.5, 1.0, 1.5, 2.0, 3.0):
            for push_prev, push_next in (modes[:1] if push == 0.0 else modes):
                trial, tr = pts.copy(), radii.copy()
                trial[k] = pts[k] + out_c * push * depth
                if push_next:
                    trial[k + 1] = pts[k + 1] + out_n * push * depth_n
                if push_prev:
                    trial[k - 1] = pts[k - 1] + out_p * push * depth_p
                tr[k] = r
                # the stretch the choice changes: from where the arc two (three) corners back
                # ends, to the next corner (or the one after it, when the next one moved)
                window = _filleted(trial, tr, step_deg, max(k - (3 if push_prev else 2), 0),
                                   k + 2 if push_next else k + 1)
                if window is not None and world.path_free(window) and \
                        world.path_clearance(window) >= world.inflation - CLEARANCE_TOL:
                    return trial, tr
        return None

    r = radius
    found = None
    # However large the request, keep halving down to a small absolute radius: a bigger
    # request must never end in a sharper corner than a smaller one would.
    floor = min(radius / 16, MIN_ARC_RADIUS)
    while r >= floor:
        found = attempt(r)
        if found is not None:
            break
        r /= 2
    if found is not None and r < radius:
        lo_r, hi_r = r, 2 * r
        for _ in range(6):
            mid = math.sqrt(lo_r * hi_r)
            better = attempt(mid)
            if better is not None:
                lo_r, found = mid, better
            else:
                hi_r = mid
    return found


def _filleted(pts: np.ndarray, radii: np.ndarray, step_deg: float, lo: int, hi: int) -> np.ndarray | None:
    """The path from corner ``lo`` (from where its arc ends) to corner ``hi`` (sharp), each
    corner between with radii > 0 replaced by its arc; None where arcs do not fit their legs
    (two arcs share a leg; an arc before an interior ``hi`` may use half of its leg)."""
    n = len(pts)
    tangent = np.zeros(hi + 1)
    turns = {}
    for j in range(max(lo, 1), min(hi, n - 2) + 1):
        if radii[j] > 0 and j < hi:
            t = _turn(pts[j - 1], pts[j], pts[j + 1])
            if t is not None and abs(t) >= 1e-6:
                turns[j] = t
                tangent[j] = radii[j] * math.tan(abs(t) / 2)
    legs = np.linalg.norm(np.diff(pts[lo:hi + 1], axis=0), axis=1)
    use = tangent[lo:hi] + tangent[lo + 1:hi + 1]
    if hi < n - 1:
        use[-1] = 2 * tangent[hi - 1]  # leave the undecided corner hi half of its leg
    if np.any(use > legs * (1 + 1e-12)):
        return None
    out = [pts[lo] + (pts[lo + 1] - pts[lo]) / legs[0] * tangent[lo]] if tangent[lo] > 0 else [pts[lo]]
    for j in range(lo + 1, hi):
        if j in turns:
            out.extend(_arc(pts[j - 1], pts[j], pts[j + 1], radii[j], turns[j], tangent[j], step_deg))
        else:
            out.append(pts[j])
    out.append(pts[hi])
    return np.asarray(out)


def merge_short_turns(world: World, path: np.ndarray, radius: float) -> np.ndarray:
    """Replace runs of short legs that wrap one obstacle (a polygonal arc) by as few corners
    as the geometry allows (one, where the run turns by less than about 170 degrees), when the
    new legs are free.

    A vehicle with a turn radius larger than the obstacle's corner radius cannot follow
    those short legs anyway; one corner there can be rounded with the full radius.
    """
    return merge_short_legs(world, path, 2 * radius, max_turn=math.radians(170.0), fewest=True)


def merge_short_legs(world: World, path: np.ndarray, min_leg: float, max_turn: float = math.pi / 2,
                     fewest: bool = False, max_added: float | None = None, checked: bool = True) -> np.ndarray:
    """Fewer waypoints where the path follows a polygonal arc: runs of legs shorter than
    ``min_leg`` that all turn one way (a taut path wrapping the many-sided approximation of
    a rounded obstacle corner) are replaced by fewer corners.

    The new corners are where lines that support the run meet: the legs before and after
    the run, and between them lines through run vertices at equal steps of heading. Every
    such line leaves the run on its inner side, so the new corners lie outside the arc (the
    path swings a little wide of the obstacle, never into it) and the path gets a little
    longer: with k corners for a turn of T radians on an arc of radius r, by about
    r * T**3 / (12 * k**2). Each new corner turns by at most ``max_turn``. By default the most
    corners whose legs between them are at least ``min_leg`` are used (the least added
    length); ``fewest`` uses the fewest corners instead (for rounding with a turn radius).
    ``max_added`` (m) caps the length all merges together may add: past it, the runs whose
    next option (one more corner, or none) saves the most length take it. A replacement
    that is not free falls back to more corners, and then to the run as it was.
    ``checked=False`` returns the preferred replacements without checking them (for a caller
    that checks the whole path anyway, and calls again with checking if that fails).
    """
    path = np.asarray(path, float)
    n = len(path)
    if n < 3 or not min_leg or min_leg <= 0:
        return path
    d = np.diff(path, axis=0)
    lengths = np.hypot(d[:, 0], d[:, 1])
    short = lengths < min_leg
    if not short.any():
        return path
    heading = np.arctan2(d[:, 1], d[:, 0])
    turn = (np.diff(heading) + math.pi) % (2 * math.pi) - math.pi  # turn[v - 1]: at vertex v
    groups = _one_way_runs(short, turn, n)
    if not groups:
        return path
    # New corners sit on lines moved this far outward, so that a leg that touches the arc at
    # a run vertex passes outside it despite rounding (the world tests coverage exactly).
    eps = 1e-9 * max(1.0, float(np.abs(path).max()))
    options = [_RunOptions(path, heading, lengths, turn, a, b, min_leg, max_turn, fewest, eps) for a, b in groups]
    first = [opts.valid(0) for opts in options]
    if max_added is not None:
        first = _within_budget(options, first, max_added)
    merged = _assemble(path, groups, options, first)
    if not checked or world.path_free(merged):
        return merged
    # Some replacement is not free: decide run by run, each checked against its neighbours.
    choice: list[int | None] = [None] * len(groups)
    for g, (a, b) in enumerate(groups):
        if first[g] is None:
            continue
        for c in range(first[g], len(options[g])):
            repl = options[g][c]
            if repl is None:
                continue
            choice[g] = c
            trial = _assemble(path[:b + 2], groups[:g + 1], options[:g + 1], choice[:g + 1])
            if world.path_free(trial[-(len(repl) + 2):]):  # from the vertex before to the one after
                break
        else:
            choice[g] = None
    return _assemble(path, groups, options, choice)


def _within_budget(options, choice, max_added: float) -> list[int | None]:
    """Choices whose added lengths sum to at most ``max_added``: while over, the run whose next
    option (one more corner; after the last, no merge) saves the most length takes it."""
    choice = list(choice)
    cost = [0.0 if c is None else opts.added(c) for opts, c in zip(options, choice)]
    total = sum(cost)
    while total > max_added:
        best, best_save, best_next, best_cost = None, 0.0, None, 0.0
        for g, c in enumerate(choice):
            if c is None:
                continue
            nxt = options[g].valid(c + 1)
            nxt_cost = 0.0 if nxt is None else options[g].added(nxt)
            if cost[g] - nxt_cost > best_save:
                best, best_save, best_next, best_cost = g, cost[g] - nxt_cost, nxt, nxt_cost
        if best is None:
            break
        choice[best], cost[best] = best_next, best_cost
        total -= best_save
    return choice


def _one_way_runs(short: np.ndarray, turn: np.ndarray, n: int) -> list[tuple[int, int]]:
    """Vertex ranges (a, b), 0 < a < b < n - 1, joined by short legs and turning one way."""
    groups = []
    short, turn = short.tolist(), turn.tolist()  # scalar loops: plain Python numbers are faster
    i, legs = 0, len(short)
    while i < legs:
        if not short[i]:
            i += 1
            continue
        j = i
        while j + 1 < legs and short[j + 1]:
            j += 1
        a, b = max(i, 1), min(j + 1, n - 2)
        start, sign = a, 0
        for v in range(a, b + 1):
            t = turn[v - 1]
            s = 0 if abs(t) < 1e-12 else (1 if t > 0 else -1)
            if s and sign and s != sign:
                groups.append((start, v - 1))
                start = v
            if s:
                sign = s
        groups.append((start, b))
        i = j + 1
    return [(a, b) for a, b in groups if b > a]


class _RunOptions:
    """Replacements for the run of vertices a..b, preferred first, each with fewer corners
    than the run has; computed on demand (usually only the first is ever needed). An entry
    is None where that number of corners does not give corners in order. (Plain Python
    arithmetic: the arrays are a few points long, where numpy's per-call cost dominates.)"""

    def __init__(self, path, heading, lengths, turn, a, b, min_leg, max_turn, fewest, eps):
        self.a, self.b, self.eps = a, b, eps
        self.m = m = b - a + 1
        self.pts = path[a - 1:b + 2].tolist()  # the vertex before the run, the run, the one after
        self.h0 = float(heading[a - 1])
        self.old = float(lengths[a - 1:b + 1].sum())  # from the vertex before to the one after
        self.first_leg, self.last_leg = float(lengths[a - 1]), float(lengths[b])
        self.cum = np.abs(np.cumsum(turn[a - 1:b])).tolist()  # heading change up to each run vertex
        self.total = total = float(np.sum(turn[a - 1:b]))
        self.cache: dict[int, tuple[np.ndarray, float] | None] = {}
        self.ks: list[int] = []
        if abs(total) < 1e-12:  # a straight run: its vertices are not needed at all
            self.ks = [0]
            return
        if abs(total) >= 2 * math.pi - 1e-6:
            return
        k_min = max(1, math.ceil(abs(total) / max_turn - 1e-9))
        if k_min > m - 1:
            return
        if fewest:
            self.ks = list(range(k_min, m))
            return

        def legs_ok(k: int) -> bool:
            got = self._get(k)
            return got is not None and (k < 2 or got[2] >= min_leg * (1 - 1e-9))

        # Between k corners the legs are a little longer than run length / k: start there, and
        # look at one more corner only when that is nearly long enough.
        run_length = self.old - self.first_leg - self.last_leg
        k = max(k_min, min(m - 1, int(run_length / min_leg)))
        while k > k_min and not legs_ok(k):
            k -= 1
        while k + 1 <= m - 1 and run_length / (k + 1) >= 0.9 * min_leg and legs_ok(k + 1):
            k += 1
        self.ks = list(range(k, m))

    def __len__(self) -> int:
        return len(self.ks)

    def __getitem__(self, c: int) -> np.ndarray | None:
        got = self._get(self.ks[c])
        return None if got is None else got[0]

    def added(self, c: int) -> float:
        """Length the option adds between the vertex before the run and the one after."""
        return self._get(self.ks[c])[1]

    def valid(self, c: int) -> int | None:
        """The first option from c on that exists, or None."""
        while c < len(self.ks):
            if self._get(self.ks[c]) is not None:
                return c
            c += 1
        return None

    def _get(self, k: int):
        if k not in self.cache:
            self.cache[k] = self._corners(k)
        return self.cache[k]

    def _corners(self, k: int):
        """(corners (k, 2), added length, shortest leg between corners), or None."""
        pts, total, m = self.pts, self.total, self.m
        before, first, last, after = pts[0], pts[1], pts[m], pts[m + 1]
        if k == 0:
            return np.zeros((0, 2)), math.dist(before, after) - self.old, math.inf
        side = self.eps if total > 0 else -self.eps  # the run turns left: its inside is on the left
        lines = []
        for j in range(k + 1):
            phi = total * j / k  # heading of each line, from the one into the run
            if j == 0:
                px, py = first
            elif j == k:
                px, py = last
            else:
                px, py = pts[1 + min(bisect.bisect_left(self.cum, abs(phi) - 1e-15), m - 1)]
            ux, uy = math.cos(self.h0 + phi), math.sin(self.h0 + phi)
            lines.append((px + side * uy, py - side * ux, ux, uy))  # moved outward
        xs = []
        for (px, py, ux, uy), (qx, qy, vx, vy) in zip(lines[:-1], lines[1:]):
            den = ux * vy - uy * vx
            if abs(den) < 1e-12:
                return None
            t = ((qx - px) * vy - (qy - py) * vx) / den
            xs.append((px + t * ux, py + t * uy))
        # the corners must come in order along each line: after the run's first vertex on the
        # line into the run, before its last vertex on the line out of it
        u0, uk = lines[0][2:], lines[-1][2:]
        if (xs[0][0] - first[0]) * u0[0] + (xs[0][1] - first[1]) * u0[1] < -1e-9 * (1 + self.first_leg) or \
                (last[0] - xs[-1][0]) * uk[0] + (last[1] - xs[-1][1]) * uk[1] < -1e-9 * (1 + self.last_leg):
            return None
        shortest = math.inf
        length = math.dist(before, xs[0]) + math.dist(xs[-1], after)
        for j in range(1, k):
            ux, uy = lines[j][2:]
            dx, dy = xs[j][0] - xs[j - 1][0], xs[j][1] - xs[j - 1][1]
            if dx * ux + dy * uy <= 0:
                return None
            leg = math.hypot(dx, dy)
            shortest = min(shortest, leg)
            length += leg
        return np.array(xs), length - self.old, shortest


def _assemble(path: np.ndarray, groups, options, choice) -> np.ndarray:
    pieces, last = [], 0
    for (a, b), opts, c in zip(groups, options, choice):
        if c is None:
            continue
        pieces += [path[last:a], opts[c]]
        last = b + 1
    pieces.append(path[last:])
    return np.vstack(pieces)


def _line_intersection(a0: np.ndarray, a1: np.ndarray, b0: np.ndarray, b1: np.ndarray) -> np.ndarray | None:
    """Where the ray a0->a1 (beyond a1) meets the line b0-b1 before b1; None if it does not."""
    da, db = a1 - a0, b1 - b0
    den = da[0] * db[1] - da[1] * db[0]
    if abs(den) < 1e-12 * np.linalg.norm(da) * np.linalg.norm(db):
        return None
    w = b0 - a0
    ta = (w[0] * db[1] - w[1] * db[0]) / den
    tb = (w[0] * da[1] - w[1] * da[0]) / den
    if ta < 1.0 - 1e-9 or tb > 1e-9:  # must lie ahead of a1 on a, and before b0 on b
        return None
    return a0 + ta * da


def _turn(a: np.ndarray, c: np.ndarray, b: np.ndarray) -> float | None:
    """Signed heading change at c (radians, left positive), None for degenerate legs."""
    u, v = c - a, b - c
    if np.linalg.norm(u) < 1e-9 or np.linalg.norm(v) < 1e-9:
        return None
    return math.atan2(u[0] * v[1] - u[1] * v[0], float(np.dot(u, v)))


def _outward(a: np.ndarray, c: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Unit vector at corner c pointing away from the inside of the turn."""
    u = (a - c) / np.linalg.norm(a - c)
    v = (b - c) / np.linalg.norm(b - c)
    inside = u + v
    norm = np.linalg.norm(inside)
    return -inside / norm if norm > 1e-12 else np.zeros(2)


def _arc(a: np.ndarray, c: np.ndarray, b: np.ndarray, r: float, turn: float, t: float,
         step_deg: float) -> np.ndarray:
    """Waypoints of the arc of radius r tangent to legs a-c and c-b (turning by ``turn``, with
    tangent points ``t`` from the corner)."""
    u = (c - a) / np.linalg.norm(c - a)
    v = (b - c) / np.linalg.norm(b - c)
    p0, p1 = c - u * t, c + v * t
    normal = np.array([-u[1], u[0]]) * (1.0 if turn > 0 else -1.0)
    centre = p0 + normal * r
    # Circumscribe the arc: vertices at mid-angles on radius r / cos(step / 2), so that every
    # chord is tangent to the arc and the waypoints swing outside it, never cutting inside.
    steps = max(1, int(math.ceil(math.degrees(abs(turn)) / step_deg)))
    step = turn / steps
    start_angle = math.atan2(p0[1] - centre[1], p0[0] - centre[0])
    angles = start_angle + step * (np.arange(steps) + 0.5)
    mid = centre + (r / math.cos(abs(step) / 2)) * np.c_[np.cos(angles), np.sin(angles)]
    return np.vstack([p0, mid, p1])


def split_legs(path: np.ndarray, max_leg: float) -> np.ndarray:
    """Insert evenly spaced points so that no leg is longer than ``max_leg``."""
    out = [path[0]]
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, int(math.ceil(np.linalg.norm(b - a) / max_leg - 1e-9)))
        t = np.arange(1, n)[:, None] / n
        out.extend(a + t * (b - a))
        out.append(b)  # exactly: a + (b - a) need not equal b in floating point
    return np.asarray(out)
