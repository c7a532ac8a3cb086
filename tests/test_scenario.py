"""Scenario schema: the good files load, and every bad case is one clear ScenarioError.

Each bad case is written to ``tmp_path`` as a small file (plus any GeoJSON it names) and is
checked twice: through the library (the error names the right file and field) and through
``mavplan check FILE`` (one line on stderr, exit code 2, no traceback).
"""

from __future__ import annotations

import copy
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from pyproj import Geod

from mavplan.cli import main
from mavplan.commands.common import load_world
from mavplan.errors import ScenarioError
from mavplan.frame import GeoPoint, LocalFrame
from mavplan.scenario.files import load_scenario
from mavplan.scenario.model import CircleObstacle, PolygonObstacle

ORIGIN = {"lat": -35.3632, "lon": 149.1652, "alt": 584.0}
FRAME = LocalFrame(GeoPoint(ORIGIN["lat"], ORIGIN["lon"], ORIGIN["alt"]))

BASE = {
    "name": "unit",
    "origin": ORIGIN,
    "area": [[0, 0], [100, 0], [100, 100], [0, 100]],
    "vehicle": {"wingspan": 2.0},
    "obstacles": [
        {"circle": {"center": [30, 40], "radius": 10}},
        {"polygon": [[60, 60], [80, 60], [80, 80], [60, 80]]},
    ],
    "queries": [{"start": [10, 90], "goal": [90, 10]}],
}

DELETE = object()


def geo(x: float, y: float) -> dict:
    """The {lat, lon} mapping of a local point."""
    lat, lon = FRAME.to_geodetic(np.array([x, y], float))
    return {"lat": float(lat), "lon": float(lon)}


def lonlat(x: float, y: float) -> list[float]:
    """A GeoJSON position (lon, lat order) of a local point."""
    g = geo(x, y)
    return [g["lon"], g["lat"]]


def ring(*xy: tuple[float, float]) -> list[list[float]]:
    """A closed GeoJSON linear ring from local points."""
    pts = [lonlat(x, y) for x, y in xy]
    return pts + [pts[0]]


def feature(geometry: dict, **props) -> dict:
    return {"type": "Feature", "properties": props, "geometry": geometry}


def collection(*features: dict) -> dict:
    return {"type": "FeatureCollection", "features": list(features)}


GOOD_GEOJSON = collection(
    feature({"type": "Polygon", "coordinates": [ring((40, 10), (50, 10), (50, 20), (40, 20))]}),
    feature({"type": "Point", "coordinates": lonlat(20, 70)}, radius_m=5),
)


def setp(doc: dict, path: tuple, value) -> dict:
    """A deep copy of doc with the item at path replaced (or deleted)."""
    out = copy.deepcopy(doc)
    node = out
    for key in path[:-1]:
        node = node[key]
    if value is DELETE:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return out


def with_geojson(doc: dict | None = None, name: str = "b.geojson") -> dict:
    doc = copy.deepcopy(BASE if doc is None else doc)
    doc["obstacles"] = doc["obstacles"] + [{"geojson": name}]
    return doc


def dump_yaml(doc) -> str:
    return yaml.safe_dump(doc, sort_keys=False, default_flow_style=None)


def write_case(tmp_path: Path, files: dict[str, object]) -> Path:
    """Write every file of a case; the first one is the scenario. Strings and bytes go
    verbatim, dicts as YAML (.yaml) or JSON (.json/.geojson)."""
    first = None
    for name, content in files.items():
        path = tmp_path / name
        if isinstance(content, bytes):
            path.write_bytes(content)
        elif isinstance(content, str):
            path.write_text(content, encoding="utf-8")
        elif name.endswith((".json", ".geojson")):
            path.write_text(json.dumps(content), encoding="utf-8")
        else:
            path.write_text(dump_yaml(content), encoding="utf-8")
        first = first or path
    assert first is not None
    return first


# --------------------------------------------------------------------------- good files


def test_builtin_default_scenario_loads():
    scenario, world = load_world(None)
    assert scenario.name == "paper"
    assert scenario.file == "<builtin>/paper.yaml"
    assert len(scenario.obstacles) == 3
    assert sum(isinstance(o, CircleObstacle) for o in scenario.obstacles) == 1
    assert len(scenario.queries) == 5
    assert scenario.vehicle.wingspan == 2.0
    assert scenario.area_polygon.area == pytest.approx(10_000.0)
    assert scenario.planners["prm"]["nodes"] == 1500
    assert 0.5 < world.free_fraction < 0.95


def test_base_scenario_loads_with_defaults(tmp_path):
    path = write_case(tmp_path, {"s.yaml": BASE})
    scenario, _ = load_world(str(path))
    assert scenario.vehicle.altitude == 20.0
    assert scenario.vehicle.speed == 5.0
    assert scenario.vehicle.autopilot == "ardupilot"
    assert scenario.planners == {}
    assert scenario.rally == ()
    assert scenario.obstacles[0] == CircleObstacle((30.0, 40.0), 10.0, "obstacles[0].circle")


def test_optional_sections_may_be_absent_or_empty(tmp_path):
    doc = setp(BASE, ("obstacles",), DELETE)
    scenario, world = load_world(str(write_case(tmp_path, {"a.yaml": doc})))
    assert scenario.obstacles == ()
    assert world.segments_free(np.array([[10, 90]]), np.array([[90, 10]]))[0]
    doc = {**BASE, "obstacles": [], "planners": None, "rally": [[50, 50], geo(20, 20)],
           "vehicle": {"wingspan": 1.5, "altitude": 35, "speed": 12, "autopilot": "px4"}}
    scenario, _ = load_world(str(write_case(tmp_path, {"b.yaml": doc})))
    assert scenario.vehicle.autopilot == "px4" and scenario.vehicle.altitude == 35.0
    assert scenario.rally[0] == (50.0, 50.0)
    assert scenario.rally[1] == pytest.approx((20.0, 20.0), abs=1e-6)


def test_closed_ring_is_accepted_and_stored_open(tmp_path):
    doc = setp(BASE, ("obstacles", 1, "polygon"), [[60, 60], [80, 60], [80, 80], [60, 80], [60, 60]])
    scenario = load_scenario(write_case(tmp_path, {"s.yaml": doc}))
    assert scenario.obstacles[1].points.shape == (4, 2)


def test_json_and_yaml_give_the_same_geometry(tmp_path):
    doc = with_geojson({**BASE, "rally": [[5, 5], geo(95, 95)], "planners": {"prm": {"nodes": 10}}})
    doc["queries"].append({"start": geo(15, 15), "goal": [85, 85]})
    (tmp_path / "b.geojson").write_text(json.dumps(GOOD_GEOJSON))
    (tmp_path / "s.yaml").write_text(dump_yaml(doc))
    (tmp_path / "s.json").write_text(json.dumps(doc, indent=1))
    a = load_scenario(tmp_path / "s.yaml")
    b = load_scenario(tmp_path / "s.json")
    assert a.name == b.name and a.origin == b.origin and a.vehicle == b.vehicle
    np.testing.assert_array_equal(a.area, b.area)
    assert a.queries == b.queries and a.rally == b.rally and a.planners == b.planners
    assert len(a.obstacles) == len(b.obstacles) == 4
    for oa, ob in zip(a.obstacles, b.obstacles):
        assert type(oa) is type(ob)
        if isinstance(oa, CircleObstacle):
            assert (oa.center, oa.radius) == (ob.center, ob.radius)
        else:
            np.testing.assert_array_equal(oa.points, ob.points)


def test_geodetic_points_convert_to_local_metres(tmp_path):
    """{lat, lon} points land where an independent geodesic computation says they should:
    in the azimuthal equidistant frame, distance and azimuth from the origin are geodesic."""
    geod = Geod(ellps="WGS84")
    local = [(0.0, 0.0), (300.0, 0.0), (300.0, 250.0), (-40.0, 260.0)]
    pts = []
    for x, y in local:  # forward geodesic from the origin: independent of mavplan.frame
        az = math.degrees(math.atan2(x, y))
        lon, lat, _ = geod.fwd(ORIGIN["lon"], ORIGIN["lat"], az, math.hypot(x, y))
        pts.append({"lat": lat, "lon": lon})
    doc = {**BASE, "area": pts, "obstacles": [{"circle": {"center": pts[2], "radius": 1}}],
           "queries": [{"start": [100, 50], "goal": [200, 100]}], "rally": [pts[1]]}
    scenario = load_scenario(write_case(tmp_path, {"g.yaml": doc}))
    np.testing.assert_allclose(scenario.area, np.array(local), atol=1e-4)
    assert scenario.obstacles[0].center == pytest.approx(local[2], abs=1e-4)
    assert scenario.rally[0] == pytest.approx(local[1], abs=1e-4)
    # and a point given by its geodesic distance/azimuth from the origin has that local length
    for (x, y), p in zip(local, pts):
        az, _, dist = geod.inv(ORIGIN["lon"], ORIGIN["lat"], p["lon"], p["lat"])
        assert math.hypot(x, y) == pytest.approx(dist, abs=1e-4)


def test_geojson_obstacles(tmp_path):
    hole = [[46, 16], [48, 16], [48, 18], [46, 18]]
    gj = collection(
        feature({"type": "Polygon", "coordinates": [ring((40, 10), (50, 10), (50, 20), (40, 20)),
                                                     ring(*hole)]}),
        feature({"type": "MultiPolygon", "coordinates": [[ring((70, 20), (75, 20), (75, 25))],
                                                         [ring((80, 30), (85, 30), (85, 35), (80, 35))]]}),
        feature({"type": "Point", "coordinates": lonlat(20, 70)}, radius_m=5, name="mast"),
    )
    doc = with_geojson({**BASE, "obstacles": []})
    scenario, world = load_world(str(write_case(tmp_path, {"s.yaml": doc, "b.geojson": gj})))
    kinds = [type(o) for o in scenario.obstacles]
    assert kinds == [PolygonObstacle, PolygonObstacle, PolygonObstacle, CircleObstacle]
    # lon/lat order: the building east of the origin is at x 40..50, y 10..20
    np.testing.assert_allclose(scenario.obstacles[0].points, [[40, 10], [50, 10], [50, 20], [40, 20]], atol=1e-6)
    # the hole is ignored: its centre counts as solid
    assert not world.points_free(np.array([[47.0, 17.0]]))[0]
    assert scenario.obstacles[1].points.shape == (3, 2)
    c = scenario.obstacles[3]
    assert c.radius == 5 and c.center == pytest.approx((20, 70), abs=1e-6)
    assert "b.geojson" in c.source


def test_circle_just_reaching_into_the_area_is_not_outside(tmp_path):
    """A circle that overlaps the area by a few millimetres between the vertices of an inscribed
    polygon still overlaps it."""
    slope = math.tan(math.pi / 64)  # top edge normal half-way between two 64-gon vertex directions
    top = [[100, 90 + 100 * slope], [0, 90]]
    area = [[0, 0], [100, 0], *top]
    normal = np.array([-slope, 1.0]) / math.hypot(slope, 1.0)
    centre = np.array([50.0, 90 + 50 * slope]) + normal * (10 - 0.005)
    doc = {**BASE, "area": area, "obstacles": [{"circle": {"center": centre.tolist(), "radius": 10}}],
           "queries": [{"start": [10, 10], "goal": [90, 10]}]}
    scenario = load_scenario(write_case(tmp_path, {"s.yaml": doc}))
    assert len(scenario.obstacles) == 1


# --------------------------------------------------------------------------- bad files

GJ = "b.geojson"  # the GeoJSON file name of the GeoJSON cases


def gj_case(gj, scenario=None):
    return {"s.yaml": with_geojson(scenario), GJ: gj}


def gj_geom(geometry: dict, **props):
    return gj_case(collection(feature(geometry, **props)))


BOWTIE = [[10, 10], [20, 20], [20, 10], [10, 20]]
FLEET_BASE = {**BASE, "queries": BASE["queries"] + [{"start": [90, 90], "goal": [10, 10]}],
              "fleet": [{"name": "alpha", "queries": [0], "sysid": 7}]}


def fleet_with(member: dict) -> dict:
    """FLEET_BASE with a second member."""
    return {**FLEET_BASE, "fleet": FLEET_BASE["fleet"] + [member]}
NAN, INF = float("nan"), float("inf")

# (id, files (first is the scenario), file the error must name, field it must name, words of the problem)
BAD_CASES = [
    # missing keys
    ("missing-origin", {"s.yaml": setp(BASE, ("origin",), DELETE)}, "s.yaml", "origin", "missing"),
    ("missing-area", {"s.yaml": setp(BASE, ("area",), DELETE)}, "s.yaml", "area", "missing"),
    ("missing-vehicle", {"s.yaml": setp(BASE, ("vehicle",), DELETE)}, "s.yaml", "vehicle", "missing"),
    ("missing-queries", {"s.yaml": setp(BASE, ("queries",), DELETE)}, "s.yaml", "queries", "missing"),
    ("missing-wingspan", {"s.yaml": setp(BASE, ("vehicle", "wingspan"), DELETE)}, "s.yaml",
     "vehicle.wingspan", "missing"),
    ("missing-origin-lat", {"s.yaml": setp(BASE, ("origin", "lat"), DELETE)}, "s.yaml", "origin.lat", "missing"),
    ("missing-radius", {"s.yaml": setp(BASE, ("obstacles", 0, "circle", "radius"), DELETE)}, "s.yaml",
     "obstacles[0].circle.radius", "missing"),
    ("missing-center", {"s.yaml": setp(BASE, ("obstacles", 0, "circle", "center"), DELETE)}, "s.yaml",
     "obstacles[0].circle.center", "missing"),
    ("missing-goal", {"s.yaml": setp(BASE, ("queries", 0, "goal"), DELETE)}, "s.yaml", "queries[0].goal",
     "missing"),
    ("missing-obstacle-kind", {"s.yaml": setp(BASE, ("obstacles", 0), {"name": "x"})}, "s.yaml",
     "obstacles[0]", "exactly one"),
    # unknown keys
    ("unknown-top", {"s.yaml": {**BASE, "colour": "red"}}, "s.yaml", "colour", "unknown key"),
    ("unknown-vehicle", {"s.yaml": setp(BASE, ("vehicle", "mass"), 3)}, "s.yaml", "vehicle.mass", "unknown key"),
    ("unknown-origin", {"s.yaml": setp(BASE, ("origin", "height"), 3)}, "s.yaml", "origin.height", "unknown key"),
    ("unknown-circle", {"s.yaml": setp(BASE, ("obstacles", 0, "circle", "diameter"), 3)}, "s.yaml",
     "obstacles[0].circle.diameter", "unknown key"),
    ("unknown-obstacle", {"s.yaml": setp(BASE, ("obstacles", 1, "height"), 3)}, "s.yaml",
     "obstacles[1].height", "unknown key"),
    ("unknown-query", {"s.yaml": setp(BASE, ("queries", 0, "via"), [5, 5])}, "s.yaml", "queries[0].via",
     "unknown key"),
    ("unknown-geo", {"s.yaml": setp(BASE, ("queries", 0, "start"), {**geo(10, 90), "elevation": 3})}, "s.yaml",
     "queries[0].start.elevation", "unknown key"),
    ("two-kinds", {"s.yaml": setp(BASE, ("obstacles", 0, "polygon"), BOWTIE)}, "s.yaml", "obstacles[0]",
     "exactly one"),
    # wrong types
    ("origin-list", {"s.yaml": setp(BASE, ("origin",), [1, 2])}, "s.yaml", "origin", "mapping"),
    ("area-string", {"s.yaml": setp(BASE, ("area",), "square")}, "s.yaml", "area", "list"),
    ("area-point-string", {"s.yaml": setp(BASE, ("area", 1), "corner")}, "s.yaml", "area[1]", "point"),
    ("area-coord-string", {"s.yaml": setp(BASE, ("area", 1, 0), "100")}, "s.yaml", "area[1][0]", "number"),
    ("wingspan-string", {"s.yaml": setp(BASE, ("vehicle", "wingspan"), "2 m")}, "s.yaml", "vehicle.wingspan",
     "number"),
    ("speed-bool", {"s.yaml": setp(BASE, ("vehicle", "speed"), True)}, "s.yaml", "vehicle.speed", "number"),
    ("altitude-null", {"s.yaml": setp(BASE, ("vehicle", "altitude"), None)}, "s.yaml", "vehicle.altitude",
     "number"),
    ("autopilot-unknown", {"s.yaml": setp(BASE, ("vehicle", "autopilot"), "betaflight")}, "s.yaml",
     "vehicle.autopilot", "ardupilot"),
    ("vehicle-number", {"s.yaml": setp(BASE, ("vehicle",), 2.0)}, "s.yaml", "vehicle", "mapping"),
    ("queries-mapping", {"s.yaml": setp(BASE, ("queries",), {"start": [1, 1], "goal": [2, 2]})}, "s.yaml",
     "queries", "list"),
    ("queries-empty", {"s.yaml": setp(BASE, ("queries",), [])}, "s.yaml", "queries", "non-empty"),
    ("query-string", {"s.yaml": setp(BASE, ("queries", 0), "a to b")}, "s.yaml", "queries[0]", "mapping"),
    ("point-3d", {"s.yaml": setp(BASE, ("queries", 0, "start"), [10, 90, 5])}, "s.yaml", "queries[0].start",
     "point"),
    ("obstacles-mapping", {"s.yaml": setp(BASE, ("obstacles",), {"circle": {}})}, "s.yaml", "obstacles", "list"),
    ("obstacle-null", {"s.yaml": setp(BASE, ("obstacles", 0), None)}, "s.yaml", "obstacles[0]", "mapping"),
    ("circle-list", {"s.yaml": setp(BASE, ("obstacles", 0, "circle"), [30, 40, 10])}, "s.yaml",
     "obstacles[0].circle", "mapping"),
    ("radius-string", {"s.yaml": setp(BASE, ("obstacles", 0, "circle", "radius"), "ten")}, "s.yaml",
     "obstacles[0].circle.radius", "number"),
    ("planners-list", {"s.yaml": {**BASE, "planners": ["prm"]}}, "s.yaml", "planners", "mapping"),
    ("planner-params-list", {"s.yaml": {**BASE, "planners": {"prm": [1500]}}}, "s.yaml", "planners.prm",
     "mapping"),
    ("name-number", {"s.yaml": {**BASE, "name": 7}}, "s.yaml", "name", "string"),
    ("rally-mapping", {"s.yaml": {**BASE, "rally": {"a": [1, 2]}}}, "s.yaml", "rally", "list"),
    ("geojson-number", {"s.yaml": with_geojson(None, 5)}, "s.yaml", "obstacles[2].geojson", "path"),
    ("lat-string", {"s.yaml": setp(BASE, ("origin", "lat"), "35S")}, "s.yaml", "origin.lat", "number"),
    # NaN and infinity
    ("origin-nan", {"s.yaml": setp(BASE, ("origin", "lat"), NAN)}, "s.yaml", "origin.lat", "finite"),
    ("origin-alt-inf", {"s.yaml": setp(BASE, ("origin", "alt"), INF)}, "s.yaml", "origin.alt", "finite"),
    ("area-inf", {"s.yaml": setp(BASE, ("area", 1, 0), INF)}, "s.yaml", "area[1][0]", "finite"),
    ("radius-nan", {"s.yaml": setp(BASE, ("obstacles", 0, "circle", "radius"), NAN)}, "s.yaml",
     "obstacles[0].circle.radius", "finite"),
    ("wingspan-inf", {"s.yaml": setp(BASE, ("vehicle", "wingspan"), INF)}, "s.yaml", "vehicle.wingspan", "finite"),
    ("speed-nan", {"s.yaml": setp(BASE, ("vehicle", "speed"), NAN)}, "s.yaml", "vehicle.speed", "finite"),
    ("start-minus-inf", {"s.yaml": setp(BASE, ("queries", 0, "start", 1), -INF)}, "s.yaml",
     "queries[0].start[1]", "finite"),
    ("polygon-nan", {"s.yaml": setp(BASE, ("obstacles", 1, "polygon", 2, 1), NAN)}, "s.yaml",
     "obstacles[1].polygon[2][1]", "finite"),
    ("rally-nan", {"s.yaml": {**BASE, "rally": [[NAN, 1]]}}, "s.yaml", "rally[0][0]", "finite"),
    ("yaml-text-nan", {"s.yaml": dump_yaml(BASE).replace("radius: 10", "radius: .NaN")}, "s.yaml",
     "obstacles[0].circle.radius", "finite"),
    ("json-nan", {"s.json": json.dumps(setp(BASE, ("vehicle", "wingspan"), NAN))}, "s.json",
     "vehicle.wingspan", "finite"),
    ("json-infinity", {"s.json": json.dumps(setp(BASE, ("area", 2, 1), INF))}, "s.json", "area[2][1]", "finite"),
    ("geojson-nan", gj_geom({"type": "Point", "coordinates": [NAN, -35.36]}, radius_m=3), GJ,
     "features[0].geometry.coordinates[0]", "finite"),
    ("geojson-radius-inf", gj_geom({"type": "Point", "coordinates": lonlat(50, 50)}, radius_m=INF), GJ,
     "features[0].properties.radius_m", "finite"),
    # fewer than 3 points
    ("polygon-2-points", {"s.yaml": setp(BASE, ("obstacles", 1, "polygon"), [[60, 60], [80, 80]])}, "s.yaml",
     "obstacles[1].polygon", "at least 3"),
    ("polygon-closed-2-points", {"s.yaml": setp(BASE, ("obstacles", 1, "polygon"), [[60, 60], [80, 80], [60, 60]])},
     "s.yaml", "obstacles[1].polygon", "at least 3"),
    ("polygon-empty", {"s.yaml": setp(BASE, ("obstacles", 1, "polygon"), [])}, "s.yaml", "obstacles[1].polygon",
     "at least 3"),
    ("area-2-points", {"s.yaml": setp(BASE, ("area",), [[0, 0], [100, 100]])}, "s.yaml", "area", "at least 3"),
    ("geojson-2-points", gj_geom({"type": "Polygon", "coordinates": [[lonlat(40, 10), lonlat(50, 10),
                                                                       lonlat(40, 10)]]}), GJ,
     "features[0].geometry.coordinates[0]", "at least 3"),
    ("geojson-multi-2-points", gj_geom({"type": "MultiPolygon", "coordinates": [
        [ring((40, 10), (50, 10), (50, 20))], [[lonlat(60, 10), lonlat(70, 10)]]]}), GJ,
     "features[0].geometry.coordinates[1][0]", "at least 3"),
    # self-intersecting / degenerate
    ("polygon-bowtie", {"s.yaml": setp(BASE, ("obstacles", 1, "polygon"), BOWTIE)}, "s.yaml",
     "obstacles[1].polygon", "self-intersection"),
    ("polygon-collinear", {"s.yaml": setp(BASE, ("obstacles", 1, "polygon"), [[10, 10], [20, 20], [30, 30]])},
     "s.yaml", "obstacles[1].polygon", "all its points lie on one line"),
    ("area-bowtie", {"s.yaml": setp(BASE, ("area",), [[0, 0], [100, 100], [100, 0], [0, 100]])}, "s.yaml",
     "area", "self-intersection"),
    ("geojson-bowtie", gj_geom({"type": "Polygon", "coordinates": [ring(*BOWTIE)]}), GJ,
     "features[0].geometry.coordinates[0]", "self-intersection"),
    # non-positive sizes
    ("radius-zero", {"s.yaml": setp(BASE, ("obstacles", 0, "circle", "radius"), 0)}, "s.yaml",
     "obstacles[0].circle.radius", "positive"),
    ("radius-negative", {"s.yaml": setp(BASE, ("obstacles", 0, "circle", "radius"), -3.5)}, "s.yaml",
     "obstacles[0].circle.radius", "positive"),
    ("wingspan-zero", {"s.yaml": setp(BASE, ("vehicle", "wingspan"), 0)}, "s.yaml", "vehicle.wingspan", "positive"),
    ("wingspan-negative", {"s.yaml": setp(BASE, ("vehicle", "wingspan"), -2)}, "s.yaml", "vehicle.wingspan",
     "positive"),
    ("geojson-radius-zero", gj_geom({"type": "Point", "coordinates": lonlat(50, 50)}, radius_m=0), GJ,
     "features[0].properties.radius_m", "positive"),
    ("geojson-radius-negative", gj_geom({"type": "Point", "coordinates": lonlat(50, 50)}, radius_m=-4), GJ,
     "features[0].properties.radius_m", "positive"),
    # latitude / longitude out of range
    ("origin-lat-91", {"s.yaml": setp(BASE, ("origin", "lat"), 91)}, "s.yaml", "origin.lat", "between"),
    ("origin-lat-minus-90.5", {"s.yaml": setp(BASE, ("origin", "lat"), -90.5)}, "s.yaml", "origin.lat", "between"),
    ("origin-lon-181", {"s.yaml": setp(BASE, ("origin", "lon"), 181)}, "s.yaml", "origin.lon", "between"),
    ("origin-lon-minus-200", {"s.yaml": setp(BASE, ("origin", "lon"), -200)}, "s.yaml", "origin.lon", "between"),
    ("area-geo-lat", {"s.yaml": setp(BASE, ("area", 2), {"lat": 95.0, "lon": 149.0})}, "s.yaml", "area[2].lat",
     "between"),
    ("query-geo-lon", {"s.yaml": setp(BASE, ("queries", 0, "goal"), {"lat": -35.36, "lon": 189.0})}, "s.yaml",
     "queries[0].goal.lon", "between"),
    ("circle-geo-lat", {"s.yaml": setp(BASE, ("obstacles", 0, "circle", "center"), {"lat": -135, "lon": 149})},
     "s.yaml", "obstacles[0].circle.center.lat", "between"),
    ("rally-geo-lon", {"s.yaml": {**BASE, "rally": [{"lat": 0, "lon": -180.5}]}}, "s.yaml", "rally[0].lon",
     "between"),
    ("geojson-lon", gj_geom({"type": "Point", "coordinates": [190.0, -35.36]}, radius_m=3), GJ,
     "features[0].geometry.coordinates[0]", "longitude"),
    ("geojson-lat", gj_geom({"type": "Polygon", "coordinates": [[lonlat(40, 10), [149.1652, -91.0],
                                                                  lonlat(50, 20), lonlat(40, 10)]]}), GJ,
     "features[0].geometry.coordinates[0][1][1]", "latitude"),
    # obstacles wholly outside the area
    ("circle-outside", {"s.yaml": setp(BASE, ("obstacles", 0, "circle", "center"), [130, 40])}, "s.yaml",
     "obstacles[0].circle", "outside the area"),
    ("polygon-outside", {"s.yaml": setp(BASE, ("obstacles", 1, "polygon"),
                                        [[160, 60], [180, 60], [180, 80], [160, 80]])}, "s.yaml",
     "obstacles[1].polygon", "outside the area"),
    ("geojson-outside", gj_geom({"type": "Polygon", "coordinates": [ring((-50, 10), (-40, 10), (-40, 20))]}),
     "s.yaml", f"obstacles[2].geojson ({GJ}) features[0].geometry.coordinates", "outside the area"),
    ("geojson-circle-outside", gj_geom({"type": "Point", "coordinates": lonlat(50, 130)}, radius_m=20),
     "s.yaml", f"({GJ}) features[0].geometry.coordinates", "outside the area"),
    # starts and goals outside the area
    ("start-outside", {"s.yaml": setp(BASE, ("queries", 0, "start"), [150, 50])}, "s.yaml", "queries[0].start",
     "outside the area"),
    ("goal-outside", {"s.yaml": setp(BASE, ("queries", 0, "goal"), [-1, 50])}, "s.yaml", "queries[0].goal",
     "outside the area"),
    ("goal-geo-outside", {"s.yaml": setp(BASE, ("queries", 0, "goal"), geo(50, 400))}, "s.yaml", "queries[0].goal",
     "outside the area"),
    ("start-near-boundary", {"s.yaml": setp(BASE, ("queries", 0, "start"), [50, 1.0])}, "s.yaml",
     "queries[0].start", "closer than the wingspan"),
    # starts and goals inside an (inflated) obstacle
    ("start-in-circle", {"s.yaml": setp(BASE, ("queries", 0, "start"), [30, 40])}, "s.yaml", "queries[0].start",
     "inside obstacles[0].circle"),
    ("goal-in-grown-circle", {"s.yaml": setp(BASE, ("queries", 0, "goal"), [30, 51.5])}, "s.yaml",
     "queries[0].goal", "inside obstacles[0].circle grown"),
    ("start-in-grown-polygon", {"s.yaml": setp(BASE, ("queries", 0, "start"), [59, 70])}, "s.yaml",
     "queries[0].start", "inside obstacles[1].polygon grown"),
    ("goal-in-grown-polygon-corner", {"s.yaml": setp(BASE, ("queries", 0, "goal"), [81, 81])}, "s.yaml",
     "queries[0].goal", "inside obstacles[1].polygon"),
    ("start-in-geojson-building", gj_case(GOOD_GEOJSON, setp(BASE, ("queries", 0, "start"), [45, 21.5])),
     "s.yaml", "queries[0].start", f"({GJ}) features[0]"),
    ("goal-in-geojson-zone", gj_case(GOOD_GEOJSON, setp(BASE, ("queries", 0, "goal"), geo(20, 76))),
     "s.yaml", "queries[0].goal", f"({GJ}) features[1]"),
    # unreadable and malformed files
    ("scenario-not-found", {"other.yaml": "x: 1"}, "s.yaml", "", "not found"),
    ("scenario-directory", {"s.yaml/x": "1"}, "s.yaml", "", "directory"),
    ("scenario-not-utf8", {"s.yaml": b"name: \xff\xfe\x00\n"}, "s.yaml", "", "cannot read"),
    ("yaml-malformed", {"s.yaml": "origin: {lat: 1, lon: 2\narea: [[0, 0]\n"}, "s.yaml", "line", "malformed YAML"),
    ("yaml-bad-indent", {"s.yaml": "origin:\n  lat: 1\n lon: 2\n"}, "s.yaml", "line", "malformed YAML"),
    ("yaml-tab", {"s.yaml": "origin:\n\tlat: 1\n"}, "s.yaml", "line", "malformed YAML"),
    ("json-malformed", {"s.json": json.dumps(BASE)[:-5]}, "s.json", "line 1", "malformed JSON"),
    ("json-trailing-comma", {"s.json": '{"name": "x",}'}, "s.json", "line 1", "malformed JSON"),
    ("geojson-malformed", gj_case(json.dumps(GOOD_GEOJSON)[:40]), GJ, "line 1", "malformed JSON"),
    ("geojson-not-found", {"s.yaml": with_geojson(None, "missing.geojson")}, "s.yaml", "obstacles[2].geojson",
     "missing.geojson: file not found"),
    ("geojson-not-utf8", gj_case(b'{"type": "\xff"}'), GJ, "", "cannot read"),
    ("yaml-top-level-list", {"s.yaml": "- 1\n- 2\n"}, "s.yaml", "(top level)", "mapping"),
    ("yaml-top-level-scalar", {"s.yaml": "just words\n"}, "s.yaml", "(top level)", "mapping"),
    ("json-top-level-list", {"s.json": "[1, 2]"}, "s.json", "(top level)", "mapping"),
    ("geojson-not-object", gj_case([1, 2]), GJ, "type", "GeoJSON"),
    ("geojson-no-type", gj_case({"features": []}), GJ, "type", "GeoJSON"),
    ("geojson-wrong-type", gj_case({"type": "Topology"}), GJ, "type", "FeatureCollection"),
    ("geojson-features-not-list", gj_case({"type": "FeatureCollection", "features": {}}), GJ, "features", "list"),
    ("geojson-no-features", gj_case(collection()), GJ, "features", "no obstacle"),
    ("geojson-feature-not-feature", gj_case({"type": "FeatureCollection", "features": [5]}), GJ, "features[0]",
     "Feature"),
    ("geojson-no-geometry", gj_case(collection({"type": "Feature", "properties": {}, "geometry": None})), GJ,
     "features[0].geometry", "missing"),
    ("geojson-rings-not-list", gj_geom({"type": "Polygon", "coordinates": "square"}), GJ,
     "features[0].geometry.coordinates", "rings"),
    ("geojson-position-bad", gj_geom({"type": "Polygon", "coordinates": [[lonlat(40, 10), "x", lonlat(50, 20)]]}),
     GJ, "features[0].geometry.coordinates[0][1]", "position"),
    # empty files
    ("yaml-empty", {"s.yaml": ""}, "s.yaml", "", "empty"),
    ("yaml-whitespace", {"s.yaml": "  \n\n\t\n"}, "s.yaml", "", "empty"),
    ("yaml-only-comment", {"s.yaml": "# nothing here\n"}, "s.yaml", "", "empty"),
    ("yaml-null", {"s.yaml": "null\n"}, "s.yaml", "", "empty"),
    ("json-empty", {"s.json": ""}, "s.json", "", "empty"),
    ("geojson-empty", gj_case(""), GJ, "", "empty"),
    # unsupported GeoJSON geometry
    ("geojson-linestring", gj_geom({"type": "LineString", "coordinates": [lonlat(10, 10), lonlat(20, 20)]}), GJ,
     "features[0].geometry.type", "unsupported geometry"),
    ("geojson-multipoint", gj_geom({"type": "MultiPoint", "coordinates": [lonlat(10, 10)]}, radius_m=3), GJ,
     "features[0].geometry.type", "unsupported geometry"),
    ("geojson-collection", gj_geom({"type": "GeometryCollection", "geometries": []}), GJ,
     "features[0].geometry.type", "unsupported geometry"),
    ("geojson-point-no-radius", gj_geom({"type": "Point", "coordinates": lonlat(50, 50)}), GJ,
     "features[0].properties.radius_m", "radius_m"),
    ("geojson-radius-string", gj_geom({"type": "Point", "coordinates": lonlat(50, 50)}, radius_m="5 m"), GJ,
     "features[0].properties.radius_m", "number"),
    # fleets
    ("fleet-not-a-list", {"s.yaml": {**FLEET_BASE, "fleet": {"name": "a"}}}, "s.yaml", "fleet", "non-empty list"),
    ("fleet-no-name", {"s.yaml": fleet_with({"queries": [0]})}, "s.yaml", "fleet[1].name", "missing"),
    ("fleet-bad-name", {"s.yaml": fleet_with({"name": "a b", "queries": [1]})}, "s.yaml", "fleet[1].name",
     "letters, digits"),
    ("fleet-name-twice", {"s.yaml": fleet_with({"name": "alpha", "queries": [1]})}, "s.yaml", "fleet[1].name",
     "name of fleet[0] too"),
    ("fleet-query-twice", {"s.yaml": fleet_with({"name": "bravo", "queries": [0]})}, "s.yaml",
     "fleet[1].queries[0]", "flown by fleet[0] (alpha) already"),
    ("fleet-no-such-query", {"s.yaml": fleet_with({"name": "bravo", "queries": [2]})}, "s.yaml",
     "fleet[1].queries[0]", "there is no query 2"),
    ("fleet-query-not-int", {"s.yaml": fleet_with({"name": "bravo", "queries": [True]})}, "s.yaml",
     "fleet[1].queries[0]", "whole number"),
    ("fleet-unknown-key", {"s.yaml": fleet_with({"name": "bravo", "queries": [1], "colour": "red"})}, "s.yaml",
     "fleet[1].colour", "unknown key"),
    ("fleet-bad-wingspan", {"s.yaml": fleet_with({"name": "bravo", "queries": [1], "wingspan": -1})}, "s.yaml",
     "fleet[1].wingspan", "positive"),
    ("fleet-bad-autopilot", {"s.yaml": fleet_with({"name": "bravo", "queries": [1], "autopilot": "inav"})},
     "s.yaml", "fleet[1].autopilot", "expected one of"),
    ("fleet-plane", {"s.yaml": fleet_with({"name": "bravo", "queries": [1], "type": "plane"})}, "s.yaml",
     "fleet[1].type", "multicopters only"),
    ("fleet-sysid-range", {"s.yaml": fleet_with({"name": "bravo", "queries": [1], "sysid": 256})}, "s.yaml",
     "fleet[1].sysid", "between 1 and 255"),
    ("fleet-sysid-twice", {"s.yaml": fleet_with({"name": "bravo", "queries": [1], "sysid": 7})}, "s.yaml",
     "fleet[1].sysid", "system id 7 is fleet[0] (alpha)'s too"),
    ("separation-negative", {"s.yaml": {**fleet_with({"name": "bravo", "queries": [1]}),
                                        "separation": {"horizontal_m": 0}}}, "s.yaml", "separation.horizontal_m",
     "positive"),
    ("separation-unknown", {"s.yaml": {**fleet_with({"name": "bravo", "queries": [1]}),
                                       "separation": {"lateral_m": 3}}}, "s.yaml", "separation.lateral_m",
     "unknown key"),
    ("separation-without-fleet", {"s.yaml": {**BASE, "separation": {"horizontal_m": 5}}}, "s.yaml", "separation",
     "only a fleet"),
    ("fleet-wider-start", {"s.yaml": fleet_with({"name": "bravo", "queries": [1], "wingspan": 12})}, "s.yaml",
     "queries[1].start", "bravo flies it: fleet[1].wingspan"),
]


def _scenario_name(files: dict) -> str:
    """The scenario a case loads: s.yaml or s.json (which may not exist)."""
    return "s.json" if "s.json" in files else "s.yaml"


def _write_files(tmp_path: Path, files: dict) -> Path:
    for name in files:
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
    write_case(tmp_path, files)
    return tmp_path / _scenario_name(files)


@pytest.mark.parametrize("files, err_file, err_field, words",
                         [c[1:] for c in BAD_CASES], ids=[c[0] for c in BAD_CASES])
def test_bad_scenario_raises_scenario_error(tmp_path, files, err_file, err_field, words):
    path = _write_files(tmp_path, files)
    with pytest.raises(ScenarioError) as info:
        load_world(str(path))
    err = info.value
    assert Path(err.file).name == err_file
    if err_field:
        assert err_field in err.field, err
    else:
        assert err.field == "", err
    assert words.lower() in err.problem.lower(), err


@pytest.mark.parametrize("files, err_file, err_field, words",
                         [c[1:] for c in BAD_CASES], ids=[c[0] for c in BAD_CASES])
def test_bad_scenario_cli_one_line_exit_2(tmp_path, capsys, files, err_file, err_field, words):
    path = _write_files(tmp_path, files)
    code = main(["check", str(path)])
    out, err = capsys.readouterr()
    assert code == 2
    assert out == ""
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert err.startswith("mavplan: error: ")
    assert "Traceback" not in err
    assert err_file in err and err_field in err and words.lower() in err.lower()
    # format: mavplan: error: FILE: FIELD: problem
    file_part = err[len("mavplan: error: "):].split(": ")[0]
    assert Path(file_part).name == err_file


def test_every_case_id_is_unique():
    ids = [c[0] for c in BAD_CASES]
    assert len(ids) == len(set(ids))


@pytest.mark.parametrize("case", ["yaml-malformed", "start-in-geojson-building"])
def test_bad_scenario_through_a_real_process(tmp_path, case):
    _, files, err_file, err_field, words = next(c for c in BAD_CASES if c[0] == case)
    path = _write_files(tmp_path, files)
    proc = subprocess.run([sys.executable, "-m", "mavplan", "check", str(path)], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2
    assert proc.stdout == ""
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith(f"mavplan: error: {tmp_path / err_file}: {err_field}")
    assert words.lower() in lines[0].lower()


# --------------------------------------------------------------------------- YAML details


def test_exponent_numbers_without_a_dot_are_numbers(tmp_path):
    """YAML 1.1 reads 1e0 as a string; users write it as a number."""
    text = dump_yaml(setp(BASE, ("vehicle",), {"wingspan": 2.0, "altitude": 25.0}))
    text = text.replace("wingspan: 2.0", "wingspan: 2e0").replace("altitude: 25.0", "altitude: 2.5E+1")
    path = write_case(tmp_path, {"s.yaml": text})
    sc = load_scenario(path)
    assert sc.vehicle.wingspan == 2.0 and sc.vehicle.altitude == 25.0


@pytest.mark.parametrize("name", ["paper.yaml", "city.yaml", "town.yaml", "plane.yaml"])
def test_libyaml_and_the_python_parser_read_the_same_document(name):
    """Scenarios are parsed by libyaml for speed, with the same rules as the Python parser."""
    from mavplan.scenario import documents as module
    from mavplan.scenario.files import builtin_scenario_path

    text = builtin_scenario_path(name).read_text()
    fast = yaml.load(text, Loader=module._FastScenarioLoader)  # noqa: S506
    assert fast == yaml.load(text, Loader=module._ScenarioLoader)  # noqa: S506
    assert yaml.load("a: 1e3\nb: -2E-1\n", Loader=module._FastScenarioLoader) == {"a": 1000.0, "b": -0.2}  # noqa: S506
    if yaml.__with_libyaml__:
        assert issubclass(module._FastScenarioLoader, yaml.CSafeLoader)


def test_a_syntax_error_is_worded_by_the_python_parser(tmp_path):
    """libyaml says "found character that cannot start any token"; the Python parser names it."""
    path = write_case(tmp_path, {"s.yaml": "origin:\n\tlat: 1\n"})
    with pytest.raises(ScenarioError, match=r"line 2 column 1.*found character '\\t' that cannot start any token"):
        load_scenario(path)


def test_duplicate_key_is_an_error_naming_both_lines(tmp_path):
    text = dump_yaml(BASE) + "vehicle: {wingspan: 5.0}\n"
    path = write_case(tmp_path, {"s.yaml": text})
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    msg = str(info.value)
    first = 1 + text.splitlines().index(next(l for l in text.splitlines() if l.startswith("vehicle:")))
    assert str(path) in msg and "duplicate key 'vehicle'" in msg and f"first at line {first}" in msg


def test_area_far_from_origin_is_rejected(tmp_path):
    """Latitude and longitude swapped puts the area thousands of km from the origin, where
    the local frame's distances (and so the clearance) would be wrong."""
    doc = setp(BASE, ("area",), [[0, 0], [150_000, 0], [150_000, 100], [0, 100]])
    path = write_case(tmp_path, {"s.yaml": doc})
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.field == "origin" and "150 km" in str(info.value)


def test_a_fleet_loads_with_each_members_vehicle(tmp_path):
    doc = fleet_with({"name": "bravo", "queries": [1], "speed": 3, "altitude": 30, "autopilot": "px4"})
    doc["separation"] = {"horizontal_m": 8, "vertical_m": 4}
    scenario, _ = load_world(str(write_case(tmp_path, {"s.yaml": doc})))
    alpha, bravo = scenario.fleet
    assert (alpha.name, alpha.queries, alpha.sysid, alpha.vehicle) == ("alpha", (0,), 7, scenario.vehicle)
    assert (bravo.vehicle.speed, bravo.vehicle.altitude, bravo.vehicle.autopilot) == (3.0, 30.0, "px4")
    assert bravo.vehicle.wingspan == scenario.vehicle.wingspan and bravo.sysid is None
    assert (scenario.separation.horizontal_m, scenario.separation.vertical_m) == (8.0, 4.0)
    plain, _ = load_world(str(write_case(tmp_path, {"p.yaml": fleet_with({"name": "b", "queries": [1]})})))
    assert plain.separation.horizontal_m == 5.0 and plain.separation.vertical_m is None
