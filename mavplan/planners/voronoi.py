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

from mavplan.graph import Graph
from mavplan.planners.base import Planner, PlannerError, QueryOutcome, Roadmap, param, register


@register
class VoronoiPlanner(Planner):
    name = "voronoi"
    summary = "the paper's Voronoi diagram of random sites, obstacle cells removed, Dijkstra"
    missed_path_advice = "--param voronoi.sites=boundary, or more points (--param voronoi.points=5000)"

    @dataclass(frozen=True)
    class Params:
        points: int = param(1000, minimum=4, doc="random Voronoi sites (sites: random)")
        sites: str = param("random", choices=("random", "boundary"), doc="random sites, or boundary samples")
        spacing: float | None = param(None, minimum=1e-3, doc="boundary site spacing, m (default: wingspan / 2)")
        connect: int = param(8, minimum=1, doc="nearest visible Voronoi vertices joined to start and goal")

    def build(self, rng: np.random.Generator) -> None:
        from scipy.spatial import QhullError, Voronoi, cKDTree

        sites = self._boundary_sites() if self.params.sites == "boundary" else self._random_sites(rng)
        try:
            vor = Voronoi(sites)
        except QhullError as exc:
            raise PlannerError(f"planners.voronoi: cannot build a Voronoi diagram of these sites ({exc})") from None
        ridges = np.asarray(vor.ridge_vertices, dtype=np.int64)
        ridges = ridges[(ridges >= 0).all(axis=1)]  # drop rays to infinity
        vertices = vor.vertices
        inside = self.world.points_free(vertices)
        ridges = ridges[inside[ridges].all(axis=1)]
        ridges = ridges[self.world.segments_free(vertices[ridges[:, 0]], vertices[ridges[:, 1]])]
        used, compact = np.unique(ridges, return_inverse=True)
        self.nodes = vertices[used]
        self.edges = compact.reshape(-1, 2).astype(np.int64)
        lengths = np.linalg.norm(self.nodes[self.edges[:, 0]] - self.nodes[self.edges[:, 1]], axis=1)
        self.graph = Graph(len(self.nodes), self.edges, lengths)
        self.tree = cKDTree(self.nodes) if len(self.nodes) else None
        self.sites = sites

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
        spacing = self.params.spacing or self.world.inflation / 2
        rings = [self.world.area.exterior] + [ob.polygon().exterior for ob in self.world.obstacles]
        pts = []
        for ring in rings:
            n = max(8, int(np.ceil(ring.length / spacing)))
            pts.append(shapely.get_coordinates(shapely.line_interpolate_point(ring, np.linspace(0, ring.length, n, endpoint=False))))
        return np.unique(np.concatenate(pts), axis=0)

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
        routes = self.graph.routes(links[0], links[1], self.nodes, start, goal, self.world.obstacle_points,
                                   separation=2 * self.world.inflation)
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
