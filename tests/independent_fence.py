"""An independent check of a geofence as written to a .plan file.

Nothing here uses mavplan's fence, mission or format code: the .plan is read with ``json``,
its latitudes and longitudes are turned into local metres with the tests' own pyproj
transformer (tests/independent_frame.py), and the raw obstacles come from the scenario file as parsed by mavplan.scenario.model (the
same starting point as tests/independent.py). The route is what the .plan flies: its
waypoints in order and, when it ends with RTL, the straight line back to home.

``fence_problems`` lists every broken rule, in words:

* the fence has at most ``max_items`` items (polygon vertices plus circles);
* every exclusion shape contains at least one raw obstacle, and every raw obstacle that a
  shape touches lies wholly inside one shape (shapes contain their obstacles, whole);
* every raw obstacle within ``near`` metres of the route is fenced;
* no fence edge (exclusion or inclusion) comes within ``margin`` of the route, and the route
  stays inside the inclusion polygon.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon

from independent_frame import independent_to_local
from mavplan.scenario.model import CircleObstacle, Scenario

TOL = 1e-6  # m: the local <-> lat/lon round trip
CMD_WAYPOINT, CMD_TAKEOFF, CMD_RTL, CMD_LAND = 16, 22, 20, 21


@dataclass
class PlanFence:
    inclusions: list[Polygon]
    polygons: list[Polygon]
    circles: list[tuple[np.ndarray, float]]
    route: LineString
    items: int


def _to_local(scenario: Scenario):
    def convert(latlon) -> np.ndarray:
        a = np.asarray(latlon, float).reshape(-1, 2)
        return independent_to_local(scenario.origin, a[:, 0], a[:, 1])
    return convert


def read_plan_fence(plan_path: Path, scenario: Scenario) -> PlanFence:
    doc = json.loads(Path(plan_path).read_text())
    local = _to_local(scenario)
    fence = doc["geoFence"]
    inclusions, polygons, circles, items = [], [], [], 0
    for p in fence["polygons"]:
        ring = local(p["polygon"])
        items += len(ring)
        (inclusions if p["inclusion"] else polygons).append(Polygon(ring))
    for c in fence["circles"]:
        assert not c["inclusion"], "an inclusion circle: not expected from mavplan"
        circles.append((local(c["circle"]["center"])[0], float(c["circle"]["radius"])))
        items += 1
    mission = doc["mission"]
    home = local([mission["plannedHomePosition"][:2]])[0]
    pts = [local([it["params"][4:6]])[0] for it in mission["items"] if it["command"] in (CMD_WAYPOINT, CMD_TAKEOFF)]
    if mission["items"] and mission["items"][-1]["command"] == CMD_RTL:
        pts.append(home)
    return PlanFence(inclusions, polygons, circles, LineString(pts), items)


def _raw_shapes(scenario: Scenario) -> list[shapely.Geometry]:
    out = []
    for ob in scenario.obstacles:
        if isinstance(ob, CircleObstacle):
            out.append(Point(ob.center).buffer(ob.radius, quad_segs=64))  # inscribed: inside the true circle
        else:
            out.append(Polygon(ob.points))
    return out


def _contains(shape, ob) -> bool:
    """Whether a fence shape (Polygon, or (centre, radius)) contains a raw obstacle whole."""
    if isinstance(ob, CircleObstacle):
        c, r = np.asarray(ob.center, float), ob.radius
        if isinstance(shape, tuple):
            return float(np.linalg.norm(c - shape[0])) + r <= shape[1] + TOL
        return shape.covers(Point(c)) and float(shape.exterior.distance(Point(c))) >= r - TOL
    raw = Polygon(ob.points)
    if isinstance(shape, tuple):
        return float(np.linalg.norm(np.asarray(ob.points) - shape[0], axis=1).max()) <= shape[1] + TOL
    return shape.buffer(TOL).covers(raw)


def _touches(shape, geom) -> bool:
    if isinstance(shape, tuple):
        return float(Point(shape[0]).distance(geom)) < shape[1] - TOL
    return shape.buffer(-TOL).intersects(geom)


def fence_problems(plan_path: Path, scenario: Scenario, max_items: int, margin: float = 2.0,
                   near: float = 50.0) -> list[str]:
    f = read_plan_fence(plan_path, scenario)
    out = []
    if f.items > max_items:
        out.append(f"{f.items} fence items, more than {max_items}")
    if len(f.inclusions) != 1:
        out.append(f"{len(f.inclusions)} inclusion polygons, expected one (the area)")
    shapes = [*f.polygons, *f.circles]
    raws = _raw_shapes(scenario)
    for k, shape in enumerate(shapes):
        touched = [i for i, g in enumerate(raws) if _touches(shape, g)]
        if not touched:
            out.append(f"fence shape {k} contains no obstacle")
        for i in touched:
            if not any(_contains(s, scenario.obstacles[i]) for s in shapes):
                out.append(f"{scenario.obstacles[i].source} is cut by fence shape {k} and not inside any shape")
    for i, (ob, g) in enumerate(zip(scenario.obstacles, raws)):
        d = float(f.route.distance(g))
        if d <= near and not any(_contains(s, ob) for s in shapes):
            out.append(f"{ob.source} is {d:.1f} m from the route and not fenced")
    for k, poly in enumerate(f.polygons):
        d = float(f.route.distance(poly))
        if d < margin - TOL:
            out.append(f"exclusion polygon {k} comes {d:.4f} m from the route (margin {margin:g} m)")
    for k, (c, r) in enumerate(f.circles):
        d = float(f.route.distance(Point(c))) - r
        if d < margin - TOL:
            out.append(f"exclusion circle {k} comes {d:.4f} m from the route (margin {margin:g} m)")
    for poly in f.inclusions:
        if not poly.buffer(TOL).covers(f.route):
            out.append("the route leaves the inclusion polygon")
        d = float(f.route.distance(poly.exterior))
        if d < margin - TOL:
            out.append(f"the inclusion polygon's edge comes {d:.4f} m from the route (margin {margin:g} m)")
    return out


def fence_clearance(plan_path: Path, scenario: Scenario) -> float:
    """The smallest distance from the route to any fence edge (exclusion shapes and inclusion)."""
    f = read_plan_fence(plan_path, scenario)
    d = [float(f.route.distance(p)) for p in f.polygons]
    d += [float(f.route.distance(Point(c))) - r for c, r in f.circles]
    d += [float(f.route.distance(p.exterior)) for p in f.inclusions]
    return min(d) if d else math.inf


def fenced_obstacles_within(plan_path: Path, scenario: Scenario, distance: float) -> tuple[int, int]:
    """(fenced, total) obstacles within ``distance`` of the route: for reports."""
    f = read_plan_fence(plan_path, scenario)
    shapes = [*f.polygons, *f.circles]
    near = [i for i, g in enumerate(_raw_shapes(scenario)) if float(f.route.distance(g)) <= distance]
    fenced = sum(any(_contains(s, scenario.obstacles[i]) for s in shapes) for i in near)
    return fenced, len(near)


__all__ = ["fence_problems", "read_plan_fence", "fenced_obstacles_within", "fence_clearance"]
