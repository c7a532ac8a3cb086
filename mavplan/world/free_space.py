"""The world model: free space and batch validity/clearance queries for the planners.

Free space is the operating area eroded by the inflation distance minus every obstacle grown
by it (the paper grows obstacle contours by the UAV's wingspan). shapely approximates arcs by
polygons whose vertices lie *on* the arc, so its chords cut inside; here every arc is
approximated from outside instead (circles by circumscribed polygons, buffers by a slightly
larger distance), so a path that is free in this model keeps at least the inflation distance
from every raw obstacle and from the area boundary.

All queries take numpy arrays and make one shapely 2 call on a prepared geometry: checking
thousands of points or segments costs about what a handful of scalar calls would.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
import shapely.ops
from shapely.geometry import Polygon

from mavplan.scenario.model import CircleObstacle, Scenario
from mavplan.world.distance_field import DistanceField
from mavplan.world.geometry import (Corners, polygonal, conservative_buffer, inflate, reflex_corners,
                                    segment_point_distance)
from mavplan.world.regions import FreeRegions
from mavplan.world.sightlines import SightLines

# Extra distance (m) added to every inflation. Floating-point rounding in the polygon
# construction needs 1e-6 m; the mission's coordinates need more: MISSION_ITEM_INT and .plan
# readers carry whole 1e-7 degrees, and rounding to them moves a waypoint by up to 0.8 cm
# (half of 1.1 cm north, half of up to 1.1 cm east). 1 cm keeps a flown waypoint at least a
# wingspan from every obstacle after that rounding.
SAFETY_EPS = 0.01
BROAD_PHASE_MIN = 512  # segment batches at least this large use the distance-field broad phase
# Segments x boundary vertices from which the sight-line grid is faster than shapely's covers:
# a grid query costs about 0.3 ms however few its segments, shapely about 1 us per segment and
# 1 ns per segment and boundary vertex. Over the segment checks of prm and voronoi on seven
# maps (benchmarks/bench_segment_checks.py), 300 000 cut their time by 5 to 20 % against
# 50 000, and no map was slower.
SIGHT_LINES_MIN_WORK = 300_000


class World:
    """Free space of one scenario for a vehicle of a given inflation distance.

    ``obstacles`` are the ones that block; ``overflown`` are those low enough to fly over at
    the altitude this world is for (mavplan.scenario.heights). They are not part of free space, but
    climbs and descents are checked against them (mavplan.planning.profile), and take-off and landing
    points must keep the wingspan from them too.
    """

    def __init__(self, area: Polygon, obstacles: list, inflation: float, overflown: list | tuple = (),
                 blocking_mask: np.ndarray | None = None):
        if inflation <= 0:
            raise ValueError("inflation must be positive")
        self.area = area
        self.inflation = float(inflation)
        self.obstacles = list(obstacles)
        self.overflown = list(overflown)
        # one bool per scenario obstacle (blocking or not), in the scenario's order
        self.blocking_mask = (np.ones(len(self.obstacles), bool) if blocking_mask is None
                              else np.asarray(blocking_mask, bool))
        self._overflown_inflated: list | None = None
        self._overflown_tree: shapely.STRtree | None = None
        grow = self.inflation + SAFETY_EPS
        circles = [o for o in self.obstacles if isinstance(o, CircleObstacle)]
        self.circles = np.array([[c.center[0], c.center[1], c.radius] for c in circles], float).reshape(-1, 3)
        self.raw_polygons = [o.polygon() for o in self.obstacles if not isinstance(o, CircleObstacle)]
        self.raw_polygon_union = shapely.union_all(self.raw_polygons) if self.raw_polygons else None
        self.inflated = inflate(self.obstacles, grow)
        eroded = conservative_buffer(area, -grow)
        self.eroded_area = eroded
        self.blocked = shapely.union_all(self.inflated) if self.inflated else Polygon()
        free = shapely.difference(eroded, self.blocked)
        free = shapely.make_valid(free) if not free.is_valid else free
        self.free = polygonal(free)
        shapely.prepare(self.free)
        if self.raw_polygon_union is not None:
            shapely.prepare(self.raw_polygon_union)
        self.bounds = np.asarray(self.free.bounds if not self.free.is_empty else area.bounds, float)
        self.inflated_tree = shapely.STRtree(self.inflated) if self.inflated else None
        self._corners: Corners | None = None
        self._corner_tree: shapely.STRtree | None = None
        self._distance_field: DistanceField | None = None
        self._sight_lines: SightLines | None = None
        self.boundary_vertices = int(shapely.get_num_coordinates(self.free))
        # Batches of at least this many segments x boundary vertices go to the sight-line
        # grid (measured crossover: ~100 segments on the paper map, ~16 with 3,000 vertices).
        self.sight_lines_min_work: float = SIGHT_LINES_MIN_WORK
        self._regions: FreeRegions | None = None
        self._obstacle_points: np.ndarray | None = None

    @classmethod
    def from_scenario(cls, scenario: Scenario, inflation: float | None = None, altitude: float | None = None,
                      mask: np.ndarray | None = None) -> "World":
        """The world at ``altitude`` (default: the vehicle's): the obstacles that block there
        (mavplan.scenario.heights), or those ``mask`` marks."""
        from mavplan.scenario.heights import blocking_mask

        mask = blocking_mask(scenario, altitude) if mask is None else np.asarray(mask, bool)
        obstacles = [ob for ob, m in zip(scenario.obstacles, mask) if m]
        overflown = [ob for ob, m in zip(scenario.obstacles, mask) if not m]
        return cls(scenario.area_polygon, obstacles, scenario.vehicle.wingspan if inflation is None else inflation,
                   overflown, mask)

    @property
    def overflown_inflated(self) -> list:
        """The overflown obstacles grown by the inflation distance, as the blocking ones are."""
        if self._overflown_inflated is None:
            grow = self.inflation + SAFETY_EPS
            self._overflown_inflated = inflate(self.overflown, grow)
        return self._overflown_inflated

    @property
    def overflown_tree(self) -> shapely.STRtree | None:
        if self._overflown_tree is None and self.overflown:
            self._overflown_tree = shapely.STRtree(self.overflown_inflated)
        return self._overflown_tree

    def blocking_indices(self) -> np.ndarray:
        """Scenario indices of the obstacles that block in this world."""
        return np.flatnonzero(self.blocking_mask)

    def overflown_indices(self) -> np.ndarray:
        """Scenario indices of the obstacles flown over in this world."""
        return np.flatnonzero(~self.blocking_mask)

    def prepare(self) -> "World":
        """Build the lazily made indexes now (corners, spatial trees, distance field), so
        that they are not charged to whichever planner happens to ask first."""
        _ = self.corners, self.corner_tree, self.obstacle_points, self.distance_field, self.sight_lines
        return self

    # ------------------------------------------------------------------ summary figures
    @property
    def free_fraction(self) -> float:
        """Share of the area's surface that the vehicle's centre may occupy."""
        return float(self.free.area / self.area.area) if self.area.area > 0 else 0.0

    # ------------------------------------------------------------------ batch validity
    def points_free(self, xy: np.ndarray) -> np.ndarray:
        """Which of N points (N, 2) lie in free space (its boundary counts as free)."""
        xy = np.asarray(xy, float).reshape(-1, 2)
        return shapely.intersects_xy(self.free, xy[:, 0], xy[:, 1])

    def segments_free(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Which of N straight segments a[i]->b[i] lie wholly in free space (boundary allowed)."""
        a = np.asarray(a, float).reshape(-1, 2)
        b = np.asarray(b, float).reshape(-1, 2)
        if len(a) == 0:
            return np.zeros(0, bool)
        if len(a) < BROAD_PHASE_MIN:
            return self._segments_free_checked(a, b)
        # Broad phase: a segment inside a disc of free space is free without building its
        # geometry; only the rest go to the exact test.
        free = self.distance_field.certainly_free(a, b)
        unsure = ~free
        if unsure.any():
            free[unsure] = self._segments_free_checked(a[unsure], b[unsure])
        return free

    def _segments_free_checked(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The exact test: shapely for small batches on small maps, where its per-call cost is
        lowest; the sight-line grid (same answers) once segments x boundary vertices is large."""
        if len(a) * self.boundary_vertices >= self.sight_lines_min_work:
            return self.sight_lines.segments_free(a, b)
        return self._segments_free_exact(a, b)

    def _segments_free_exact(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """shapely's covers(), segment by segment in one call: the definition of "free"."""
        lines = shapely.linestrings(np.stack([a, b], axis=1))
        # A zero-length segment is a point; covers() handles it as such.
        return shapely.covers(self.free, lines)

    @property
    def distance_field(self) -> "DistanceField":
        if self._distance_field is None:
            self._distance_field = DistanceField(self.free, self.bounds)
        return self._distance_field

    @property
    def sight_lines(self) -> SightLines:
        """A grid over the free-space boundary for batches of long segments on large maps
        (exact: the same answers as segments_free). Built on first use."""
        if self._sight_lines is None:
            self._sight_lines = SightLines(self.free)
        return self._sight_lines

    @property
    def regions(self) -> FreeRegions:
        """The connected regions of free space (is a goal reachable at all?)."""
        if self._regions is None:
            self._regions = FreeRegions(self)
        return self._regions

    def obstacle_name(self, index: int) -> str:
        """How messages name an obstacle: the scenario field it came from."""
        return getattr(self.obstacles[index], "source", f"obstacles[{index}]")

    def path_free(self, path: np.ndarray) -> bool:
        """Whether a polyline lies wholly in free space (boundary allowed). A short one is one
        covers() test of the whole line, a third of the time of one per segment (the smoother
        and a plane's route search ask about thousands of short stretches); the same answer, as
        a line is covered exactly where each of its segments is."""
        path = np.asarray(path, float)
        if len(path) == 1:
            return bool(self.points_free(path)[0])
        legs = len(path) - 1
        if legs < BROAD_PHASE_MIN and legs * self.boundary_vertices < self.sight_lines_min_work:
            if not np.any(path[1:] != path[:-1]):  # one point, repeated
                return bool(self.points_free(path[:1])[0])
            return bool(shapely.covers(self.free, shapely.linestrings(path)))
        return bool(np.all(self.segments_free(path[:-1], path[1:])))

    def sample_free(self, n: int, rng: np.random.Generator, batch: int | None = None) -> np.ndarray:
        """n points uniformly distributed in free space (rejection sampling in batches)."""
        if n <= 0:
            return np.zeros((0, 2))
        if self.free.is_empty:
            raise ValueError("free space is empty")
        lo, hi = self.bounds[:2], self.bounds[2:]
        frac = max(self.free.area / max(np.prod(hi - lo), 1e-12), 1e-3)
        out: list[np.ndarray] = []
        have = 0
        for _ in range(1000):
            m = batch or int(1.2 * (n - have) / frac) + 16
            pts = rng.uniform(lo, hi, size=(m, 2))
            pts = pts[self.points_free(pts)]
            out.append(pts)
            have += len(pts)
            if have >= n:
                break
        return np.concatenate(out)[:n]

    # ------------------------------------------------------------------ clearance
    def clearance(self, xy: np.ndarray) -> np.ndarray:
        """Distance (m) from each point to the nearest raw (uninflated) obstacle; inf if none."""
        xy = np.asarray(xy, float).reshape(-1, 2)
        out = np.full(len(xy), np.inf)
        if self.raw_polygon_union is not None:
            out = np.minimum(out, shapely.distance(self.raw_polygon_union, shapely.points(xy)))
        if len(self.circles):
            d = np.linalg.norm(xy[:, None, :] - self.circles[None, :, :2], axis=2) - self.circles[None, :, 2]
            out = np.minimum(out, np.maximum(d, 0.0).min(axis=1))
        return out

    def path_clearance(self, path: np.ndarray) -> float:
        """Smallest distance (m) from a polyline to any raw obstacle (exact for segments)."""
        path = np.asarray(path, float).reshape(-1, 2)
        if len(path) == 1:
            return float(self.clearance(path)[0])
        best = math.inf
        if self.raw_polygon_union is not None:
            best = float(shapely.distance(self.raw_polygon_union, shapely.linestrings(path)))
        if len(self.circles):
            a, b = path[:-1], path[1:]
            d = segment_point_distance(a[:, None, :], b[:, None, :], self.circles[None, :, :2])
            best = min(best, float(np.max([0.0, (d - self.circles[None, :, 2]).min()])))
        return best

    # ------------------------------------------------------------------ corners
    @property
    def corners(self) -> Corners:
        if self._corners is None:
            self._corners = reflex_corners(self.free)
        return self._corners

    @property
    def obstacle_points(self) -> np.ndarray:
        """One point inside each blocked region (homotopy tests count windings round them)."""
        if self._obstacle_points is None:
            parts = shapely.get_parts(self.blocked) if self.inflated else []
            self._obstacle_points = shapely.get_coordinates(shapely.point_on_surface(parts)).reshape(-1, 2)
        return self._obstacle_points

    @property
    def corner_tree(self) -> shapely.STRtree:
        """Spatial index over the corners, for "corners near this path" queries."""
        if self._corner_tree is None:
            self._corner_tree = shapely.STRtree(shapely.points(self.corners.xy))
        return self._corner_tree

    def obstacle_containing(self, xy: tuple[float, float]) -> int | None:
        """Index of an inflated obstacle that contains the point (strictly inside), if any."""
        if self.inflated_tree is None:
            return None
        hits = self.inflated_tree.query(shapely.points(xy), predicate="within")
        return int(hits[0]) if len(hits) else None


__all__ = ["World", "SAFETY_EPS"]
