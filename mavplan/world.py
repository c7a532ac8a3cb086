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
from dataclasses import dataclass

import numpy as np
import shapely
import shapely.ops
from shapely.geometry import MultiPolygon, Polygon

from mavplan.errors import ScenarioError
from mavplan.regions import FreeRegions
from mavplan.scenario import CircleObstacle, Scenario
from mavplan.sightlines import SightLines

ARC_QUAD_SEGS = 16  # segments per quarter circle of every arc
CIRCLE_SEGMENTS = 4 * ARC_QUAD_SEGS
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


def circumscribed_radius(radius: float, segments: int) -> float:
    """Vertex radius of a regular polygon whose edges are tangent to a circle of ``radius``."""
    return radius / math.cos(math.pi / segments)


def conservative_circle(center: tuple[float, float], radius: float, segments: int = CIRCLE_SEGMENTS) -> Polygon:
    """A regular polygon that contains the disc: its edges touch the circle, never cut it."""
    r = circumscribed_radius(radius, segments)
    t = np.linspace(0.0, 2 * math.pi, segments, endpoint=False) + math.pi / segments
    return Polygon(np.c_[center[0] + r * np.cos(t), center[1] + r * np.sin(t)])


def conservative_buffer(geom, distance: float, quad_segs: int = ARC_QUAD_SEGS):
    """shapely buffer whose every edge keeps at least ``|distance|`` from ``geom``'s boundary.

    GEOS places fillet vertices on the arc, so chords dip inside it, by an amount that depends
    on how GEOS happens to subdivide each fillet. Rather than rely on that, buffer, measure the
    closest approach of every edge of the result to the original boundary (one vectorised
    distance call), and grow the radius by exactly the shortfall ratio until none is left.
    Negative distances erode, and the same correction keeps the result inside the true erosion.
    """
    return conservative_buffers([geom], distance, quad_segs)[0]


def conservative_buffers(geoms, distance: float, quad_segs: int = ARC_QUAD_SEGS) -> list:
    """:func:`conservative_buffer` of each geometry, all in the same few vectorised calls: a
    map's obstacles are buffered together, not one Python round trip each."""
    geoms = np.asarray(geoms, dtype=object).ravel()
    target = abs(distance)
    boundaries = shapely.boundary(geoms)
    radii = np.full(len(geoms), distance / math.cos(math.pi / (4 * quad_segs)))
    out = np.empty(len(geoms), dtype=object)
    todo = np.arange(len(geoms))
    for _ in range(8):
        if not len(todo):
            break
        out[todo] = shapely.buffer(geoms[todo], radii[todo], quad_segs=quad_segs)
        closest = min_edge_distances(out[todo], boundaries[todo])
        short = closest < target
        radii[todo[short]] *= (target / np.maximum(closest[short], 1e-12)) * (1 + 1e-9)
        todo = todo[short]
    if len(todo):
        raise RuntimeError("conservative buffer did not converge")
    return list(out)


def min_edge_distance(polygon, boundary) -> float:
    """Smallest distance from any edge of ``polygon`` (all rings) to the geometry ``boundary``."""
    return float(min_edge_distances([polygon], [boundary])[0])


def min_edge_distances(polygons, boundaries) -> np.ndarray:
    """For each polygon, the smallest distance from any edge of it (all rings) to its boundary
    geometry in ``boundaries`` (inf for an empty polygon)."""
    polygons = np.asarray(polygons, dtype=object).ravel()
    rings, ring_of = shapely.get_rings(polygons, return_index=True)
    closest = np.full(len(polygons), math.inf)
    if len(rings) == 0:
        return closest
    coords, ring_idx = shapely.get_coordinates(rings, return_index=True)
    same = ring_idx[1:] == ring_idx[:-1]
    owner = ring_of[ring_idx[:-1][same]]
    segs = shapely.linestrings(np.stack([coords[:-1][same], coords[1:][same]], axis=1))
    np.minimum.at(closest, owner, shapely.distance(np.asarray(boundaries, dtype=object).ravel()[owner], segs))
    return closest


def inflate(obstacles, grow: float) -> list:
    """Each obstacle grown by ``grow``, conservatively: circles as circumscribed polygons,
    polygons by :func:`conservative_buffers` (together)."""
    out: list = [None] * len(obstacles)
    polygons = [i for i, o in enumerate(obstacles) if not isinstance(o, CircleObstacle)]
    for i, o in enumerate(obstacles):
        if isinstance(o, CircleObstacle):
            out[i] = conservative_circle(o.center, o.radius + grow)
    if polygons:
        for i, grown in zip(polygons, conservative_buffers([obstacles[i].polygon() for i in polygons], grow)):
            out[i] = grown
    return out


@dataclass(frozen=True)
class Corners:
    """Reflex vertices of free space (convex corners of the obstacles): the only places a
    shortest path can bend. ``prev``/``next`` are the neighbouring boundary vertices, used
    for tangency tests."""

    xy: np.ndarray  # (M, 2)
    prev: np.ndarray  # (M, 2)
    next: np.ndarray  # (M, 2)


class World:
    """Free space of one scenario for a vehicle of a given inflation distance.

    ``obstacles`` are the ones that block; ``overflown`` are those low enough to fly over at
    the altitude this world is for (mavplan.heights). They are not part of free space, but
    climbs and descents are checked against them (mavplan.profile), and take-off and landing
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
        self.free = _polygonal(free)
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
        (mavplan.heights), or those ``mask`` marks."""
        from mavplan.heights import blocking_mask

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
        path = np.asarray(path, float)
        if len(path) == 1:
            return bool(self.points_free(path)[0])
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


class DistanceField:
    """A lower bound on the distance from any point to the blocked set, from a raster.

    Cells are marked free only if their whole square is free (centre inside free space
    eroded by half the cell diagonal), so every blocked point lies in a blocked cell; the
    Euclidean distance transform (scipy.ndimage) between cell centres, less one cell
    diagonal, then never overestimates the true distance. A segment whose midpoint bound
    exceeds its half-length lies in a free disc and is free.
    """

    def __init__(self, free, bounds: np.ndarray, cells: int = 256):
        from scipy import ndimage  # here, not at import: `mavplan check` never needs it

        lo, hi = np.asarray(bounds[:2], float), np.asarray(bounds[2:], float)
        self.h = float(max(hi - lo) / cells) or 1.0
        self.lo = lo - self.h
        shape = (np.ceil((hi - lo) / self.h).astype(int) + 3)[::-1]  # rows: y, columns: x
        ys = self.lo[1] + (np.arange(shape[0]) + 0.5) * self.h
        xs = self.lo[0] + (np.arange(shape[1]) + 0.5) * self.h
        gx, gy = np.meshgrid(xs, ys)
        inner = shapely.buffer(free, -self.h * math.sqrt(0.5), quad_segs=4)
        shapely.prepare(inner)
        cell_free = shapely.contains_xy(inner, gx.ravel(), gy.ravel()).reshape(shape)
        self.bound = np.maximum(ndimage.distance_transform_edt(cell_free) * self.h - self.h * math.sqrt(2.0), 0.0)
        self.bound[~cell_free] = 0.0
        self.shape = shape

    def lower_bound(self, xy: np.ndarray) -> np.ndarray:
        ij = np.floor((xy - self.lo) / self.h).astype(np.int64)
        col = np.clip(ij[:, 0], 0, self.shape[1] - 1)
        row = np.clip(ij[:, 1], 0, self.shape[0] - 1)
        return self.bound[row, col]

    def certainly_free(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        mid = 0.5 * (a + b)
        half = 0.5 * np.linalg.norm(b - a, axis=1)
        return self.lower_bound(mid) > half + 1e-9


def _polygonal(geom) -> Polygon | MultiPolygon:
    """Keep only the polygonal part of a GEOS result (differences can return collections)."""
    if isinstance(geom, (Polygon, MultiPolygon)):
        return geom
    parts = [g for g in shapely.get_parts(geom) if isinstance(g, (Polygon, MultiPolygon))]
    return shapely.union_all(parts) if parts else Polygon()


def segment_point_distance(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Distance from points p to segments a-b, broadcasting over leading axes."""
    ab = b - a
    denom = np.maximum(np.sum(ab * ab, axis=-1), 1e-300)
    t = np.clip(np.sum((p - a) * ab, axis=-1) / denom, 0.0, 1.0)
    return np.linalg.norm(a + t[..., None] * ab - p, axis=-1)


def reflex_corners(free: Polygon | MultiPolygon) -> Corners:
    """Vertices where free space is locally non-convex, with their boundary neighbours."""
    xy, prv, nxt = [], [], []
    polys = [free] if isinstance(free, Polygon) else list(free.geoms)
    for poly in polys:
        if poly.is_empty:
            continue
        poly = shapely.geometry.polygon.orient(poly, sign=1.0)  # free space on the left of every ring
        for ring in [poly.exterior, *poly.interiors]:
            pts = np.asarray(ring.coords)[:-1]
            if len(pts) < 3:
                continue
            p, n = np.roll(pts, 1, axis=0), np.roll(pts, -1, axis=0)
            cross = (pts[:, 0] - p[:, 0]) * (n[:, 1] - pts[:, 1]) - (pts[:, 1] - p[:, 1]) * (n[:, 0] - pts[:, 0])
            scale = np.linalg.norm(pts - p, axis=1) * np.linalg.norm(n - pts, axis=1)
            keep = cross < -1e-12 * np.maximum(scale, 1e-300)  # right turn with free space on the left
            xy.append(pts[keep]); prv.append(p[keep]); nxt.append(n[keep])
    if not xy:
        z = np.zeros((0, 2))
        return Corners(z, z, z)
    return Corners(np.concatenate(xy), np.concatenate(prv), np.concatenate(nxt))


def check_queries(world: World, scenario: Scenario) -> None:
    """Every start, goal and rally point must be inside the area and outside every inflated
    obstacle, the ones flown over included: the vehicle takes off and lands there."""
    for i, q in enumerate(scenario.queries):
        for end, xy in (("start", q.start), ("goal", q.goal)):
            check_endpoint(world, scenario.file, f"queries[{i}].{end}", xy)
    for i, xy in enumerate(scenario.rally):  # a vehicle sent to a rally point must be able to reach it
        check_endpoint(world, scenario.file, f"rally[{i}]", xy)
    if world.overflown:
        ends = [(f"queries[{i}].{end}", xy) for i, q in enumerate(scenario.queries)
                for end, xy in (("start", q.start), ("goal", q.goal))] + \
               [(f"rally[{i}]", xy) for i, xy in enumerate(scenario.rally)]
        check_ground_points(world, scenario.file, ends)


def check_ground_points(world: World, file: str, points: list[tuple[str, tuple[float, float]]]) -> None:
    """Take-off and landing points keep the wingspan (plus the 1 cm margin) from every obstacle
    the vehicle flies over: it climbs and descends there."""
    from mavplan.humanize import metres, point

    if not points or not world.overflown:
        return
    xy = np.asarray([p for _, p in points], float).reshape(-1, 2)
    need = world.inflation + SAFETY_EPS
    hits: list[tuple[int, int]] = []  # (point, overflown obstacle)
    circles = [k for k, ob in enumerate(world.overflown) if isinstance(ob, CircleObstacle)]
    polygons = [k for k, ob in enumerate(world.overflown) if not isinstance(ob, CircleObstacle)]
    if circles:
        c = np.array([[*world.overflown[k].center, world.overflown[k].radius] for k in circles])
        d = np.linalg.norm(xy[:, None, :] - c[None, :, :2], axis=2) - c[None, :, 2]
        hits += [(int(p), circles[int(k)]) for p, k in zip(*np.nonzero(d < need))]
    if polygons:
        tree = shapely.STRtree([world.overflown[k].polygon() for k in polygons])
        p_idx, k_idx = tree.query(shapely.points(xy), predicate="dwithin", distance=need * (1 - 1e-12))
        hits += [(int(p), polygons[int(k)]) for p, k in zip(p_idx, k_idx)]
    if hits:
        p, k = min(hits)
        ob = world.overflown[k]
        fld, at = points[p]
        d = _raw_distance(ob, at)
        where = "inside" if d <= 0 else f"{metres(d)} from"
        raise ScenarioError(file, fld, f"{point(at)} is {where} {ob.source} ({metres(ob.height)} high), closer "
                                       f"than the wingspan plus the 1 cm margin ({metres(need)}): the vehicle "
                                       "flies over it, but takes off and lands here")


def check_endpoint(world: World, file: str, fld: str, xy: tuple[float, float]) -> None:
    """A start, goal or rally point must be in free space. The message gives the point's real
    distance and the real limit: the wingspan plus the 1 cm margin, and near a curve the
    polygon that the planners draw outside it, which reaches a little farther."""
    from mavplan.humanize import metres, point

    if world.points_free(np.asarray([xy]))[0]:
        return
    where = point(xy)
    need = world.inflation + SAFETY_EPS
    limit = f"the wingspan plus the 1 cm margin ({metres(need)})"
    hit = world.obstacle_containing(xy)
    if hit is not None:
        ob = world.obstacles[hit]
        src = world.obstacle_name(hit)
        raw = shapely.Point(ob.center).buffer(ob.radius, quad_segs=64) if isinstance(ob, CircleObstacle) \
            else ob.polygon()
        away = _raw_distance(ob, xy)
        if away <= 0:
            raise ScenarioError(file, fld, f"{where} is inside {src}")
        # where the outline passes near the point: its distance from the raw obstacle there
        outline = world.inflated[hit].exterior
        near = shapely.ops.nearest_points(outline, shapely.Point(xy))[0]
        there = float(raw.exterior.distance(near)) if isinstance(ob, CircleObstacle) else float(raw.distance(near))
        detail = (f"; the planners' outline, a polygon drawn outside the curve, passes {metres(there)} from it "
                  "there" if there > need + 5e-4 else "")
        raise ScenarioError(file, fld, f"{where} is inside {src} grown by {limit}: it is {metres(away)} from it"
                                       f"{detail}")
    if not world.area.contains(shapely.points(xy)):
        raise ScenarioError(file, fld, f"{where} is outside the area")
    to_edge = float(world.area.exterior.distance(shapely.points(xy)))
    if to_edge < need:
        raise ScenarioError(file, fld, f"{where} is {metres(to_edge)} from the area's boundary, closer than "
                                       f"{limit} (the wingspan: {metres(world.inflation)})")
    raise ScenarioError(file, fld, f"{where} is closer than the wingspan ({metres(world.inflation)}) plus the 1 cm "
                                   "margin to the area boundary or an obstacle (where grown obstacles meet)")


def _raw_distance(ob, xy) -> float:
    """Distance from a point to a raw obstacle (negative or 0 inside)."""
    if isinstance(ob, CircleObstacle):
        return float(math.hypot(xy[0] - ob.center[0], xy[1] - ob.center[1]) - ob.radius)
    return float(ob.polygon().distance(shapely.points(xy)))


__all__ = ["World", "Corners", "conservative_buffer", "conservative_circle", "check_queries",
           "check_endpoint", "segment_point_distance", "reflex_corners"]
