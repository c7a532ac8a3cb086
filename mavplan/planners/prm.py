"""The paper's Probabilistic RoadMap (section 2.1, after Kavraki et al. 1996), vectorised.

Learning stage
  construction: uniform random nodes in free space; each node's candidate neighbours N_c are
  the nodes within ``max_edge``, nearest first, at most ``neighbors`` of them; every candidate
  edge is checked by the straight-line local planner, all in one batched call.
  expansion: failure rate r_f(c) = f(c) / (n(c) + 1) per node (f: failed connection attempts,
  n: successful ones), weights r_f normalised to sum to one, and ``expand * nodes`` new nodes
  placed by short random walks from nodes drawn by those weights, then connected as above.
Query stage
  start and goal are joined to the roadmap nodes within ``max_edge`` that they see (nearest
  first); when none is visible, short random walks from the point look for a place that is;
  then Dijkstra (scipy.sparse.csgraph) over the roadmap.

The paper's rule of never connecting two nodes already in one component gives a forest and
long detours; it is available as ``skip_connected``. Processing candidate edges in order and
skipping those inside one component is exactly Kruskal's algorithm with the processing rank
as weight, so it is computed with scipy's minimum spanning tree instead of a Python loop.

``max_edge``: the paper's "edges shorter than 1 m" cannot connect 1500 nodes in a 100 m square
(the mean node spacing is about 2.3 m). The default is the PRM* connection radius of Karaman &
Frazzoli (2011), r = gamma * sqrt(log(n) / n) with gamma = 2 * sqrt(1.5 * |free| / pi), which
keeps the roadmap connected with high probability as n grows (8.2 m for the paper scenario).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mavplan.planners.graph import Graph, find_routes
from mavplan.world.medial import narrow_points
from mavplan.planners.base import AlternativeRoutes, MemoryEstimate, Planner, QueryOutcome, Roadmap, param, register
from mavplan.world.free_space import World


def prm_star_radius(world: World, n: int) -> float:
    """Karaman & Frazzoli's PRM* radius for n samples in 2-D free space."""
    gamma = 2.0 * math.sqrt(1.5 * world.free.area / math.pi)
    return gamma * math.sqrt(math.log(max(n, 2)) / max(n, 2))


@register
class PRMPlanner(Planner):
    name = "prm"
    summary = ("probabilistic roadmap (the paper's, with medial-axis nodes in narrow passages): construction, "
               "failure-rate expansion, Dijkstra, the best route of each homotopy class")
    missed_path_advice = "more nodes (--param prm.nodes=5000), or the visibility planner, which is exact"
    # The paper's PRM (section 2.1) as mavplan first built it: uniform nodes only, and
    # alternative routes from the first via nodes off the shortest route.
    presets = {"paper": {"nodes": 1500, "narrow": False, "alternatives": 2, "alternative_ratio": 1.25,
                         "alternative_search": "via"}}

    @dataclass(frozen=True)
    class Params(AlternativeRoutes):
        nodes: int = param(1500, minimum=2, maximum=1_000_000_000, doc="construction nodes")
        narrow: bool = param(True, doc="also sample the medial axis where passages are narrow (the paper: no)")
        max_edge: float | None = param(None, minimum=1e-6, maximum=1e6, doc="longest edge, m (default: PRM* radius)")
        neighbors: int = param(15, minimum=1, maximum=1000, doc="candidate neighbours per node, nearest first")
        skip_connected: bool = param(False, doc="the paper's rule: skip pairs already in one component")
        expand: float = param(0.25, minimum=0.0, maximum=10.0, doc="expansion nodes, as a fraction of nodes")
        walk_steps: int = param(4, minimum=1, maximum=1000, doc="steps per random walk")
        walk_step: float | None = param(None, minimum=1e-6, maximum=1e6, doc="random walk step, m (default: max_edge / 3)")
        query_walks: int = param(32, minimum=0, maximum=10_000, doc="random walks tried when start or goal sees no node")

    @classmethod
    def memory_estimate(cls, params, world: World) -> MemoryEstimate:
        """Peak bytes of a build: ~140 per candidate neighbour slot of the largest batch that
        is connected at once (the construction nodes, or the expansion nodes when there are
        more of those), fitted to peak RSS of builds of 10^5 nodes on open and cluttered maps
        (measured 690-21,000 bytes per node, always within the estimate to 5 %)."""
        expansion = round(params.expand * params.nodes)
        batch = max(params.nodes, 2 * expansion)
        return MemoryEstimate(int(140 * (params.neighbors + 1) * batch),
                              f"nodes={params.nodes} (with expand={params.expand:g} and "
                              f"neighbors={params.neighbors})", "nodes", params.nodes)

    def build(self, rng: np.random.Generator) -> None:
        from scipy.sparse.csgraph import connected_components

        p = self.params
        self.max_edge = p.max_edge or prm_star_radius(self.world, p.nodes)
        self.walk_step = p.walk_step or self.max_edge / 3.0
        nodes = self.world.sample_free(p.nodes, rng)
        if p.narrow:
            # Where the room beside the centre line is under the mean node spacing, uniform
            # samples miss the passage; its medial axis runs down the middle of it, and out of
            # it to where the room is that wide (so that the chain of axis nodes, half a
            # spacing apart, joins the uniform nodes beyond).
            spacing = math.sqrt(self.world.free.area / p.nodes)
            axis, axis_edges = narrow_points(self.world, spacing, spacing / 2, tight=2 * self.world.inflation)
            axis_edges = axis_edges + len(nodes)
            nodes = np.concatenate([nodes, axis])
        edges, attempts, failures, tree = self._connect(nodes, 0, np.zeros((0, 2), np.int64))
        if p.narrow and len(axis_edges):
            edges = _merge_edges(edges, axis_edges, len(nodes))
        n_exp = int(round(p.expand * p.nodes))
        if n_exp:
            rate = failures / (attempts - failures + 1.0)  # r_f(c) = f(c) / (n(c) + 1)
            weights = rate / rate.sum() if rate.sum() > 0 else np.full(len(rate), 1.0 / len(rate))
            seeds = rng.choice(len(nodes), size=n_exp, p=weights)
            new = self._random_walks(nodes[seeds], rng)
            nodes = np.concatenate([nodes, new])
            edges, _, _, tree = self._connect(nodes, len(nodes) - n_exp, edges)
        if p.skip_connected:
            edges = _first_connections_forest(len(nodes), edges)
        self.nodes = nodes
        self.edges = edges
        self.lengths = np.linalg.norm(nodes[edges[:, 0]] - nodes[edges[:, 1]], axis=1)
        self.tree = tree
        self.graph = Graph(len(nodes), edges, self.lengths, unique=True)
        self.n_components, self.component = connected_components(self.graph.base, directed=False)

    # ------------------------------------------------------------------ construction
    def _connect(self, nodes: np.ndarray, first_new: int, edges: np.ndarray):
        """Try the candidate neighbours of the nodes from ``first_new`` on; returns all edges so
        far, per node the number of attempts and failures among these candidates, and the
        KD-tree over all nodes. Every candidate pair has a new node, so none is in ``edges``."""
        from scipy.spatial import cKDTree

        n = len(nodes)
        new = np.arange(first_new, n)
        k = min(self.params.neighbors + 1, n)
        tree = cKDTree(nodes)
        _, idx = tree.query(nodes[new], k=k, distance_upper_bound=self.max_edge)
        src = np.repeat(new, k)
        dst = idx.reshape(len(new), k).ravel()
        ok = (dst < n) & (dst != src)
        keys = np.sort(np.minimum(src[ok], dst[ok]).astype(np.int64) * n + np.maximum(src[ok], dst[ok]))
        keys = keys[np.r_[True, keys[1:] != keys[:-1]]] if len(keys) else keys  # one per unordered pair
        pairs = np.stack([keys // n, keys % n], axis=1)
        free = self.world.segments_free(nodes[pairs[:, 0]], nodes[pairs[:, 1]])
        attempts = np.bincount(pairs.ravel(), minlength=n).astype(float)
        failures = np.bincount(pairs[~free].ravel(), minlength=n).astype(float)
        return np.concatenate([edges, pairs[free]]).astype(np.int64), attempts, failures, tree

    def _random_walks(self, start: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Short free random walks, all walkers at once; a blocked step is not taken."""
        pos = start.copy()
        for _ in range(self.params.walk_steps):
            angle = rng.uniform(0.0, 2 * math.pi, len(pos))
            step = rng.uniform(0.5, 1.0, len(pos))[:, None] * self.walk_step
            nxt = pos + step * np.c_[np.cos(angle), np.sin(angle)]
            ok = self.world.segments_free(pos, nxt)
            pos[ok] = nxt[ok]
        return pos

    # ------------------------------------------------------------------ query
    def query(self, start: np.ndarray, goal: np.ndarray, rng: np.random.Generator) -> QueryOutcome:
        start, goal = np.asarray(start, float), np.asarray(goal, float)
        if self.world.segments_free(start[None], goal[None])[0]:
            return QueryOutcome(np.stack([start, goal]))
        s_link = self._link(start, rng)
        if s_link is None:
            return QueryOutcome.none("start cannot be connected to the roadmap")
        g_link = self._link(goal, rng)
        if g_link is None:
            return QueryOutcome.none("goal cannot be connected to the roadmap")
        s_nodes, s_tail = s_link
        g_nodes, g_tail = g_link
        if not np.intersect1d(self.component[s_nodes], self.component[g_nodes]).size:
            return QueryOutcome.none("start and goal are in different roadmap components (a passage narrower "
                                     "than the node spacing is missed)")
        s_end, g_end = s_tail[-1], g_tail[-1]
        routes = find_routes(self, (s_nodes, np.linalg.norm(self.nodes[s_nodes] - s_end, axis=1)),
                             (g_nodes, np.linalg.norm(self.nodes[g_nodes] - g_end, axis=1)), s_end, g_end)
        if not routes:
            return QueryOutcome.none("no route between start and goal on the roadmap")
        paths = [np.concatenate([s_tail, self.nodes[r], g_tail[::-1]]) for r in routes]
        return QueryOutcome(paths[0], alternatives=tuple(paths[1:]))

    def _link(self, point: np.ndarray, rng: np.random.Generator):
        """Roadmap nodes visible from ``point`` (or from the end of a short random walk from
        it), and the polyline from ``point`` to where the links start."""
        nodes = self._visible_nodes(point)
        if len(nodes):
            return nodes, point[None]
        for _ in range(self.params.query_walks):
            walk = [point]
            pos = point[None].copy()
            for _ in range(self.params.walk_steps):
                angle = rng.uniform(0.0, 2 * math.pi)
                nxt = pos + self.walk_step * np.array([[math.cos(angle), math.sin(angle)]])
                if self.world.segments_free(pos, nxt)[0]:
                    pos = nxt
                    walk.append(pos[0])
            if len(walk) > 1:
                nodes = self._visible_nodes(pos[0])
                if len(nodes):
                    return nodes, np.asarray(walk)
        return None

    def _visible_nodes(self, point: np.ndarray) -> np.ndarray:
        k = min(2 * self.params.neighbors, len(self.nodes))
        dist, idx = self.tree.query(point, k=k, distance_upper_bound=self.max_edge)
        idx = np.atleast_1d(idx)[np.atleast_1d(np.isfinite(dist))]
        if len(idx) == 0:
            return idx
        return idx[self.world.segments_free(np.repeat(point[None], len(idx), 0), self.nodes[idx])]

    @property
    def roadmap(self) -> Roadmap | None:
        return Roadmap(self.nodes, self.edges) if hasattr(self, "edges") else None


def _merge_edges(edges: np.ndarray, extra: np.ndarray, n: int) -> np.ndarray:
    """Edges plus extra ones, each unordered pair once (the roadmap's Graph expects that)."""
    both = np.concatenate([edges, extra]).astype(np.int64)
    key = np.minimum(both[:, 0], both[:, 1]) * n + np.maximum(both[:, 0], both[:, 1])
    _, first = np.unique(key, return_index=True)
    return both[np.sort(first)]


def _first_connections_forest(n: int, edges: np.ndarray) -> np.ndarray:
    """The edges that the paper's in-order, skip-if-connected rule keeps (Kruskal by rank)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import minimum_spanning_tree

    if len(edges) == 0:
        return edges
    rank = np.arange(1, len(edges) + 1, dtype=float)
    forest = minimum_spanning_tree(coo_matrix((rank, (edges[:, 0], edges[:, 1])), shape=(n, n))).tocoo()
    return np.stack([forest.row, forest.col], 1).astype(np.int64)
