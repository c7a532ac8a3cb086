"""The paper's Voronoi diagram + Dijkstra roadmap (section 2.2).

The Voronoi diagram (scipy.spatial.Voronoi) of ``points`` random sites in the area divides
it into convex cells; the cell edges (ridges) form the roadmap. Ridges inside or crossing an
inflated obstacle, or leaving the eroded area, are removed — the paper's "cells inside the
obstacles removed" — with one batched segment check. Start and goal are joined to the
nearest Voronoi vertices they can see, and Dijkstra finds the shortest route.

``sites: boundary`` instead samples the sites along the obstacle and area boundaries: the
surviving ridges then approximate the medial axis, the classic maximum-clearance roadmap.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from mavplan.planners.graph import Graph, find_routes
from mavplan.world.medial import boundary_sites, site_spacing, voronoi_diagram
from mavplan.planners.base import AlternativeRoutes, MemoryEstimate, Planner, PlannerError, QueryOutcome, Roadmap, param, register


@register
class VoronoiPlanner(Planner):
    name = "voronoi"
    summary = ("Voronoi roadmap (the paper's method, on boundary sites: the medial axis), obstacle cells removed, "
               "Dijkstra, the best route of each homotopy class")
    missed_path_advice = ("boundary sites (--param voronoi.sites=boundary, the default), finer ones "
                          "(--param voronoi.spacing=0.5), or the visibility planner, which is exact")
    # The paper's Voronoi roadmap (section 2.2): 1000 random sites, as mavplan first built it.
    presets = {"paper": {"points": 1000, "sites": "random", "shortcuts": 0, "alternatives": 2,
                         "alternative_ratio": 1.25, "alternative_search": "via"}}

    @dataclass(frozen=True)
    class Params(AlternativeRoutes):
        points: int = param(1000, minimum=4, maximum=1_000_000_000, doc="random Voronoi sites (sites: random)")
        sites: str = param("boundary", choices=("boundary", "random"),
                           doc="boundary samples (the medial axis: every passage), or random sites (the paper)")
        shortcuts: int = param(10, minimum=0, maximum=1000, doc="nearest vertices each vertex is also joined to, where free")
        spacing: float | None = param(None, minimum=1e-3, maximum=1e6,
                                      doc="boundary site spacing, m (default: wingspan / 2; wider on maps "
                                          "whose outlines would take over 20,000 sites)")
        connect: int = param(8, minimum=1, maximum=1000, doc="nearest visible Voronoi vertices joined to start and goal")

    @classmethod
    def memory_estimate(cls, params, world) -> MemoryEstimate:
        """Peak bytes of a build: ~1,800 per Voronoi site (fitted to peak RSS of 10^5-10^6
        sites, measured 1,610-1,690). Boundary sites are counted from the outlines' lengths,
        at the spacing the build will use."""
        if params.sites == "random":
            return MemoryEstimate(1800 * params.points, f"points={params.points}", "points", params.points)
        spacing = site_spacing(world, params.spacing)
        rings = [world.area.exterior] + [ob.polygon().exterior for ob in world.obstacles]
        sites = int(np.sum(np.maximum(8, np.ceil(shapely.length(rings) / spacing))))
        return MemoryEstimate(1800 * sites, f"sites=boundary with spacing={spacing:g} m ({sites:,} sites)")

    def build(self, rng: np.random.Generator) -> None:
        from scipy.spatial import QhullError, cKDTree

        sites = self._boundary_sites() if self.params.sites == "boundary" else self._random_sites(rng)
        try:  # finite ridges only; a flat triangle's centre is at inf, in no free space
            vertices, _, ridges = voronoi_diagram(sites)
        except QhullError as exc:
            raise PlannerError(f"planners.voronoi: cannot build a Voronoi diagram of these sites ({exc})") from None
        inside = self.world.points_free(vertices)
        ridges = ridges[inside[ridges].all(axis=1)]
        ridges = ridges[self.world.segments_free(vertices[ridges[:, 0]], vertices[ridges[:, 1]])]
        used, compact = np.unique(ridges, return_inverse=True)
        self.nodes = vertices[used]
        self.edges = compact.reshape(-1, 2).astype(np.int64)
        if self.params.shortcuts and len(self.nodes) > 1:
            self.edges = np.concatenate([self.edges, self._shortcut_edges(cKDTree(self.nodes))])
        lengths = np.linalg.norm(self.nodes[self.edges[:, 0]] - self.nodes[self.edges[:, 1]], axis=1)
        self.graph = Graph(len(self.nodes), self.edges, lengths)
        self.tree = cKDTree(self.nodes) if len(self.nodes) else None
        self.sites = sites

    def _shortcut_edges(self, tree) -> np.ndarray:
        """Each vertex joined to its ``shortcuts`` nearest vertices where the segment is free: graph
        distances then follow straight lines, not only the zig-zag of the ridges."""
        k = min(self.params.shortcuts + 1, len(self.nodes))
        _, idx = tree.query(self.nodes, k=k)
        a = np.repeat(np.arange(len(self.nodes)), k - 1)
        b = idx[:, 1:].ravel()
        pairs = np.unique(np.sort(np.stack([a, b], axis=1), axis=1), axis=0)
        free = self.world.segments_free(self.nodes[pairs[:, 0]], self.nodes[pairs[:, 1]])
        return pairs[free].astype(np.int64)

    def _random_sites(self, rng: np.random.Generator) -> np.ndarray:
        area = self.world.area
        lo, hi = np.asarray(area.bounds[:2]), np.asarray(area.bounds[2:])
        out, need = [], self.params.points
        while need > 0:
            pts = rng.uniform(lo, hi, size=(2 * need + 8, 2))
            pts = pts[shapely.contains_xy(area, pts[:, 0], pts[:, 1])][:need]
            out.append(pts)
            need -= len(pts)
        return np.concatenate(out)

    def _boundary_sites(self) -> np.ndarray:
        return boundary_sites(self.world, site_spacing(self.world, self.params.spacing))

    def query(self, start: np.ndarray, goal: np.ndarray, rng: np.random.Generator) -> QueryOutcome:
        start, goal = np.asarray(start, float), np.asarray(goal, float)
        if self.world.segments_free(start[None], goal[None])[0]:
            return QueryOutcome(np.stack([start, goal]))
        if self.tree is None:
            return QueryOutcome.none("the Voronoi roadmap has no free edges")
        links = []
        for point, label in ((start, "start"), (goal, "goal")):
            linked = self._visible_vertices(point)
            if len(linked) == 0:
                return QueryOutcome.none(f"{label} sees no Voronoi vertex")
            links.append((linked, np.linalg.norm(self.nodes[linked] - point, axis=1)))
        routes = find_routes(self, links[0], links[1], start, goal)
        if not routes:
            return QueryOutcome.none("no route between start and goal on the Voronoi roadmap")
        paths = [np.concatenate([start[None], self.nodes[r], goal[None]]) for r in routes]
        return QueryOutcome(paths[0], alternatives=tuple(paths[1:]))

    def _visible_vertices(self, point: np.ndarray) -> np.ndarray:
        """The ``connect`` nearest visible vertices, looking farther out until some are seen."""
        k = self.params.connect
        n = len(self.nodes)
        while True:
            kk = min(4 * k, n)
            _, idx = self.tree.query(point, k=kk)
            idx = np.atleast_1d(idx)
            visible = idx[self.world.segments_free(np.repeat(point[None], len(idx), 0), self.nodes[idx])]
            if len(visible) or kk >= n:
                return visible[:k]
            k *= 4

    @property
    def roadmap(self) -> Roadmap | None:
        return Roadmap(self.nodes, self.edges) if hasattr(self, "edges") else None
