"""Path simplification that every planner's raw path passes through, without losing clearance.

Stages, each never longer than its input and each collision-checked in batches:

1. ``shortcut``: greedy line-of-sight jumps between raw vertices (one batched check per
   kept vertex).
2. ``tauten``: pull the path taut against the free-space corners near it. A vertex-only
   shortcut stops about 1 % above the optimum because roadmap nodes sit a little away from
   the obstacle corners the optimal path wraps; here the corners near the path (within a
   corridor, and within the triangle at each vertex where the path is slack, so that the
   search reaches as far as the raw path strays from taut) join the path's own vertices in a
   small visibility graph, and the shortest path there is taken, repeatedly, until it stops
   improving. Since the current path is always in that graph, the result is never longer.
3. ``round_corners`` (optional): circular arcs of a minimum turn radius, sampled into
   waypoints that circumscribe the arc; corners that touch an obstacle are pushed outward
   so the arc swings wide of it; where no push frees an arc, that corner's radius is
   reduced, and where the wide swings would make the path longer than the raw one the
   whole radius is reduced. The smallest radius flown is reported.
4. ``split_legs`` (optional): no leg longer than ``max_leg``.

The result is verified against the world (free, and at least the inflation distance from
every raw obstacle) before it is returned.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely

from mavplan.errors import MavplanError
from mavplan.graph import path_length, shortest_path
from mavplan.visgraph import visibility_edges
from mavplan.world import World

CLEARANCE_TOL = 1e-6  # m


class SmoothingError(MavplanError):
    """The smoother could not produce a path it can vouch for (never silently unsafe)."""


@dataclass(frozen=True)
class SmoothOptions:
    shortcut: bool = True
    tauten: bool = True
    corridor: float | None = None  # m around the path to look for corners; default from the world
    max_tauten_rounds: int = 6
    turn_radius: float | None = None  # m; None: keep sharp corners
    arc_step_deg: float = 15.0  # heading change per sampled arc waypoint
    max_leg: float | None = None  # m; None: legs of any length


@dataclass
class SmoothReport:
    """What the smoother did, for results and notes."""

    stages: dict[str, float] = field(default_factory=dict)  # stage -> length after it
    min_turn_radius: float | None = None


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
    if options.turn_radius and len(path) > 2:
        path, report.min_turn_radius = round_within_length(world, path, options.turn_radius, raw_length,
                                                           options.arc_step_deg)
        report.stages["round"] = path_length(path)
    verify(world, path, raw_length)
    if options.max_leg:
        # The inserted points lie on verified legs: re-testing them would only see rounding
        # noise (on a leg along the free-space boundary they fall 1e-15 m either side of it).
        path = split_legs(path, options.max_leg)
    return path


def verify(world: World, path: np.ndarray, max_length: float) -> None:
    """Refuse to return a path that is not free, too close to an obstacle, or longer."""
    if not world.path_free(path):
        raise SmoothingError("smoothed path leaves free space (internal check failed)")
    clearance = world.path_clearance(path)
    if clearance < world.inflation - CLEARANCE_TOL:
        raise SmoothingError(f"smoothed path comes {clearance:.6f} m from an obstacle, "
                             f"less than the wingspan {world.inflation:g} m")
    if path_length(path) > max_length + 1e-9 * max(1.0, max_length):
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

    A taut path touches the obstacles at its corners, and an arc tangent to both legs cuts
    inside the corner by radius * (1 / cos(turn / 2) - 1), into the obstacle. So each corner is
    first pushed outward along its bisector by up to that depth (the vehicle swings wide
    round the obstacle, as a fixed-wing must); only if no push frees the arc is the radius
    halved (down to radius / 16, then the corner stays sharp). Each arc is limited to half
    of the following leg so that neighbouring arcs never overlap. Returns the path and the
    smallest radius flown (inf when no corner needed rounding).
    """
    pts = merge_short_turns(world, np.array(path, float), radius)
    out = [pts[0]]
    min_r = math.inf
    for k in range(1, len(pts) - 1):
        arc, used, corner = _fillet(world, out[-1], pts[k], pts[k + 1], radius, arc_step_deg)
        pts[k] = corner  # a pushed corner changes the next corner's incoming leg
        out.extend(arc)
        min_r = min(min_r, used)
    out.append(pts[-1])
    return dedupe(np.asarray(out)), min_r


def round_within_length(world: World, path: np.ndarray, radius: float, max_length: float,
                        arc_step_deg: float = 15.0) -> tuple[np.ndarray, float]:
    """Round corners with the largest of radius, radius/2, ... (four tries) whose path is no
    longer than ``max_length``; swinging wide round a taut corner adds length, so a raw path
    that was already nearly taut may keep sharp corners (reported as radius 0)."""
    r = radius
    for _ in range(4):
        rounded, used = round_corners(world, path, r, arc_step_deg)
        if path_length(rounded) <= max_length:
            return rounded, used
        r /= 2
    return path, 0.0


def merge_short_turns(world: World, path: np.ndarray, radius: float) -> np.ndarray:
    """Replace runs of short legs that wrap one obstacle (a polygonal arc) by the single
    corner where the legs before and after the run meet, when both new legs are free.

    A vehicle with a turn radius larger than the obstacle's corner radius cannot follow
    those short legs anyway; one corner there can be rounded with the full radius.
    """
    n = len(path)
    out = [path[0]]
    k = 1
    while k < n - 1:
        corner, last = path[k], k
        sign = np.sign(_turn(out[-1], path[k], path[k + 1]) or 0.0)
        m = k
        while m + 2 <= n - 1 and np.linalg.norm(path[m + 1] - path[m]) < 2 * radius:
            t = _turn(path[m], path[m + 1], path[m + 2])
            if t is None or np.sign(t) != sign:
                break
            x = _line_intersection(out[-1], path[k], path[m + 1], path[m + 2])
            if x is None:
                break
            if world.path_free(np.stack([out[-1], x, path[m + 2]])):
                corner, last = x, m + 1
            m += 1
        out.append(corner)
        k = last + 1
    out.append(path[-1])
    return np.asarray(out)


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


def _fillet(world: World, prev_pt: np.ndarray, corner: np.ndarray, nxt: np.ndarray, radius: float,
            step_deg: float) -> tuple[list[np.ndarray], float, np.ndarray]:
    """Arc points, radius used and (possibly pushed) corner for one corner of the path."""
    turn0 = _turn(prev_pt, corner, nxt)
    if turn0 is None or abs(turn0) < 1e-6:
        return [corner], math.inf, corner
    r = radius
    while r >= radius / 16:
        depth = r * (1.0 / math.cos(abs(turn0) / 2) - 1.0)
        for push in (0.0, 0.5, 1.0, 1.5, 2.0, 3.0):
            c = corner + _outward(prev_pt, corner, nxt) * push * depth
            arc = _arc(prev_pt, c, nxt, r, step_deg)
            if arc is None:
                continue
            candidate = np.vstack([prev_pt, arc, nxt])
            if world.path_free(candidate) and world.path_clearance(candidate) >= world.inflation - CLEARANCE_TOL:
                return list(arc), r, c
        r /= 2
    return [corner], 0.0, corner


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


def _arc(a: np.ndarray, c: np.ndarray, b: np.ndarray, r: float, step_deg: float) -> np.ndarray | None:
    """Waypoints of the arc of radius r tangent to legs a-c and c-b, or None if it does not fit
    (it may use all of the incoming leg, which already ends where the previous arc did, but
    only half of the outgoing one)."""
    turn = _turn(a, c, b)
    if turn is None or abs(turn) < 1e-6:
        return None
    lu, lv = np.linalg.norm(c - a), np.linalg.norm(b - c)
    u, v = (c - a) / lu, (b - c) / lv
    t = r * math.tan(abs(turn) / 2)
    if t > lu or t > lv / 2:
        return None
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
