"""Connected regions of free space: is a goal reachable at all, and what walls it off?

A roadmap that finds no route cannot tell a passage it missed from a goal that no path
reaches. Free space can: it is a (multi)polygon, and each of its parts is path-connected, so
start and goal are joined by some collision-free path exactly when they lie in one region
(parts that touch at a point count as one region, since paths may run along the boundary).
When they do not, the obstacles that border both regions are what cut them apart, and naming
them (with the area boundary, when it takes part) tells the user what to move.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

TOUCH = 1e-6  # m: an obstacle this close to a region's boundary borders it
MAX_NAMED = 4


@dataclass(frozen=True)
class Separation:
    """Why start and goal are in different regions of free space."""

    obstacles: tuple[int, ...]  # indices into World.obstacles
    area_boundary: bool  # the area's (eroded) boundary takes part
    enclosed: str | None  # "start" or "goal" when one is walled in on its own, else None

    def describe(self, world) -> str:
        """One line for a no-path message, naming obstacles by their scenario fields."""
        named = [world.obstacle_name(i) for i in self.obstacles[:MAX_NAMED]]
        if len(self.obstacles) > MAX_NAMED:
            named[-1] += f" and {len(self.obstacles) - MAX_NAMED} more"
        walls = ", ".join(named) or "the obstacles"
        walls += f" (grown by the {world.inflation:g} m wingspan)"
        if self.area_boundary:
            walls += " and the area boundary"
        if self.enclosed:
            return f"no path exists: the {self.enclosed} is walled in by {walls}"
        return f"no path exists: {walls} cut the start off from the goal"


class FreeRegions:
    """The connected regions of one world's free space."""

    def __init__(self, world):
        self.world = world
        self.parts = [p for p in shapely.get_parts(world.free) if not p.is_empty]
        self.tree = shapely.STRtree(self.parts) if self.parts else None
        n = len(self.parts)
        a, b = self.tree.query(self.parts, predicate="intersects") if n else (np.zeros(0, int),) * 2
        if np.any(a != b):  # some parts touch: join them (scipy only then; `mavplan check` stays light)
            from scipy.sparse import coo_matrix
            from scipy.sparse.csgraph import connected_components

            graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n))
            self.count, self.label = connected_components(graph, directed=False)
        else:
            self.count, self.label = n, np.arange(n)

    def region_of(self, xy) -> int | None:
        """The region a point lies in (its boundary included), or None outside free space."""
        if self.tree is None:
            return None
        hits = self.tree.query(shapely.points(np.asarray(xy, float)), predicate="intersects")
        return int(self.label[hits[0]]) if len(hits) else None

    def connected(self, start, goal) -> bool:
        a, b = self.region_of(start), self.region_of(goal)
        return a is not None and a == b

    def separation(self, start, goal) -> Separation | None:
        """None when a collision-free path joins start and goal; else what separates them."""
        a, b = self.region_of(start), self.region_of(goal)
        if a is not None and a == b:
            return None
        around_a, area_a = self._borders(a)
        around_b, area_b = self._borders(b)
        between = sorted(set(around_a) & set(around_b))
        if between:
            # One end in a pocket that the area boundary does not reach is walled in.
            pockets = [(self._area(r), end) for r, end, area in ((a, "start", area_a), (b, "goal", area_b))
                       if not area]
            return Separation(tuple(between), area_a and area_b, min(pockets)[1] if pockets else None)
        # Nothing borders both (nested walls): name the walls of the smaller region.
        enclosed, walls, area = ("start", around_a, area_a) if self._area(a) <= self._area(b) else \
            ("goal", around_b, area_b)
        return Separation(tuple(sorted(walls)), area, enclosed)

    def _area(self, region: int | None) -> float:
        if region is None:
            return 0.0
        return float(sum(p.area for p, r in zip(self.parts, self.label) if r == region))

    def _borders(self, region: int | None) -> tuple[list[int], bool]:
        """The obstacles whose grown shapes touch the region, and whether the area boundary does."""
        if region is None:
            return [], False
        boundary = shapely.union_all([p.boundary for p, r in zip(self.parts, self.label) if r == region])
        hits = self.world.inflated_tree.query(boundary, predicate="dwithin", distance=TOUCH) \
            if self.world.inflated_tree is not None else []
        area = float(shapely.distance(boundary, self.world.eroded_area.boundary)) <= TOUCH
        return sorted(int(h) for h in np.atleast_1d(hits)), area
