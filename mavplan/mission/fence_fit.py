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

import math
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import Point, Polygon

from mavplan.errors import MavplanError
from mavplan.mission.fence_fitter import NEAR_M, Fitter
from mavplan.mission.fence_geometry import FenceShape2D, ccw, turn_cross
from mavplan.scenario.model import CircleObstacle, Scenario

DEFAULT_MARGIN_M = 2.0  # ArduPilot's FENCE_MARGIN default: AC_FENCE_MARGIN_DEFAULT 2.0f (libraries/AC_Fence/AC_Fence.h)
AUTO_MARGIN = "auto"  # the largest margin up to DEFAULT_MARGIN_M that the route leaves (see auto_margin)
TOL = 1e-9  # m


class FenceFitError(MavplanError):
    """The fence cannot both fit the autopilot and keep off the route: exit code 2."""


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
    fitter = Fitter(scenario, route, margin, budget, max_vertices, raw)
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
            shape = fitter.asoutline_of(shape)[0] if fitter.asoutline_of(shape) else shape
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
    edge = float(route.distance(Polygon(ccw(scenario.area)).exterior))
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
            shapes.append(FenceShape2D("polygon", (i,), ring=ccw(ob.points)))
    return shapes[0] if len(shapes) == 1 else FenceShape2D("parts", members, parts=tuple(shapes))


def _fit_area(scenario: Scenario, route, margin: float, max_vertices: int, where: str) -> np.ndarray:
    """The inclusion ring: the area, with convex corners cut (it only shrinks) while it has more
    vertices than a polygon may have. The route must keep ``margin`` inside it."""
    from mavplan.humanize import metres

    ring = ccw(scenario.area)
    if not route.is_empty:
        gap = float(route.distance(Polygon(ring).exterior))
        if gap < margin - 1e-7 or not Polygon(ring).covers(route):
            raise FenceFitError(f"{where}: the planned route comes {metres(gap)} from the area's edge, so the "
                                f"inclusion fence cannot keep the fence margin of {metres(margin)}; use "
                                f"--fence-margin {max(math.floor(gap * 100) / 100, 0):g} or less, or --fence none")
    while len(ring) > max_vertices:
        prv, nxt = np.roll(ring, 1, 0), np.roll(ring, -1, 0)
        cut = turn_cross(prv, ring, nxt)  # > 0: a convex corner; cutting it removes that triangle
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


__all__ = ["fit_fence", "auto_margin", "FittedFence", "FenceFitError", "DEFAULT_MARGIN_M", "AUTO_MARGIN"]
