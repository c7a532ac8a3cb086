"""Independent references for the planner tests: a safety checker and shortest-path bounds.

Nothing here uses mavplan.world.free_space or mavplan.world.visgraph. The scenario's raw geometry is read from
mavplan.scenario.model objects and rebuilt with plain shapely and numpy:

* ``violations`` / ``assert_safe``: a polyline is safe when every segment keeps at least the
  wingspan (minus 1e-6 m) from every raw obstacle -- circles by the exact point-to-segment
  distance from the centre minus the radius, polygons by ``LineString.distance(Polygon)`` on a
  freshly built polygon -- and lies inside the area at least the wingspan from its boundary.

* ``Reference``: free space approximated twice, from inside and from outside.
  ``conservative`` free space is a subset of the true free space (every blocked shape is grown
  so that its edges stay outside the true inflated shape: circles as circumscribed polygons,
  other shapes buffered and then re-buffered by a larger distance until a vectorised distance
  check of every edge says so). ``generous`` free space is a superset (circles as inscribed
  polygons, plain buffers whose vertices lie on the true arcs). So, for the true shortest length
  L* and the true "a path exists":

      generous length <= L* <= conservative length
      conservative connects the ends  =>  a path exists  =>  generous connects the ends

  Lengths come from a visibility graph over the free polygon's reflex vertices (the only ones a
  taut string bends round) plus the two ends, every pair whose line is tangent to the boundary
  at both of its vertices checked by shapely ``covers`` on the (prepared) free polygon, and
  Dijkstra with heapq. ``prune=False`` keeps every vertex and every pair (slow, but obviously
  correct); tests/test_independent.py checks that both give the same lengths. Connectivity
  comes from the free polygon's connected parts.
"""

from __future__ import annotations

import heapq
import math
from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import LinearRing, LineString, MultiPolygon, Point, Polygon
from shapely.geometry.polygon import orient

from mavplan.scenario.model import CircleObstacle, Scenario

TOL = 1e-6  # m


# --------------------------------------------------------------------------- raw geometry


@dataclass(frozen=True)
class RawMap:
    """The scenario's raw shapes, rebuilt here: area ring, circles (K, 3), polygons."""

    area: np.ndarray  # (N, 2)
    circles: np.ndarray  # (K, 3): cx, cy, r
    polygons: tuple[np.ndarray, ...]
    wingspan: float

    @classmethod
    def of(cls, scenario: Scenario, altitude: float | None = None) -> "RawMap":
        """The obstacles that block at ``altitude`` (default: the vehicle's), see blocking()."""
        obstacles = blocking(scenario, altitude)
        circles = [(o.center[0], o.center[1], o.radius) for o in obstacles if isinstance(o, CircleObstacle)]
        polys = tuple(np.asarray(o.points, float) for o in obstacles if not isinstance(o, CircleObstacle))
        return cls(np.asarray(scenario.area, float), np.asarray(circles, float).reshape(-1, 3), polys,
                   float(scenario.vehicle.wingspan))


def blocking(scenario: Scenario, altitude: float | None = None) -> list:
    """The obstacles a vehicle at ``altitude`` m above home must go round: those without a
    height, and those whose top plus the vehicle's vertical clearance reaches above it."""
    alt = scenario.vehicle.altitude if altitude is None else altitude
    clearance = scenario.vehicle.vertical_clearance
    return [o for o in scenario.obstacles if o.height is None or o.height + clearance > alt]


def _raw(target) -> RawMap:
    return target if isinstance(target, RawMap) else RawMap.of(target)


def point_segment_distance(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Distance from every point c (K, 2) to every segment a-b (S, 2): an (S, K) array."""
    a, b, c = a[:, None, :], b[:, None, :], c[None, :, :]
    ab = b - a
    ac = c - a
    len2 = np.sum(ab * ab, axis=-1)
    t = np.where(len2 > 0, np.sum(ac * ab, axis=-1) / np.where(len2 > 0, len2, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    closest = a + t[..., None] * ab
    return np.hypot(*(closest - c).transpose(2, 0, 1))


def clearance(target, path) -> float:
    """Smallest distance (m) from the polyline to any raw obstacle (inf without obstacles)."""
    m = _raw(target)
    path = np.asarray(path, float).reshape(-1, 2)
    geom = Point(path[0]) if len(path) == 1 else LineString(path)
    best = math.inf
    if len(m.circles):
        a, b = (path[:-1], path[1:]) if len(path) > 1 else (path, path)
        d = point_segment_distance(a, b, m.circles[:, :2]) - m.circles[None, :, 2]
        best = min(best, float(d.min()))
    for pts in m.polygons:
        best = min(best, float(geom.distance(Polygon(pts))))
    return best


def boundary_clearance(target, path) -> float:
    """Distance from the polyline to the area boundary, negative if it leaves the area."""
    m = _raw(target)
    path = np.asarray(path, float).reshape(-1, 2)
    geom = Point(path[0]) if len(path) == 1 else LineString(path)
    area = Polygon(m.area)
    if not area.covers(geom):
        return -math.inf
    return float(geom.distance(LinearRing(m.area)))


def violations(target, path, start=None, goal=None, tol: float = TOL) -> list[str]:
    """Everything wrong with a path (empty list: safe), in words for assertion messages."""
    m = _raw(target)
    path = np.asarray(path, float)
    out = []
    if path.ndim != 2 or path.shape[1] != 2 or len(path) < 2:
        return [f"not a polyline of at least two XY points: shape {path.shape}"]
    if not np.isfinite(path).all():
        return ["non-finite coordinates"]
    c = clearance(m, path)
    if c < m.wingspan - tol:
        out.append(f"comes {c:.9f} m from an obstacle (wingspan {m.wingspan:g} m)")
    bc = boundary_clearance(m, path)
    if bc < m.wingspan - tol:
        out.append("leaves the area" if bc == -math.inf
                   else f"comes {bc:.9f} m from the area boundary (wingspan {m.wingspan:g} m)")
    if start is not None and not np.array_equal(path[0], np.asarray(start, float)):
        out.append(f"starts at {path[0].tolist()}, not at the start {list(start)}")
    if goal is not None and not np.array_equal(path[-1], np.asarray(goal, float)):
        out.append(f"ends at {path[-1].tolist()}, not at the goal {list(goal)}")
    return out


def segment_slack(target, a, b) -> np.ndarray:
    """For many separate segments a[i]-b[i]: how much farther than the wingspan each keeps from
    every raw obstacle and the area boundary (negative: too close; -inf: leaves the area)."""
    m = _raw(target)
    a, b = np.asarray(a, float).reshape(-1, 2), np.asarray(b, float).reshape(-1, 2)
    out = np.full(len(a), np.inf)
    if len(a) == 0:
        return out
    if len(m.circles):
        d = point_segment_distance(a, b, m.circles[:, :2]) - m.circles[None, :, 2]
        out = np.minimum(out, d.min(axis=1))
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    for pts in m.polygons:
        out = np.minimum(out, shapely.distance(Polygon(pts), lines))
    area = Polygon(m.area)
    out = np.minimum(out, shapely.distance(LinearRing(m.area), lines))
    out = out - m.wingspan
    return np.where(shapely.covers(area, lines), out, -np.inf)


def assert_safe(target, path, start=None, goal=None, what: str = "path") -> None:
    problems = violations(target, path, start, goal)
    assert not problems, f"{what}: " + "; ".join(problems)


def length(path) -> float:
    path = np.asarray(path, float)
    return float(np.hypot(*np.diff(path, axis=0).T).sum()) if len(path) > 1 else 0.0


# --------------------------------------------------------------------------- inflated shapes


def _edges(geom) -> np.ndarray:
    """Every edge of every ring of a polygonal geometry, as shapely LineStrings."""
    segs = []
    for ring in shapely.get_rings(shapely.get_parts(geom)):
        xy = np.asarray(ring.coords)
        segs.append(np.stack([xy[:-1], xy[1:]], axis=1))
    return shapely.linestrings(np.concatenate(segs)) if segs else np.zeros(0, object)


def outer_buffer(geom, distance: float, quad_segs: int) -> Polygon | MultiPolygon:
    """A buffer of ``geom`` that contains the true buffer by ``distance``: grown until every
    edge of the result is at least ``distance`` from ``geom`` (checked, never assumed)."""
    r = distance
    for _ in range(30):
        out = shapely.buffer(geom, r, quad_segs=quad_segs)
        closest = float(shapely.distance(geom, _edges(out)).min())
        if closest >= distance:
            return out
        r *= 1.0 + max(2.0 * (distance - closest) / distance, 1e-9)
    raise AssertionError("outer buffer did not converge")


def inner_buffer(geom, distance: float, quad_segs: int) -> Polygon | MultiPolygon:
    """A buffer of ``geom`` inside the true buffer by ``distance`` (vertices on the arcs)."""
    out = shapely.buffer(geom, distance * (1 - 1e-9), quad_segs=quad_segs)
    verts = shapely.points(shapely.get_coordinates(out))
    assert float(shapely.distance(geom, verts).max()) <= distance + 1e-9, "inner buffer reaches too far"
    return out


def regular_polygon(cx: float, cy: float, radius: float, n: int, outside: bool) -> Polygon:
    """Regular n-gon around a circle: ``outside`` -> edges tangent to it (contains the disc),
    else vertices on it (inside the disc). One vertex at angle 0."""
    r = radius / math.cos(math.pi / n) if outside else radius
    t = 2 * math.pi * np.arange(n) / n
    return Polygon(np.c_[cx + r * np.cos(t), cy + r * np.sin(t)])


# --------------------------------------------------------------------------- reference


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


@dataclass
class Reference:
    """Free space of a scenario for obstacles grown by the wingspan (+ ``extra``), times ``scale``,
    approximated from inside (``conservative``) or from outside."""

    target: object
    conservative: bool = True
    scale: float = 1.0  # multiplies every grown distance (circle radius + wingspan, buffer distance)
    extra: float = 0.0  # m added to the wingspan (a passage must be this much wider to count)
    circle_segments: int = 64
    quad_segs: int = 16
    prune: bool = True  # only reflex vertices, only pairs tangent at both ends (the same shortest paths)
    free: Polygon | MultiPolygon = field(init=False)

    def __post_init__(self):
        m = _raw(self.target)
        self.map = m
        d = (m.wingspan + self.extra) * self.scale
        radii = (m.circles[:, 2] + m.wingspan + self.extra) * self.scale
        area = Polygon(m.area)
        if self.conservative:
            blocked = [regular_polygon(cx, cy, r, self.circle_segments, True)
                       for (cx, cy, _), r in zip(m.circles, radii)]
            blocked += [outer_buffer(Polygon(p), d, self.quad_segs) for p in m.polygons]
            blocked.append(outer_buffer(LinearRing(m.area), d, self.quad_segs))
        else:
            blocked = [regular_polygon(cx, cy, r, self.circle_segments, False)
                       for (cx, cy, _), r in zip(m.circles, radii)]
            blocked += [inner_buffer(Polygon(p), d, self.quad_segs) for p in m.polygons]
            blocked.append(inner_buffer(LinearRing(m.area), d, self.quad_segs))
        free = area.difference(shapely.union_all(blocked))
        if not free.is_valid:
            free = shapely.make_valid(free)
        parts = [g for g in shapely.get_parts(free) if isinstance(g, Polygon) and not g.is_empty]
        self.parts = parts
        self.free = MultiPolygon(parts) if len(parts) != 1 else parts[0]
        shapely.prepare(self.free)

    # --- connectivity
    def part_of(self, xy) -> int | None:
        p = Point(float(xy[0]), float(xy[1]))
        for i, part in enumerate(self.parts):
            if part.covers(p):
                return i
        return None

    def connects(self, start, goal) -> bool:
        """Start and goal in one connected part of this free space."""
        a, b = self.part_of(start), self.part_of(goal)
        return a is not None and a == b

    # --- shortest path
    def _graph(self):
        """Visibility among the free polygon's vertices (built once, pairs in one part): with
        ``prune``, among its reflex vertices, and only the pairs tangent at both ends."""
        if getattr(self, "_nodes", None) is None:
            nodes, owner, before, after = [], [], [], []
            for k, part in enumerate(self.parts):
                part = orient(part, 1.0)  # free space left of every edge
                for ring in [part.exterior, *part.interiors]:
                    pts = np.asarray(ring.coords)[:-1]
                    nodes.append(pts)
                    owner.append(np.full(len(pts), k))
                    before.append(np.roll(pts, 1, axis=0))
                    after.append(np.roll(pts, -1, axis=0))
            empty = np.zeros((0, 2))
            self._nodes = np.concatenate(nodes) if nodes else empty
            self._owner = np.concatenate(owner) if owner else np.zeros(0, int)
            self._before = np.concatenate(before) if before else empty
            self._after = np.concatenate(after) if after else empty
            turn = _cross(self._nodes - self._before, self._after - self._nodes)
            scale = np.hypot(*(self._nodes - self._before).T) * np.hypot(*(self._after - self._nodes).T)
            # a right turn with free space on the left: the boundary bends round into free space
            self._reflex = turn <= 1e-9 * scale if self.prune else np.ones(len(self._nodes), bool)
            self._adj = [[] for _ in range(len(self._nodes))]
            for k, part in enumerate(self.parts):
                shapely.prepare(part)
                idx = np.flatnonzero((self._owner == k) & self._reflex)
                a, b = np.triu_indices(len(idx), k=1)
                i, j = idx[a], idx[b]
                keep = self._tangent(i, self._nodes[j]) & self._tangent(j, self._nodes[i])
                i, j = i[keep], j[keep]
                self._link(part, i, j, self._nodes[i], self._nodes[j], self._adj)
        return self._nodes, self._owner, self._adj

    def _tangent(self, i: np.ndarray, towards: np.ndarray) -> np.ndarray:
        """Whether the line from vertex i[k] towards ``towards[k]`` leaves both of the vertex's
        neighbours on one side (or runs along one): else a path on it would cut the corner."""
        if not self.prune:
            return np.ones(len(i), bool)
        v = self._nodes[i]
        d = towards - v
        s1 = _cross(d, self._before[i] - v) / np.maximum(np.hypot(*d.T) * np.hypot(*(self._before[i] - v).T), 1e-300)
        s2 = _cross(d, self._after[i] - v) / np.maximum(np.hypot(*d.T) * np.hypot(*(self._after[i] - v).T), 1e-300)
        return s1 * s2 >= -1e-12

    @staticmethod
    def _link(part, i, j, p, q, adj) -> None:
        """Join ``i[k]`` and ``j[k]`` in ``adj`` where the segment ``p[k]``-``q[k]`` lies in ``part``
        (one vectorised covers test for all of them)."""
        p, q = np.atleast_2d(np.asarray(p, float)), np.atleast_2d(np.asarray(q, float))
        i, j = np.broadcast_to(i, len(p)), np.broadcast_to(j, len(p))
        if not len(p):
            return
        distinct = np.any(p != q, axis=1)
        lines = shapely.linestrings(np.stack([p, q], axis=1)[distinct])
        ok = np.flatnonzero(distinct)[shapely.covers(part, lines)]
        w = np.hypot(*(q[ok] - p[ok]).T)
        for a, b, d in zip(i[ok].tolist(), j[ok].tolist(), w.tolist()):
            adj[a].append((b, d))
            adj[b].append((a, d))

    def shortest(self, start, goal) -> tuple[float, np.ndarray | None]:
        """Length and polyline of the shortest path in this free space (inf, None if none)."""
        start, goal = np.asarray(start, float), np.asarray(goal, float)
        if not self.connects(start, goal):
            return math.inf, None
        k = self.part_of(start)
        part = self.parts[k]
        nodes, owner, base = self._graph()
        n = len(nodes)
        s, g = n, n + 1
        adj = {s: [], g: []}
        extra: dict[int, list] = {}
        mine = np.flatnonzero((owner == k) & self._reflex)
        for end, xy in ((s, start), (g, goal)):
            joins: dict[int, list] = defaultdict(list)
            ends = np.repeat(xy[None], len(mine), axis=0)
            tangent = mine[self._tangent(mine, ends)]
            self._link(part, end, tangent, ends[:len(tangent)], nodes[tangent], joins)
            adj[end] = joins.pop(end, [])
            for v, edges in joins.items():  # the vertex side of each join, kept apart from the base graph
                extra.setdefault(v, []).extend(edges)
        self._link(part, s, g, start, goal, adj)
        allxy = np.concatenate([nodes, start[None], goal[None]])

        def neighbours(u):
            if u in adj:
                yield from adj[u]
                return
            yield from base[u]
            yield from extra.get(u, ())

        dist = {s: 0.0}
        prev = {}
        heap = [(0.0, s)]
        done = set()
        while heap:
            d, u = heapq.heappop(heap)
            if u in done:
                continue
            done.add(u)
            if u == g:
                break
            for v, w in neighbours(u):
                nd = d + w
                if nd < dist.get(v, math.inf):
                    dist[v] = nd
                    prev[v] = u
                    heapq.heappush(heap, (nd, v))
        if g not in dist:
            return math.inf, None
        route = [g]
        while route[-1] != s:
            route.append(prev[route[-1]])
        return dist[g], allxy[route[::-1]]


def bounds(target, start, goal, circle_segments: int = 64, quad_segs: int = 16,
           scale: float = 1.0) -> tuple[float, float]:
    """(lower, upper) bounds of the true shortest length: generous and conservative references."""
    lo, _ = Reference(target, conservative=False, circle_segments=circle_segments, quad_segs=quad_segs).shortest(start, goal)
    hi, _ = Reference(target, conservative=True, scale=scale, circle_segments=circle_segments,
                      quad_segs=quad_segs).shortest(start, goal)
    return lo, hi
