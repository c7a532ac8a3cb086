"""Exact shortest paths: the reduced visibility graph of the reflex corners of free space.

Obstacles are inflated conservatively by the world (circles as circumscribed polygons), so
the optimum here is the true shortest path around those polygons, never cutting into the
true inflated shapes. Only bitangent corner-to-corner edges are kept, found by line-angle
bins and checked on the world's sight-line grid (see :mod:`mavplan.visgraph` and
:mod:`mavplan.sightlines`); start and goal are joined to every corner they see along a line
tangent at the corner, and Dijkstra runs over the graph.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mavplan.graph import Graph
from mavplan.planners.base import Planner, QueryOutcome, Roadmap, register
from mavplan.visgraph import corner_visibility_graph, tangent_at


@register
class VisibilityPlanner(Planner):
    name = "visibility"
    summary = "exact shortest path on the visibility graph of the inflated obstacles' corners"
    taut_paths = True

    @dataclass(frozen=True)
    class Params:
        pass

    def build(self, rng: np.random.Generator) -> None:
        c = self.world.corners
        self.xy, self.prev, self.next = c.xy, c.prev, c.next
        self.edges, self.lengths = corner_visibility_graph(self.world)
        self.graph = Graph(len(self.xy), self.edges, self.lengths, unique=True)

    def query(self, start: np.ndarray, goal: np.ndarray, rng: np.random.Generator) -> QueryOutcome:
        start, goal = np.asarray(start, float), np.asarray(goal, float)
        if self.world.segments_free(start[None], goal[None])[0]:
            return QueryOutcome(np.stack([start, goal]))
        links = [self._links(start), self._links(goal)]
        route = self.graph.route(links[0], links[1])
        if route is None:
            return QueryOutcome.none("goal is not reachable from start in free space")
        return QueryOutcome(np.concatenate([start[None], self.xy[route], goal[None]]))

    def _links(self, point: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Corners seen from the point along lines tangent at the corner, and their distances."""
        m = len(self.xy)
        if m == 0:
            return np.zeros(0, np.int64), np.zeros(0)
        tangent = np.flatnonzero(tangent_at(self.xy, self.prev, self.next, np.broadcast_to(point, (m, 2))))
        seen = tangent[self.world.sight_lines.segments_free(np.broadcast_to(point, (len(tangent), 2)),
                                                            self.xy[tangent])]
        return seen, np.linalg.norm(self.xy[seen] - point, axis=1)

    @property
    def roadmap(self) -> Roadmap | None:
        return Roadmap(self.xy, self.edges) if hasattr(self, "edges") else None
