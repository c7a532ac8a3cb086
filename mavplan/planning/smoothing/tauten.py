"""Stage 2: a path pulled taut against the free-space corners near it, in a small visibility
graph of its own vertices and those corners, round after round until it stops improving (the
current path is always in that graph, so the result is never longer)."""

from __future__ import annotations

import numpy as np
import shapely

from mavplan.planners.graph import path_length, shortest_path
from mavplan.world.free_space import World
from mavplan.world.visgraph import visibility_edges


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


__all__ = ["tauten", "default_corridor", "slack_vertices"]
