"""The world model's batch queries against slow, obvious references.

The references are built here, independently of mavplan.world.free_space: circles are exact (distance to
the centre), polygons are plain shapely Polygons of the raw points, and every check is a loop
of scalar shapely calls or a direct formula.

The world model is conservative: it grows circles to circumscribed polygons and buffers by
slightly more than the wingspan. So its answers are compared with the exact geometry in
three bands: anything closer than the wingspan to an obstacle or the area boundary must be
blocked; anything farther than the conservative growth must be free; in the thin band
between, either answer is allowed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point, Polygon

from mavplan.scenario.files import load_scenario
from mavplan.scenario.model import CircleObstacle, PolygonObstacle
from mavplan.world.free_space import SAFETY_EPS, World
from mavplan.world.geometry import ARC_QUAD_SEGS, CIRCLE_SEGMENTS

# Largest growth factor the model may apply to a distance: circles become circumscribed
# polygons; buffers are scaled so that their chords clear the true arcs, and GEOS, before
# buffering by D, drops shallow concave vertices that lie within 0.01 D of a shortcut (its
# buffer input simplification), which can push the outline out by up to another 1 %.
CIRCLE_GROWTH = 1.0 / math.cos(math.pi / CIRCLE_SEGMENTS)
BUFFER_GROWTH = 1.01 / math.cos(math.pi / (4 * ARC_QUAD_SEGS))
TOL = 1e-6

SEEDS = st.integers(min_value=0, max_value=2**32 - 1)
FEW = settings(max_examples=25, deadline=None)


# --------------------------------------------------------------------------- random maps


class Map:
    """A random scenario and its independent reference geometry."""

    def __init__(self, seed: int):
        rng = np.random.default_rng(seed)
        self.rng = rng
        if rng.random() < 0.5:
            self.area = Polygon([(0, 0), (100, 0), (100, 100), (0, 100)])
        else:  # an L-shaped area: its inner corner is a reflex corner of the boundary
            cx, cy = rng.uniform(40, 75, size=2)
            self.area = Polygon([(0, 0), (100, 0), (100, cy), (cx, cy), (cx, 100), (0, 100)])
        self.wingspan = float(rng.uniform(0.5, 3.0))
        self.obstacles = []
        for i in range(int(rng.integers(2, 9))):
            c = rng.uniform(5, 95, size=2)
            if rng.random() < 0.4:
                self.obstacles.append(CircleObstacle((float(c[0]), float(c[1])), float(rng.uniform(1, 10)),
                                                     f"obstacles[{i}].circle"))
            else:  # a star-shaped (often non-convex) polygon: every angular gap below pi
                k = int(rng.integers(3, 9))
                ang = (np.arange(k) + rng.uniform(0.3, 0.7, size=k)) * (2 * math.pi / k)
                rad = rng.uniform(3, 14, size=k)
                pts = np.c_[c[0] + rad * np.cos(ang), c[1] + rad * np.sin(ang)]
                assert Polygon(pts).is_valid
                self.obstacles.append(PolygonObstacle(pts, f"obstacles[{i}].polygon"))
        self.world = World(self.area, self.obstacles, self.wingspan)
        # independent reference geometry
        self.circles = [(np.array(o.center), o.radius) for o in self.obstacles if isinstance(o, CircleObstacle)]
        self.polygons = [Polygon(o.points) for o in self.obstacles if isinstance(o, PolygonObstacle)]

    # --- slow references, one point / segment at a time
    def slack(self, geom) -> float:
        """How much farther than the wingspan the geometry (point or segment) keeps from every raw
        obstacle and from the area boundary (negative: closer, or outside the area)."""
        w = self.wingspan
        worst = math.inf
        for c, r in self.circles:
            worst = min(worst, geom.distance(Point(c)) - r - w)
        for poly in self.polygons:
            worst = min(worst, poly.distance(geom) - w)
        if not self.area.contains(geom):
            return -math.inf
        return min(worst, self.area.exterior.distance(geom) - w)

    def slack_many(self, xy: np.ndarray) -> np.ndarray:
        """slack() of many points, one vectorised shapely call per reference shape."""
        pts = shapely.points(xy)
        out = np.full(len(xy), np.inf)
        for c, r in self.circles:
            out = np.minimum(out, np.linalg.norm(xy - c, axis=1) - r - self.wingspan)
        for poly in self.polygons:
            out = np.minimum(out, shapely.distance(poly, pts) - self.wingspan)
        out = np.minimum(out, shapely.distance(self.area.exterior, pts) - self.wingspan)
        return np.where(shapely.contains(self.area, pts), out, -np.inf)

    def surely_free(self, geom) -> bool:
        """Farther from everything than the most the model may grow it by (the wingspan plus its
        declared margin, SAFETY_EPS, times the polygon approximation's growth)."""
        w = self.wingspan + SAFETY_EPS
        for c, r in self.circles:
            if geom.distance(Point(c)) <= (r + w) * CIRCLE_GROWTH + TOL:
                return False
        for poly in self.polygons:
            if poly.distance(geom) <= w * BUFFER_GROWTH + TOL:
                return False
        return self.area.contains(geom) and self.area.exterior.distance(geom) > w * BUFFER_GROWTH + TOL

    # --- test inputs
    def boundary_points(self, n: int) -> np.ndarray:
        """Points on random raw obstacle boundaries and the area boundary."""
        shapes = [Point(c).buffer(r, quad_segs=64).exterior for c, r in self.circles]
        shapes += [p.exterior for p in self.polygons] + [self.area.exterior]
        out = []
        for _ in range(n):
            ring = shapes[int(self.rng.integers(len(shapes)))]
            p = ring.interpolate(self.rng.uniform(0, ring.length))
            out.append((p.x, p.y))
        return np.array(out)

    def test_points(self, n: int) -> np.ndarray:
        """Uniform points (some outside the area) plus points scattered around the boundaries."""
        uni = self.rng.uniform(-5, 105, size=(n // 2, 2))
        near = self.boundary_points(n - n // 2)
        ang = self.rng.uniform(0, 2 * math.pi, size=len(near))
        dist = self.rng.uniform(0, 2.5 * self.wingspan, size=len(near))
        return np.vstack([uni, near + dist[:, None] * np.c_[np.cos(ang), np.sin(ang)]])

    def test_segments(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """Short segments from free points (often free), long ones across the map (often blocked)."""
        a = self.world.sample_free(n, self.rng)
        length = self.rng.uniform(0.5, 30, size=n)
        ang = self.rng.uniform(0, 2 * math.pi, size=n)
        b = a + length[:, None] * np.c_[np.cos(ang), np.sin(ang)]
        long_ = n // 4
        b[:long_] = self.world.sample_free(long_, self.rng)
        return a, b


def circle_segment_distance(a, b, c) -> float:
    """Distance from point c to segment a-b, by projection (written out, not mavplan's)."""
    a, b, c = (np.asarray(v, float) for v in (a, b, c))
    ab = b - a
    L2 = float(ab @ ab)
    t = 0.0 if L2 == 0 else min(1.0, max(0.0, float((c - a) @ ab) / L2))
    return float(np.linalg.norm(a + t * ab - c))


# --------------------------------------------------------------------------- points


@FEW
@given(SEEDS)
def test_points_free_matches_reference(seed):
    m = Map(seed)
    pts = m.test_points(300)
    got = m.world.points_free(pts)
    assert got.shape == (len(pts),) and got.dtype == bool
    n_sure = 0
    for p, free in zip(pts, got):
        geom = Point(p)
        if m.slack(geom) < -TOL:
            assert not free, f"{p} is closer than the wingspan to an obstacle or the boundary but judged free"
        if m.surely_free(geom):
            n_sure += 1
            assert free, f"{p} is clear of every grown obstacle but judged blocked"
    assert n_sure > 0


@FEW
@given(SEEDS)
def test_free_space_is_inside_the_exact_free_space_and_nearly_all_of_it(seed):
    """Compared with a fine reference (arcs with 256 segments per quarter, vertices on the arcs,
    so a little larger than the exact free space), the model loses only a thin band."""
    m = Map(seed)
    w = m.wingspan
    grown = [Point(c).buffer(r + w, quad_segs=256) for c, r in m.circles]
    grown += [p.buffer(w, quad_segs=256) for p in m.polygons]
    ref = m.area.buffer(-w, quad_segs=256).difference(shapely.union_all(grown))
    free = m.world.free
    assert free.difference(ref).area < 1e-6
    assert free.area <= ref.area + 1e-6
    assert free.area >= ref.area - 0.005 * m.area.area


def test_points_free_accepts_any_shape_and_empty():
    scenario = load_scenario(None)
    world = World.from_scenario(scenario)
    assert world.points_free(np.zeros((0, 2))).shape == (0,)
    assert world.points_free([10.0, 90.0]).tolist() == [True]
    assert world.points_free([[30.0, 40.0], [10.0, 10.0], [-5.0, 50.0], [1.0, 50.0]]).tolist() == \
        [False, True, False, False]


# --------------------------------------------------------------------------- segments


@FEW
@given(SEEDS)
def test_a_path_is_free_exactly_where_each_of_its_segments_is(seed):
    """path_free tests a short path as one line: the answer of its segments one by one, also for
    paths that run along the free space's edge, through its vertices, or stand still."""
    m = Map(seed)
    rng = np.random.default_rng(seed % 2**32)
    edge = shapely.get_coordinates(m.world.free.boundary)
    paths = []
    for _ in range(60):
        k = int(rng.integers(2, 9))
        start = m.world.sample_free(1, rng)[0]
        paths.append(start + np.cumsum(rng.normal(0, 4, (k, 2)), axis=0))
        i = int(rng.integers(0, len(edge) - k))
        paths.append(edge[i:i + k])  # along the boundary, vertex to vertex
        paths.append(np.repeat(start[None], k, axis=0))  # standing still
        paths.append(np.vstack([start, start, start + rng.normal(0, 4, 2)]))  # a repeated point
    answers = [m.world.path_free(p) for p in paths]
    assert answers == [bool(np.all(m.world.segments_free(p[:-1], p[1:]))) for p in paths]
    assert any(answers) and not all(answers)


@FEW
@given(SEEDS)
def test_segments_free_matches_exact_distances(seed):
    m = Map(seed)
    a, b = m.test_segments(120)
    got = m.world.segments_free(a, b)
    assert got.shape == (len(a),)
    w = m.wingspan
    n_free = n_blocked = 0
    for pa, pb, free in zip(a, b, got):
        line = LineString([pa, pb])
        if free:
            n_free += 1
            # exact distance to every raw obstacle and the area boundary
            for c, r in m.circles:
                assert circle_segment_distance(pa, pb, c) - r >= w - TOL
            for poly in m.polygons:
                assert poly.distance(line) >= w - TOL
            assert m.area.contains(line)
            assert m.area.exterior.distance(line) >= w - TOL
        else:
            n_blocked += 1
            assert not m.surely_free(line), f"{pa}->{pb} clears every grown obstacle but judged blocked"
    assert n_free > 0 and n_blocked > 0


@FEW
@given(SEEDS)
def test_segments_free_matches_dense_samples(seed):
    m = Map(seed)
    a, b = m.test_segments(80)
    got = m.world.segments_free(a, b)
    t = np.linspace(0.0, 1.0, 201)
    for pa, pb, free in zip(a, b, got):
        samples = pa + t[:, None] * (pb - pa)
        slack = m.slack_many(samples)
        if free:
            assert np.all(slack >= -TOL)
            assert np.all(m.world.points_free(samples))
        elif np.all(slack > m.wingspan):  # obviously clear along its whole length: must be free
            pytest.fail(f"{pa}->{pb} is far from everything but judged blocked")


def test_segments_free_simple_cases():
    world = World.from_scenario(load_scenario(None))
    a = np.array([[10, 90], [10, 10], [10, 10], [5, 5], [30, 40]], float)
    b = np.array([[90, 20], [90, 10], [10, 10], [95, 5], [30, 40]], float)
    assert world.segments_free(a, b).tolist() == [False, True, True, True, False]
    assert world.segments_free(np.zeros((0, 2)), np.zeros((0, 2))).shape == (0,)
    assert world.path_free(np.array([[10, 10], [90, 10], [95, 50]]))
    assert not world.path_free(np.array([[10, 10], [30, 40]]))


# --------------------------------------------------------------------------- clearance


@FEW
@given(SEEDS)
def test_clearance_matches_reference(seed):
    m = Map(seed)
    pts = m.test_points(200)
    got = m.world.clearance(pts)
    for p, c_got in zip(pts, got):
        ref = math.inf
        for c, r in m.circles:
            ref = min(ref, max(0.0, math.dist(p, c) - r))
        for poly in m.polygons:
            ref = min(ref, poly.distance(Point(p)))
        assert c_got == pytest.approx(ref, abs=1e-9)


@FEW
@given(SEEDS)
def test_path_clearance_matches_reference(seed):
    m = Map(seed)
    for _ in range(20):
        k = int(m.rng.integers(1, 7))
        path = m.rng.uniform(-5, 105, size=(k, 2))
        ref = math.inf
        for c, r in m.circles:
            d = min(circle_segment_distance(path[i], path[i + 1], c) for i in range(k - 1)) if k > 1 \
                else math.dist(path[0], c)
            ref = min(ref, max(0.0, d - r))
        geom = LineString(path) if k > 1 else Point(path[0])
        for poly in m.polygons:
            ref = min(ref, poly.distance(geom))
        assert m.world.path_clearance(path) == pytest.approx(ref, abs=1e-9)


def test_clearance_without_obstacles_is_infinite():
    world = World(Polygon([(0, 0), (10, 0), (10, 10), (0, 10)]), [], 1.0)
    assert np.all(np.isinf(world.clearance(np.array([[5, 5], [1, 1]]))))
    assert math.isinf(world.path_clearance(np.array([[2, 2], [8, 8]])))
    assert world.free.area == pytest.approx((10 - 2 * (1 + SAFETY_EPS)) ** 2, rel=1e-3)


def test_clearance_known_values():
    circle = CircleObstacle((50.0, 50.0), 10.0, "c")
    square = PolygonObstacle(np.array([[0, 0], [10, 0], [10, 10], [0, 10]], float), "p")
    world = World(Polygon([(-50, -50), (150, -50), (150, 150), (-50, 150)]), [circle, square], 1.0)
    got = world.clearance(np.array([[50, 50], [50, 65], [13, 14], [5, 5], [20, 5]]))
    np.testing.assert_allclose(got, [0, 5, 5, 0, 10], atol=1e-12)
    assert world.path_clearance(np.array([[20, 30], [80, 30]])) == pytest.approx(10.0)
    # the line x + y = 30 passes the square's corner (10, 10) at 10 / sqrt(2)
    assert world.path_clearance(np.array([[0, 30], [30, 0]])) == pytest.approx(10 / math.sqrt(2), abs=1e-9)
    assert world.path_clearance(np.array([[45, 50], [55, 50]])) == 0.0
    assert world.path_clearance(np.array([[50, 63]])) == pytest.approx(3.0)


# --------------------------------------------------------------------------- conservativeness


def _edges(poly: Polygon) -> np.ndarray:
    rings = [poly.exterior, *poly.interiors]
    segs = []
    for ring in rings:
        c = np.asarray(ring.coords)
        segs.append(np.stack([c[:-1], c[1:]], axis=1))
    return np.concatenate(segs)


def _polys(geom) -> list[Polygon]:
    return [g for g in shapely.get_parts(geom) if g.geom_type == "Polygon" and not g.is_empty]


@FEW
@given(SEEDS)
def test_inflated_obstacles_are_conservative(seed):
    """Vertices, edge midpoints and indeed every point of each grown obstacle's outline keep at
    least the wingspan from the raw obstacle; and everything closer is inside the grown one."""
    m = Map(seed)
    w = m.wingspan
    assert len(m.world.inflated) == len(m.obstacles)
    for ob, grown in zip(m.obstacles, m.world.inflated):
        edges = _edges(grown)
        verts, mids = edges[:, 0], edges.mean(axis=1)
        if isinstance(ob, CircleObstacle):
            c, r = np.array(ob.center), ob.radius
            for p in np.vstack([verts, mids]):
                assert math.dist(p, c) - r >= w
            for e in edges:
                assert circle_segment_distance(e[0], e[1], c) - r >= w
            raw_near = Point(c).buffer(r + w * 0.999, quad_segs=64)
        else:
            raw = Polygon(ob.points)
            for p in np.vstack([verts, mids]):
                assert raw.distance(Point(p)) >= w
            for e in edges:
                assert raw.distance(LineString(e)) >= w
            raw_near = raw.buffer(w * 0.999, quad_segs=64)  # inscribed arcs: inside the true grown shape
        assert grown.covers(raw_near)


@FEW
@given(SEEDS)
def test_free_space_outline_keeps_the_wingspan(seed):
    """Every edge of the free space keeps the wingspan from every raw obstacle and from the area
    boundary, and lies in the area."""
    m = Map(seed)
    w = m.wingspan
    for poly in _polys(m.world.free):
        edges = _edges(poly)
        lines = shapely.linestrings(edges)
        assert np.all(shapely.covers(m.area, lines))
        assert np.all(shapely.distance(m.area.exterior, lines) >= w - TOL)
        for c, r in m.circles:
            d = np.array([circle_segment_distance(e[0], e[1], c) for e in edges])
            assert np.all(d - r >= w - TOL)
        for raw in m.polygons:
            assert np.all(shapely.distance(raw, lines) >= w - TOL)


# --------------------------------------------------------------------------- corners


@FEW
@given(SEEDS)
def test_reflex_corners_are_on_the_free_space_boundary(seed):
    m = Map(seed)
    corners = m.world.corners
    free = m.world.free
    assert len(corners.xy) > 0
    boundary = free.boundary
    verts = {tuple(v) for poly in _polys(free) for v in _edges(poly)[:, 0]}
    for v, p, n in zip(corners.xy, corners.prev, corners.next):
        assert boundary.distance(Point(v)) < 1e-9
        assert tuple(v) in verts
        # reflex: a point just off the vertex along the bisector of its two edges is not free
        up, un = (p - v) / np.linalg.norm(p - v), (n - v) / np.linalg.norm(n - v)
        bis = up + un
        if np.linalg.norm(bis) < 1e-6:
            continue
        eps = 1e-4 * min(np.linalg.norm(p - v), np.linalg.norm(n - v))
        q = v + eps * bis / np.linalg.norm(bis)
        assert not free.contains(Point(q)), f"corner {v} is not reflex"


@FEW
@given(SEEDS)
def test_every_reflex_vertex_is_a_corner(seed):
    """The converse: each free-space vertex whose bisector points out of free space is listed."""
    m = Map(seed)
    free = m.world.free
    listed = {tuple(v) for v in m.world.corners.xy}
    for poly in _polys(free):
        for ring in [poly.exterior, *poly.interiors]:
            c = np.asarray(ring.coords)[:-1]
            for i, v in enumerate(c):
                p, n = c[i - 1], c[(i + 1) % len(c)]
                up, un = (p - v) / np.linalg.norm(p - v), (n - v) / np.linalg.norm(n - v)
                if abs(up[0] * un[1] - up[1] * un[0]) < 1e-6:
                    continue  # straight (or folded back): no turn to classify
                eps = 1e-4 * min(np.linalg.norm(p - v), np.linalg.norm(n - v))
                q = v + eps * (up + un) / np.linalg.norm(up + un)
                if not free.contains(Point(q)):
                    assert tuple(v) in listed, f"reflex vertex {v} missing from corners"


def test_paper_corners_include_obstacle_corners():
    world = World.from_scenario(load_scenario(None))
    xy = world.corners.xy
    # every raw polygon vertex is convex, so its grown image yields corners within ~wingspan
    for ob in world.obstacles:
        if isinstance(ob, PolygonObstacle):
            for v in ob.points:
                d = np.linalg.norm(xy - v, axis=1)
                assert d.min() <= world.inflation * 1.01
