"""Exact shortest paths: the reduced visibility graph of the reflex corners of free space.

Obstacles are inflated conservatively by the world (circles as circumscribed polygons), so
the optimum here is the true shortest path around those polygons, never cutting into the
true inflated shapes. Only bitangent corner-to-corner edges are kept, found by line-angle
bins and checked on the world's sight-line grid (see :mod:`mavplan.world.visgraph` and
:mod:`mavplan.world.sightlines`); start and goal are joined to every corner they see along a line
tangent at the corner, and Dijkstra runs over the graph. ``pairs: all`` builds the same graph
by testing every corner pair (O(corners^2)): the reference the fast one is checked against.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mavplan.planners.graph import Graph
from mavplan.planners.base import Planner, QueryOutcome, Roadmap, param, register
from mavplan.world.visgraph import all_pairs_corner_visibility_graph, corner_visibility_graph, tangent_at


@register
class VisibilityPlanner(Planner):
    name = "visibility"
    summary = "exact shortest path on the visibility graph of the inflated obstacles' corners"
    taut_paths = True

    @dataclass(frozen=True)
    class Params:
        pairs: str = param("bins", choices=("bins", "all"),
                           doc="bitangent search: line-angle bins, or every corner pair (slow reference)")

    def build(self, rng: np.random.Generator) -> None:
        c = self.world.corners
        self.xy, self.prev, self.next = c.xy, c.prev, c.next
        graph = all_pairs_corner_visibility_graph if self.params.pairs == "all" else corner_visibility_graph
        self.edges, self.lengths = graph(self.world)
        self.graph = Graph(len(self.xy), self.edges, self.lengths, unique=True)

    def query(self, start: np.ndarray, goal: np.ndarray, rng: np.random.Generator) -> QueryOutcome:
        start, goal = np.asarray(start, float), np.asarray(goal, float)
        if self.world.segments_free(start[None], goal[None])[0]:
            return QueryOutcome(np.stack([start, goal]))
        links = [self.links(start), self.links(goal)]
        route = self.graph.route(links[0], links[1])
        if route is None:
            return QueryOutcome.none("the visibility graph joins no corner seen from the start to one seen from "
                                     "the goal")
        return QueryOutcome(np.concatenate([start[None], self.xy[route], goal[None]]))

    def links(self, point: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Corners seen from the point along lines tangent at the corner, and their distances."""
        m = len(self.xy)
        if m == 0:
            return np.zeros(0, np.int64), np.zeros(0)
        tangent = np.flatnonzero(tangent_at(self.xy, self.prev, self.next, np.broadcast_to(point, (m, 2))))
        seen = tangent[self.world.segments_free(np.broadcast_to(point, (len(tangent), 2)), self.xy[tangent])]
        return seen, np.linalg.norm(self.xy[seen] - point, axis=1)

    @property
    def roadmap(self) -> Roadmap | None:
        return Roadmap(self.xy, self.edges) if hasattr(self, "edges") else None
