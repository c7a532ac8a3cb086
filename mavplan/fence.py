"""A geofence that fits the autopilot and keeps off the flight path.

Autopilots store few fence items (PX4: 64, ArduPilot: at most 255), and a city block of
buildings has hundreds of vertices. The fence is therefore fitted to the planned route (the
path, the straight return leg of RTL, the rally points) in local metres:

* Every fence shape contains its raw obstacles: shapes only ever grow (a polygon loses a
  vertex by filling a notch or by extending its two neighbouring edges until they meet;
  neighbours merge into their convex hull; any shape may become its enclosing circle).
* Every shape keeps ``margin`` from the route: a step that would come closer is never taken.
  With ``margin="auto"`` (the default of ``--fence-margin``) the margin is the largest, up to
  ArduPilot's FENCE_MARGIN default of 2 m, that every obstacle and the area's edge leave: the
  plan keeps only the wingspan from them, and the fence is a backstop, so a narrow wingspan
  must not make a valid plan fail. A margin given in metres is kept strictly: an obstacle
  that is itself closer is an error that names it and says by how much.
* Obstacles within ``NEAR_M`` of the route must be fenced. Farther ones are fenced as long as
  the items allow; when they do not, the farthest are left out first.

The steps are taken greedily, cheapest first, until the fence fits: the cost of a step is the
area it adds to the fence per item it saves; leaving out an obstacle costs its area per item,
weighted down with the square of its distance beyond ``NEAR_M``. With enough items nothing is
simplified and the fence is the raw obstacles, as drawn.

The inclusion polygon is the area. If it has more vertices than a polygon may have, it loses
convex corners (it only shrinks, and never to within ``margin`` of the route); the route must
keep ``margin`` from the area's edge too.

Guarantees hold for the coordinates as computed (the .plan file stores them in full); MAVLink's
1e-7 degree integers move a vertex by less than 1 cm.
"""

from __future__ import annotations

import dataclasses
import heapq
import itertools
import math
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import LineString, MultiLineString, Point, Polygon

from mavplan.errors import MavplanError
from mavplan.scenario.model import CircleObstacle, Scenario

DEFAULT_MARGIN_M = 2.0  # ArduPilot's FENCE_MARGIN default: AC_FENCE_MARGIN_DEFAULT 2.0f (libraries/AC_Fence/AC_Fence.h)
AUTO_MARGIN = "auto"  # the largest margin up to DEFAULT_MARGIN_M that the route leaves (see auto_margin)
NEAR_M = 50.0  # obstacles this close to the route must be fenced
# Beyond this, an obstacle is only ever left out, never simplified or merged: leaving it out
# costs (NEAR_M / d)^2 = 1/16 of its area per item or less, less than any step would add.
STEP_REACH_M = 4 * NEAR_M
MERGE_NEIGHBOURS = 6  # merges are tried with this many nearest groups
CIRCLE_HULL_SIDES = 32  # a circle takes part in a merge as its circumscribed 32-gon
TOL = 1e-9  # m


class FenceFitError(MavplanError):
    """The fence cannot both fit the autopilot and keep off the route: exit code 2."""


@dataclass
class FenceShape2D:
    """A fitted fence shape in local metres: an exclusion polygon (CCW ring) or circle, or
    (while fitting) ``parts``: obstacles that touch one another, each still as drawn."""

    kind: str  # "polygon" | "circle" | "parts"
    members: tuple[int, ...]  # obstacle indices it contains
    ring: np.ndarray | None = None
    center: tuple[float, float] | None = None
    radius: float | None = None
    parts: tuple["FenceShape2D", ...] = ()

    @property
    def items(self) -> int:
        if self.kind == "parts":
            return sum(p.items for p in self.parts)
        return 1 if self.kind == "circle" else len(self.ring)

    def geometry(self) -> shapely.Geometry:
        """The shape as a shapely geometry (a circle as a polygon that contains it)."""
        if self.kind == "parts":
            return shapely.union_all([p.geometry() for p in self.parts])
        if self.kind == "circle":
            return Polygon(_circle_points(self.center, self.radius, 128))
        return Polygon(self.ring)

    @property
    def area(self) -> float:
        if self.kind == "circle":
            return math.pi * self.radius ** 2
        return float(self.geometry().area)


@dataclass
class FittedFence:
    """The fence to write: the inclusion ring, the exclusion shapes, and what was left out."""

    inclusion: np.ndarray  # (N, 2) local ring of the (maybe simplified) area
    shapes: list[FenceShape2D]
    left_out: list[tuple[int, float]] = field(default_factory=list)  # (obstacle index, distance to route)
    simplified: int = 0  # obstacles whose shape is not their raw outline
    margin: float = DEFAULT_MARGIN_M  # what every shape keeps from the route, m
    auto_margin: bool = False  # the margin was chosen from the route (AUTO_MARGIN), not given
    margin_limited_by: str | None = None  # with auto_margin: what holds it below DEFAULT_MARGIN_M

    @property
    def items(self) -> int:
        return len(self.inclusion) + sum(s.items for s in self.shapes)

    def summary(self, scenario: Scenario) -> str:
        """One line for the command's report."""
        fenced = sum(len(s.members) for s in self.shapes)
        polys = sum(s.kind == "polygon" for s in self.shapes)
        circles = len(self.shapes) - polys
        text = (f"fence: {self.items} items: the area, {fenced} obstacle{'s' if fenced != 1 else ''} in "
                f"{polys} polygon{'s' if polys != 1 else ''} and {circles} circle{'s' if circles != 1 else ''}")
        if self.simplified:
            text += f" ({self.simplified} simplified or merged, each still containing its obstacles)"
        if self.left_out:
            nearest = min(self.left_out, key=lambda t: t[1])
            text += (f"; left out {len(self.left_out)} obstacle{'s' if len(self.left_out) != 1 else ''} "
                     f"{nearest[1]:.0f} m or more from the route (nearest: {scenario.obstacles[nearest[0]].source})")
        return text


# --------------------------------------------------------------------------- geometry helpers


def route_geometry(lines: list[np.ndarray], points: list[tuple[float, float]] = ()) -> shapely.Geometry:
    """The route fence shapes must keep off: polylines (path, return legs) and points (rally)."""
    parts = [LineString(np.asarray(line, float)) for line in lines if len(line) >= 2]
    singles = [np.asarray(line, float)[0] for line in lines if len(line) == 1] + [np.asarray(p, float) for p in points]
    geoms = [MultiLineString(parts)] if parts else []
    geoms += [Point(p) for p in singles]
    return shapely.union_all(geoms) if geoms else shapely.GeometryCollection()


def _ccw(ring: np.ndarray) -> np.ndarray:
    """The ring counter-clockwise, without a closing point (shoelace sign, no shapely)."""
    ring = np.asarray(ring, float)
    if len(ring) >= 2 and ring[0, 0] == ring[-1, 0] and ring[0, 1] == ring[-1, 1]:
        ring = ring[:-1]
    x, y = ring[:, 0], ring[:, 1]
    twice_area = float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
    return ring if twice_area >= 0 else ring[::-1].copy()


def _cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (b[..., 0] - o[..., 0])


def _circle_points(center, radius, sides: int = CIRCLE_HULL_SIDES) -> np.ndarray:
    """Vertices of a regular polygon that contains the disc (edges tangent to it)."""
    r = radius / math.cos(math.pi / sides) + 1e-9
    t = np.linspace(0, 2 * math.pi, sides, endpoint=False)
    return np.c_[center[0] + r * np.cos(t), center[1] + r * np.sin(t)]


def _hull(points: np.ndarray) -> np.ndarray:
    hull = shapely.convex_hull(shapely.multipoints(points))
    return _ccw(np.asarray(hull.exterior.coords))


def _enclosing_circle(points: np.ndarray) -> tuple[tuple[float, float], float]:
    mp = shapely.multipoints(points)
    c = shapely.minimum_bounding_circle(mp).centroid
    center = np.array([c.x, c.y])
    radius = float(np.linalg.norm(points - center, axis=1).max()) * (1 + 1e-12) + 1e-6
    return (float(center[0]), float(center[1])), radius


# --------------------------------------------------------------------------- the fitter


class _Fitter:
    """Greedy coarsening of per-obstacle fence shapes until they fit ``budget`` items."""

    def __init__(self, scenario: Scenario, route, margin: float, budget: int, max_vertices: int,
                 raw: list[shapely.Geometry]):
        self.scenario = scenario
        self.route = route
        self.raw = raw  # the raw obstacles (circles as inscribed 128-gons): none may be cut by a shape
        self.raw_tree = shapely.STRtree(raw) if raw else None
        self.margin = margin
        self.budget = budget
        self.max_vertices = max_vertices
        self.groups: dict[int, FenceShape2D] = {}
        self.version: dict[int, int] = {}
        self.required: dict[int, bool] = {}
        self.distance: dict[int, float] = {}
        self.raw_area: dict[int, float] = {}
        self.neighbours: dict[int, set[int]] = {}
        self.left_out: list[tuple[int, float]] = []
        self.heap: list = []
        self.ids = itertools.count()
        self.seq = itertools.count()
        self.items = 0  # the fence items of all groups, kept up to date

    # --- measures
    def clearance(self, shape: FenceShape2D) -> float:
        if self.route.is_empty:
            return math.inf
        if shape.kind == "parts":
            return min(self.clearance(p) for p in shape.parts)
        if shape.kind == "circle":
            return float(self.route.distance(Point(shape.center))) - shape.radius
        return float(self.route.distance(Polygon(shape.ring)))

    def valid(self, shape: FenceShape2D) -> bool:
        """Keeps the margin from the route, is a simple polygon within the vertex limit, and
        touches no obstacle it does not contain whole (so that none is cut by the fence)."""
        if shape.kind == "parts":
            return all(self.valid(dataclasses.replace(p, members=shape.members)) for p in shape.parts)
        if shape.kind == "polygon":
            if len(shape.ring) < 3 or len(shape.ring) > self.max_vertices or not Polygon(shape.ring).is_valid:
                return False
        if self.clearance(shape) < self.margin - 1e-7:
            return False
        if self.raw_tree is not None:
            geom = shape.geometry()
            hits = self.raw_tree.query(geom, predicate="intersects")
            if len(set(map(int, hits)) - set(shape.members)):
                return False
        return True

    def total(self) -> int:
        return self.items

    # --- set-up
    def add(self, shape: FenceShape2D, required: bool, distance: float, raw_area: float) -> int:
        gid = next(self.ids)
        self.groups[gid] = shape
        self.items += shape.items
        self.version[gid] = 0
        self.required[gid] = required
        self.distance[gid] = distance
        self.raw_area[gid] = raw_area
        self.neighbours[gid] = set()
        return gid

    def link_neighbours(self) -> None:
        ids = list(self.groups)
        if len(ids) < 2:
            return
        centres = np.array([self._centre(self.groups[g]) for g in ids])
        k = min(MERGE_NEIGHBOURS + 1, len(ids))
        from scipy.spatial import cKDTree  # here: importing mavplan.fence stays light

        _, idx = cKDTree(centres).query(centres, k=k)
        for row, gid in zip(np.atleast_2d(idx), ids):
            for j in row[1:]:
                other = ids[int(j)]
                self.neighbours[gid].add(other)
                self.neighbours[other].add(gid)

    @classmethod
    def _centre(cls, shape: FenceShape2D) -> np.ndarray:
        return cls._points(shape).mean(axis=0)

    @classmethod
    def _points(cls, shape: FenceShape2D) -> np.ndarray:
        if shape.kind == "parts":
            return np.concatenate([cls._points(p) for p in shape.parts])
        return _circle_points(shape.center, shape.radius) if shape.kind == "circle" else shape.ring

    # --- candidate steps
    def fewer_vertices(self, shape: FenceShape2D) -> tuple[FenceShape2D, float] | None:
        """The valid one-vertex reduction that adds the least area: fill a notch (remove a
        reflex vertex) or extend the edges next to a short edge until they meet."""
        ring = shape.ring
        n = len(ring)
        if n <= 3:
            return None
        prv, nxt, nxt2 = np.roll(ring, 1, 0), np.roll(ring, -1, 0), np.roll(ring, -2, 0)
        cand: list[tuple[float, int, int]] = []  # (added area, kind 0 notch / 1 extension, index)
        cross = _cross(prv, ring, nxt)
        for i in np.flatnonzero(cross < 0):  # reflex in a CCW ring: removing it adds the triangle
            cand.append((-0.5 * float(cross[i]), 0, int(i)))
        # edge i -> i+1 replaced by the meeting point p of lines (prv[i], ring[i]) and (nxt2[i], nxt[i])
        d1 = ring - prv
        d2 = nxt - nxt2
        den = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
        ok = np.abs(den) > 1e-12
        diff = nxt - ring
        t = np.where(ok, (diff[:, 0] * d2[:, 1] - diff[:, 1] * d2[:, 0]) / np.where(ok, den, 1), -1)
        s = np.where(ok, (diff[:, 0] * d1[:, 1] - diff[:, 1] * d1[:, 0]) / np.where(ok, den, 1), -1)
        p = ring + t[:, None] * d1
        area = 0.5 * np.abs(_cross(ring, p, nxt))
        for i in np.flatnonzero(ok & (t > 0) & (s > 0)):
            cand.append((float(area[i]), 1, int(i)))
        cand.sort()
        for added, kind, i in cand[:12]:
            if kind == 0:
                new = np.delete(ring, i, axis=0)
            else:
                new = ring.copy()
                new[i] = p[i]
                new = np.delete(new, (i + 1) % n, axis=0)
            trial = FenceShape2D("polygon", shape.members, ring=_ccw(new))
            # a superset by construction when simple; checked on the old vertices all the same
            if self.valid(trial) and float(shapely.distance(Polygon(trial.ring), shapely.points(ring)).max()) <= 1e-7:
                return trial, added
        return None

    def as_circle(self, shape: FenceShape2D) -> tuple[FenceShape2D, float] | None:
        if shape.kind == "circle":
            return None
        center, radius = _enclosing_circle(self._points(shape))
        trial = FenceShape2D("circle", shape.members, center=center, radius=radius)
        return (trial, trial.area - shape.area) if self.valid(trial) else None

    def as_outline(self, shape: FenceShape2D) -> tuple[FenceShape2D, float] | None:
        """Touching obstacles as one polygon: the outline of their union (holes filled), with
        vertices taken off (fewer_vertices) while it has more than a polygon may have."""
        outline = _outline([self._points(p) if p.kind == "circle" else p.ring for p in shape.parts], shape.members)
        while outline is not None and outline.items > self.max_vertices:
            step = self.fewer_vertices(outline)
            outline = step[0] if step else None
        if outline is None or not self.valid(outline):
            return None
        return outline, outline.area - shape.area

    def merged(self, a: FenceShape2D, b: FenceShape2D) -> list[tuple[FenceShape2D, float]]:
        pts = np.concatenate([self._points(a), self._points(b)])
        members = tuple(sorted(a.members + b.members))
        out = []
        hull = FenceShape2D("polygon", members, ring=_hull(pts))
        if self.valid(hull):
            out.append((hull, hull.area - a.area - b.area))
        center, radius = _enclosing_circle(pts)
        circle = FenceShape2D("circle", members, center=center, radius=radius)
        if self.valid(circle):
            out.append((circle, circle.area - a.area - b.area))
        return out

    # --- the queue
    def push(self, gid: int) -> None:
        """Queue every step that involves group ``gid`` (with the versions they depend on)."""
        g = self.groups[gid]
        steps = []
        if self.distance[gid] > STEP_REACH_M:
            self.push_drop(gid)
            return
        if g.kind == "polygon":
            for trial, added in filter(None, (self.fewer_vertices(g), self.as_circle(g))):
                steps.append((trial, added, g.items - trial.items, (gid,)))
        elif g.kind == "parts":
            hull = FenceShape2D("polygon", g.members, ring=_hull(self._points(g)))
            hull_step = (hull, hull.area - g.area) if self.valid(hull) else None
            for trial, added in filter(None, (self.as_outline(g), hull_step, self.as_circle(g))):
                steps.append((trial, added, g.items - trial.items, (gid,)))
        for other in self.neighbours[gid]:
            if other in self.groups and self.distance[other] <= STEP_REACH_M:
                for trial, added in self.merged(g, self.groups[other]):
                    steps.append((trial, added, g.items + self.groups[other].items - trial.items, (gid, other)))
        for trial, added, saved, gids in steps:
            if saved > 0:
                key = tuple((x, self.version[x]) for x in gids)
                heapq.heappush(self.heap, (max(added, 0.0) / saved, next(self.seq), "step", key, trial))
        self.push_drop(gid)

    def push_drop(self, gid: int) -> None:
        """Queue leaving the group out (never for one within NEAR_M of the route)."""
        if not self.required[gid]:
            weight = (NEAR_M / max(self.distance[gid], NEAR_M)) ** 2
            cost = self.raw_area[gid] * weight / self.groups[gid].items
            heapq.heappush(self.heap, (cost, next(self.seq), "drop", ((gid, self.version[gid]),), None))

    def run(self) -> None:
        for gid in list(self.groups):
            self.push(gid)
        while self.total() > self.budget and self.heap:
            _, _, kind, key, trial = heapq.heappop(self.heap)
            if any(gid not in self.groups or self.version[gid] != v for gid, v in key):
                continue  # stale: a group it involves has changed since
            gids = [gid for gid, _ in key]
            if kind == "drop":
                gid = gids[0]
                self.left_out.extend((m, self.distance[gid]) for m in self.groups[gid].members)
                self._remove(gid)
                continue
            keep = gids[0]
            for other in gids[1:]:
                self.required[keep] |= self.required[other]
                self.distance[keep] = min(self.distance[keep], self.distance[other])
                self.raw_area[keep] += self.raw_area[other]
                self.neighbours[keep] |= self.neighbours[other]
                self._remove(other)
            self.neighbours[keep].discard(keep)
            for other in self.neighbours[keep]:  # the merged group is their neighbour now
                self.neighbours[other].add(keep)
            self.items += trial.items - self.groups[keep].items
            self.groups[keep] = trial
            self.version[keep] += 1  # every queued step that involves it is stale now
            self.push(keep)

    def _remove(self, gid: int) -> None:
        self.items -= self.groups[gid].items
        del self.groups[gid]
        for other in self.neighbours.pop(gid):
            if other in self.neighbours:
                self.neighbours[other].discard(gid)


def fit_fence(scenario: Scenario, route, max_items: int, max_vertices: int, margin: float | str = DEFAULT_MARGIN_M,
              where: str = "fence") -> FittedFence:
    """The fitted fence for ``scenario`` around ``route`` (see route_geometry), or
    FenceFitError saying which obstacle or limit makes that impossible. ``margin`` is metres,
    or AUTO_MARGIN for the largest the route leaves up to DEFAULT_MARGIN_M (FittedFence.margin
    says which was used)."""
    from mavplan.humanize import metres

    raw = [Point(ob.center).buffer(ob.radius, quad_segs=32) if isinstance(ob, CircleObstacle) else Polygon(ob.points)
           for ob in scenario.obstacles]
    gaps = _obstacle_gaps(scenario, route, raw)
    auto = margin == AUTO_MARGIN
    limited_by = None
    if auto:
        margin, limited_by = auto_margin(scenario, route, gaps)
    elif isinstance(margin, str) or not (math.isfinite(margin) and margin >= 0):
        raise FenceFitError(f"{where}: the fence margin must be 0 or more metres, or {AUTO_MARGIN}, got {margin}")
    inclusion = _fit_area(scenario, route, margin, max_vertices, where)
    if len(inclusion) > max_items:
        raise FenceFitError(f"{where}: the area alone needs {len(inclusion)} fence items, more than the {max_items} "
                            "the vehicle stores (--max-fence-items); use --fence none")
    budget = max_items - len(inclusion)
    fitter = _Fitter(scenario, route, margin, budget, max_vertices, raw)
    for i, ob in enumerate(scenario.obstacles):
        gap = float(gaps[i])
        if gap <= 1e-9:
            raise FenceFitError(f"{where}: the planned route runs through {ob.source}: no fence can keep off it "
                                "(a path that is not collision-free: plan it again)")
        if gap < margin - 1e-7:
            raise FenceFitError(
                f"{where}: {ob.source} is {metres(max(gap, 0.0))} from the planned route, so no fence round it can "
                f"keep the fence margin of {metres(margin)} ({metres(margin - max(gap, 0.0))} short); use "
                f"--fence-margin {max(math.floor(gap * 100) / 100, 0):g} or less, a larger vehicle.wingspan, or "
                "--fence none")
    for members in _touching_groups(raw):
        shape = _initial_shape(scenario, members)
        if shape.kind == "parts" and not fitter.valid(shape):  # a part over the vertex limit
            shape = fitter.as_outline(shape)[0] if fitter.as_outline(shape) else shape
        while shape.kind == "polygon" and shape.items > max_vertices:  # a polygon may have only so many
            step = fitter.fewer_vertices(shape) or fitter.as_circle(shape)
            if step is None:
                break
            shape = step[0]
        if not fitter.valid(shape):
            what = scenario.obstacles[members[0]].source + (f" and the {len(members) - 1} obstacles touching it"
                                                             if len(members) > 1 else "")
            raise FenceFitError(f"{where}: {what}: more vertices than the {max_vertices} a fence polygon may have, "
                                f"and no simpler shape round it keeps {metres(margin)} from the route or stays "
                                "clear of the other obstacles; use --fence none")
        gap = min(gaps[i] for i in members)
        area = raw[members[0]].area if len(members) == 1 else float(shapely.union_all([raw[i] for i in members]).area)
        fitter.add(shape, gap <= NEAR_M, gap, area)
    fitter.link_neighbours()
    fitter.run()
    if fitter.total() > budget:
        need = fitter.total()
        near = sum(len(g.members) for gid, g in fitter.groups.items() if fitter.required[gid])
        raise FenceFitError(
            f"{where}: the fence cannot fit {max_items} items: the {near} obstacles within {NEAR_M:g} m of the route "
            f"need {need} items even merged and simplified, and the area {len(inclusion)}; use a larger "
            "--max-fence-items if the vehicle stores more, or --fence none")
    shapes = [p for g in fitter.groups.values() for p in (g.parts if g.kind == "parts" else (g,))]
    simplified: set[int] = set()
    for s in shapes:
        raw_outline = s.kind == "polygon" and len(s.members) == 1 and not isinstance(scenario.obstacles[s.members[0]],
                                                                           CircleObstacle) \
            and len(s.ring) == len(scenario.obstacles[s.members[0]].points)
        exact_circle = s.kind == "circle" and len(s.members) == 1 and isinstance(scenario.obstacles[s.members[0]],
                                                                               CircleObstacle) \
            and s.radius == scenario.obstacles[s.members[0]].radius
        if not (raw_outline or exact_circle):
            simplified.update(s.members)
    # polygons first, then circles: the order a .plan file stores them (see mission.build_fence)
    shapes.sort(key=lambda s: (s.kind != "polygon", min(s.members)))
    return FittedFence(inclusion, shapes, sorted(fitter.left_out), len(simplified), margin, auto, limited_by)


def _obstacle_gaps(scenario: Scenario, route, raw: list[shapely.Geometry]) -> np.ndarray:
    """Each raw obstacle's distance from the route (inf without a route; a circle's exact)."""
    if route.is_empty or not raw:
        return np.full(len(raw), math.inf)
    gaps = np.asarray(shapely.distance(route, np.asarray(raw, dtype=object)), float)
    for i, ob in enumerate(scenario.obstacles):
        if isinstance(ob, CircleObstacle):
            gaps[i] = float(route.distance(Point(ob.center))) - ob.radius  # exact, not the 128-gon's
    return gaps


def auto_margin(scenario: Scenario, route, gaps: np.ndarray | None = None) -> tuple[float, str | None]:
    """The largest fence margin, up to DEFAULT_MARGIN_M and in whole centimetres, that every
    obstacle and the area's edge leave from the route (every fence shape can then still contain
    its raw obstacle), and what limits it below DEFAULT_MARGIN_M (an obstacle's source, or
    "the area's edge"; None when nothing does). A route that touches an obstacle gives 0, and
    fit_fence refuses it."""
    if route.is_empty:
        return DEFAULT_MARGIN_M, None
    if gaps is None:
        raw = [Point(ob.center).buffer(ob.radius, quad_segs=32) if isinstance(ob, CircleObstacle)
               else Polygon(ob.points) for ob in scenario.obstacles]
        gaps = _obstacle_gaps(scenario, route, raw)
    edge = float(route.distance(Polygon(_ccw(scenario.area)).exterior))
    nearest = int(np.argmin(gaps)) if len(gaps) else -1
    room, what = (edge, "the area's edge") if nearest < 0 or edge <= gaps[nearest] else \
        (float(gaps[nearest]), scenario.obstacles[nearest].source)
    margin = max(0.0, min(DEFAULT_MARGIN_M, math.floor(room * 100 + 1e-6) / 100))
    return margin, (what if margin < DEFAULT_MARGIN_M else None)


def _touching_groups(raw: list[shapely.Geometry]) -> list[tuple[int, ...]]:
    """Obstacles that overlap or touch, as groups (connected components): a fence shape holds
    a whole group, or none of it."""
    if not raw:
        return []
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    a, b = shapely.STRtree(raw).query(raw, predicate="intersects")
    n = len(raw)
    _, label = connected_components(coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n)), directed=False)
    groups: dict[int, list[int]] = {}
    for i, g in enumerate(label):
        groups.setdefault(int(g), []).append(i)
    return [tuple(m) for m in groups.values()]


def _initial_shape(scenario: Scenario, members: tuple[int, ...]) -> FenceShape2D:
    """Each obstacle as drawn (a circle as a circle); touching ones as parts of one group."""
    shapes = []
    for i in members:
        ob = scenario.obstacles[i]
        if isinstance(ob, CircleObstacle):
            shapes.append(FenceShape2D("circle", (i,), center=tuple(map(float, ob.center)), radius=float(ob.radius)))
        else:
            shapes.append(FenceShape2D("polygon", (i,), ring=_ccw(ob.points)))
    return shapes[0] if len(shapes) == 1 else FenceShape2D("parts", members, parts=tuple(shapes))


def _outline(rings: list[np.ndarray], members: tuple[int, ...]) -> FenceShape2D | None:
    """The outline of the union of touching polygons (holes filled; collinear vertices dropped)."""
    union = shapely.union_all([Polygon(r) for r in rings])
    if union.geom_type != "Polygon":  # they touch only at points: their hull holds them all
        return FenceShape2D("polygon", members, ring=_hull(shapely.get_coordinates(union)))
    outline = shapely.simplify(Polygon(union.exterior.coords), 0.0)
    return FenceShape2D("polygon", members, ring=_ccw(np.asarray(outline.exterior.coords)))


def _fit_area(scenario: Scenario, route, margin: float, max_vertices: int, where: str) -> np.ndarray:
    """The inclusion ring: the area, with convex corners cut (it only shrinks) while it has more
    vertices than a polygon may have. The route must keep ``margin`` inside it."""
    from mavplan.humanize import metres

    ring = _ccw(scenario.area)
    if not route.is_empty:
        gap = float(route.distance(Polygon(ring).exterior))
        if gap < margin - 1e-7 or not Polygon(ring).covers(route):
            raise FenceFitError(f"{where}: the planned route comes {metres(gap)} from the area's edge, so the "
                                f"inclusion fence cannot keep the fence margin of {metres(margin)}; use "
                                f"--fence-margin {max(math.floor(gap * 100) / 100, 0):g} or less, or --fence none")
    while len(ring) > max_vertices:
        prv, nxt = np.roll(ring, 1, 0), np.roll(ring, -1, 0)
        cut = _cross(prv, ring, nxt)  # > 0: a convex corner; cutting it removes that triangle
        best = None
        for i in np.argsort(np.where(cut > 0, cut, np.inf)):
            if cut[i] <= 0:
                break
            new = np.delete(ring, i, axis=0)
            poly = Polygon(new)
            if poly.is_valid and (route.is_empty or (float(route.distance(poly.exterior)) >= margin - 1e-7
                                                     and poly.covers(route))):
                best = new
                break
        if best is None:
            raise FenceFitError(f"{where}: the area has {len(scenario.area)} vertices, more than the {max_vertices} "
                                "a fence polygon may have, and cannot be simplified without coming within "
                                f"{metres(margin)} of the route; use --fence none")
        ring = best
    return ring


__all__ = ["fit_fence", "auto_margin", "route_geometry", "FittedFence", "FenceShape2D", "FenceFitError",
           "DEFAULT_MARGIN_M", "AUTO_MARGIN", "NEAR_M"]
