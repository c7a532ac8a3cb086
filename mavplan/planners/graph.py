"""Shortest paths on weighted undirected graphs given as edge arrays (scipy.sparse.csgraph).

scipy is imported where it is used, so that importing the planners (to list them or check
their parameters) does not load it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from mavplan.planners.homotopy import same_class

if TYPE_CHECKING:  # pragma: no cover
    from scipy.sparse import csr_matrix

MIN_WEIGHT = 1e-12  # csgraph drops explicit zeros: keep coincident nodes connected


def unique_edges(edges: np.ndarray, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One (i < j) entry per node pair, keeping the lightest; sparse matrices would sum repeats."""
    edges = np.asarray(edges, np.int64).reshape(-1, 2)
    weights = np.asarray(weights, float)
    if len(edges) == 0:
        return edges, weights
    lo, hi = np.minimum(edges[:, 0], edges[:, 1]), np.maximum(edges[:, 0], edges[:, 1])
    n = int(hi.max()) + 1
    keys = lo * n + hi
    order = np.lexsort((weights, keys))
    keys, weights = keys[order], weights[order]
    first = np.r_[True, keys[1:] != keys[:-1]]
    keys, weights = keys[first], weights[first]
    lo, hi = keys // n, keys % n
    keep = lo != hi
    return np.stack([lo[keep], hi[keep]], axis=1), weights[keep]


def _matrix(n: int, edges: np.ndarray, weights: np.ndarray) -> csr_matrix:
    from scipy.sparse import csr_matrix

    w = np.maximum(weights, MIN_WEIGHT)
    rows = np.r_[edges[:, 0], edges[:, 1]]
    cols = np.r_[edges[:, 1], edges[:, 0]]
    return csr_matrix((np.r_[w, w], (rows, cols)), shape=(n, n))


Links = tuple[np.ndarray, np.ndarray]  # (roadmap node indices, edge lengths) from one query point


class Graph:
    """A roadmap built once, searched many times from query points linked into it.

    A query's start and goal enter as extra last rows holding only their outgoing links:
    a search from the start then reaches every roadmap node, and the distance to the goal
    is the best of (distance to a linked node + link length). Appending rows to a CSR
    matrix is a copy, not a re-sort, so each query costs about one Dijkstra.
    """

    def __init__(self, n_nodes: int, edges: np.ndarray, weights: np.ndarray, unique: bool = False):
        """``unique``: the caller guarantees one entry per node pair (skips deduplication)."""
        import scipy.sparse.csgraph  # noqa: F401  (the searches need it: load it with the build, not the first query)

        self.n = n_nodes
        e, w = (np.asarray(edges, np.int64), np.asarray(weights, float)) if unique else unique_edges(edges, weights)
        self.base = _matrix(n_nodes, e, w)

    def _with_rows(self, links: list[Links]) -> csr_matrix:
        from scipy.sparse import csr_matrix

        base = self.base
        data, indices, indptr = [base.data], [base.indices], [base.indptr]
        end = base.indptr[-1]
        for nodes, weights in links:
            data.append(np.maximum(np.asarray(weights, float), MIN_WEIGHT))
            indices.append(np.asarray(nodes, base.indices.dtype))
            end = end + len(nodes)
            indptr.append(np.array([end], base.indptr.dtype))
        size = self.n + len(links)
        return csr_matrix((np.concatenate(data), np.concatenate(indices), np.concatenate(indptr)),
                          shape=(size, size))

    def _search_from(self, links: Links, other: Links, limit: float = np.inf) -> tuple[np.ndarray, np.ndarray, float, int]:
        from scipy.sparse.csgraph import dijkstra

        graph = self._with_rows([links])
        dist, pred = dijkstra(graph, directed=True, indices=self.n, return_predecessors=True, limit=limit)
        nodes, weights = other
        if len(nodes) == 0:
            return dist[: self.n], pred[: self.n], np.inf, -1
        via = dist[nodes] + weights
        k = int(np.argmin(via))
        return dist[: self.n], pred[: self.n], float(via[k]), int(nodes[k])

    def distances(self, start: Links) -> np.ndarray:
        """The shortest distance from a query point (its links) to every roadmap node."""
        return self._search_from(start, (np.zeros(0, np.int64), np.zeros(0)))[0]

    def route(self, start: Links, goal: Links) -> list[int] | None:
        """Roadmap nodes of a shortest start->goal route, or None when there is none."""
        _, pred, length, last = self._search_from(start, goal)
        if not np.isfinite(length):
            return None
        return _unwind(pred, self.n, last)[1:]

    def routes(self, start: Links, goal: Links, xy: np.ndarray, start_xy: np.ndarray, goal_xy: np.ndarray,
               obstacle_points: np.ndarray, separation: float = 0.0, max_ratio: float = 1.25,
               count: int = 2, tries: int = 6) -> list[list[int]]:
        """The shortest route, then up to ``count`` routes round other sides of the obstacles
        (other homotopy classes) at most ``max_ratio`` times longer: for candidate via
        nodes farther than ``separation`` from the shortest route, in order of the best
        route through them (one search from each end), the first whose route is in a class
        not yet seen.

        A roadmap's zig-zag lengths can rank two ways round an obstacle wrongly when they
        are within a few per cent; smoothing both and keeping the shorter fixes that, which
        no amount of smoothing of one route can.
        """
        from scipy.spatial import cKDTree

        d_start, p_start, length, last = self._search_from(start, goal)
        if not np.isfinite(length):
            return []
        d_goal, p_goal, _, _ = self._search_from(goal, start, limit=max_ratio * length)
        total = d_start + d_goal
        found = [_unwind(p_start, self.n, last)[1:]]

        def polyline(route: list[int]) -> np.ndarray:
            return np.concatenate([start_xy[None], xy[route], goal_xy[None]])

        candidates = np.nonzero(total <= max_ratio * length)[0]
        if separation > 0 and len(candidates):
            # Nodes next to the shortest route only give detours of its own class. Distance
            # to the route's vertices (not its legs) is enough for this pruning: classes are
            # still told apart exactly below.
            near, _ = cKDTree(polyline(found[0])).query(xy[candidates])
            candidates = candidates[near > separation]
        candidates = candidates[np.argsort(total[candidates], kind="stable")]
        tried = np.zeros(self.n, bool)
        tried[found[0]] = True
        for via in candidates:
            if len(found) > count or tries == 0:
                break
            if tried[via]:
                continue
            route = _unwind(p_start, self.n, int(via))[1:] + _unwind(p_goal, self.n, int(via))[1:][::-1][1:]
            tried[route] = True  # the nodes of a route share its class
            tries -= 1
            line = polyline(route)
            if all(not same_class(line, polyline(r), obstacle_points) for r in found):
                found.append(route)
        return found


class ClassRoutes:
    """The shortest route of each homotopy class, for a roadmap whose nodes have coordinates:
    one search from each end, then every node's way round the obstacles as an H-signature
    (mavplan.planners.homotopy.ray_crossings) summed along both shortest-path trees.

    A route through node v goes start -> v -> goal along the two trees; its class is the
    difference of v's two signatures. Grouping the nodes by class and keeping, per class, the
    node with the shortest route through it gives the shortest route of every class that the
    roadmap offers within ``max_ratio`` of the shortest, in a few vectorised passes. Where a
    roadmap zig-zags more one way round than the other, the shortest route can be in the wrong
    class; smoothing several classes and keeping the shortest fixes that.
    """

    def __init__(self, graph: "Graph", xy: np.ndarray, obstacle_points: np.ndarray):
        from mavplan.planners.homotopy import class_weights, ray_crossings

        self.graph, self.xy = graph, np.asarray(xy, float)
        self.points = np.asarray(obstacle_points, float).reshape(-1, 2)
        self.weights = class_weights(len(self.points))
        base = graph.base
        base.sort_indices()
        rows = np.repeat(np.arange(graph.n), np.diff(base.indptr))
        self.keys = rows.astype(np.int64) * graph.n + base.indices  # sorted: CSR order
        self.edge_sig = ray_crossings(self.xy[rows], self.xy[base.indices], self.points, self.weights)
        self._crossings = ray_crossings

    def tree_signatures(self, pred: np.ndarray, root_xy: np.ndarray) -> np.ndarray:
        """Signature of each node's tree path from the root (the query point, row n of the search)."""
        n = self.graph.n
        parent = pred[:n].astype(np.int64)
        reached = parent >= 0
        from_root = reached & (parent == n)
        inner = reached & ~from_root
        up = np.zeros(n + 1, np.uint64)  # signature of the edge to the parent; the root is n
        v = np.flatnonzero(inner)
        up[v] = self.edge_sig[np.searchsorted(self.keys, parent[v] * n + v)]
        v = np.flatnonzero(from_root)
        up[v] = self._crossings(np.broadcast_to(root_xy, (len(v), 2)), self.xy[v], self.points, self.weights)
        ptr = np.full(n + 1, n, np.int64)
        ptr[:n][inner] = parent[inner]
        # pointer jumping: after k rounds each node holds the sum over 2^k edges towards the root
        while np.any(ptr[:n] != n):
            up = up + up[ptr]
            ptr = ptr[ptr]
        return up[:n]

    def routes(self, start: Links, goal: Links, start_xy: np.ndarray, goal_xy: np.ndarray, count: int,
               max_ratio: float) -> list[list[int]]:
        """Roadmap nodes of the shortest route, then of the shortest routes of up to ``count``
        other classes, at most ``max_ratio`` times as long, shortest first."""
        g = self.graph
        d_start, p_start, length, last = g._search_from(start, goal)
        if not np.isfinite(length):
            return []
        found = [_unwind(p_start, g.n, last)[1:]]
        if count <= 0 or len(self.points) == 0:
            return found
        d_goal, p_goal, _, _ = g._search_from(goal, start, limit=max_ratio * length)
        total = d_start + d_goal
        candidates = np.flatnonzero(total <= max_ratio * length)
        if len(candidates) == 0:
            return found
        key = self.tree_signatures(p_start, start_xy)[candidates] - self.tree_signatures(p_goal, goal_xy)[candidates]
        order = np.lexsort((total[candidates], key))
        key, via = key[order], candidates[order]
        first = np.r_[True, key[1:] != key[:-1]]  # the best node of each class
        best, best_key = via[first], key[first]
        rank = np.argsort(total[best], kind="stable")
        # the class of the shortest route itself (with ties, not always that of the best node)
        line = np.concatenate([start_xy[None], self.xy[found[0]], goal_xy[None]])
        shortest_key = self._crossings(line[:-1], line[1:], self.points, self.weights).sum(dtype=np.uint64)
        for k in rank:
            if len(found) > count:
                break
            if best_key[k] == shortest_key:
                continue  # the shortest route's own class
            v = int(best[k])
            found.append(_unwind(p_start, g.n, v)[1:] + _unwind(p_goal, g.n, v)[1:][::-1][1:])
        return found


def find_routes(planner, start: Links, goal: Links, start_xy: np.ndarray, goal_xy: np.ndarray) -> list[list[int]]:
    """A roadmap planner's routes from start to goal, per its ``alternatives`` parameters: the
    shortest, then others round other sides of the obstacles (``planner.graph`` over
    ``planner.nodes``)."""
    p, world = planner.params, planner.world
    if p.alternative_search == "via":
        return planner.graph.routes(start, goal, planner.nodes, start_xy, goal_xy, world.obstacle_points,
                                    separation=2 * world.inflation, max_ratio=p.alternative_ratio,
                                    count=p.alternatives, tries=p.alternative_tries)
    cached = getattr(planner, "_class_routes", None)
    if cached is None or cached.graph is not planner.graph:  # built once per roadmap
        planner._class_routes = ClassRoutes(planner.graph, planner.nodes, world.obstacle_points)
    return planner._class_routes.routes(start, goal, start_xy, goal_xy, p.alternatives, p.alternative_ratio)


def shortest_path(n_nodes: int, edges: np.ndarray, weights: np.ndarray, source: int,
                  target: int, unique: bool = False) -> list[int] | None:
    """Node indices of a shortest source->target path on a one-off graph, or None.
    ``unique``: the caller guarantees one entry per node pair (skips deduplication)."""
    if source == target:
        return [source]
    e, w = (np.asarray(edges, np.int64).reshape(-1, 2), np.asarray(weights, float)) if unique \
        else unique_edges(edges, weights)
    return _search(_matrix(n_nodes, e, w), source, target)


def _search(graph: csr_matrix, source: int, target: int) -> list[int] | None:
    from scipy.sparse.csgraph import dijkstra

    if source == target:
        return [source]
    dist, pred = dijkstra(graph, directed=True, indices=source, return_predecessors=True)
    if not np.isfinite(dist[target]):
        return None
    return _unwind(pred, source, target)


def _unwind(pred: np.ndarray, source: int, target: int) -> list[int]:
    """Node list source..target from a predecessor array."""
    out = [target]
    while out[-1] != source:
        out.append(int(pred[out[-1]]))
    return out[::-1]


def path_length(path: np.ndarray) -> float:
    path = np.asarray(path, float)
    return float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1))) if len(path) > 1 else 0.0
