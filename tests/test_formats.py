"""Mission files, checked against the real readers: MAVSDK's .plan importer and pymavlink's mavwp."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import selectors
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import shapely.geometry
from pymavlink import mavutil, mavwp

import independent as indep
import independent_frame
from free_paths import free_polyline
from mavplan.errors import MavplanError
from mavplan.formats.files import write_mission_files
from mavplan.formats.base import FormatError
from mavplan.formats.render import render
from mavplan.formats.qgc_plan import loads_plan, read_plan
from mavplan.formats.waypoints import loads_waypoints, read_waypoints
from mavplan.mission.builder import build_mission
from mavplan.mission.fence_items import fence_shapes
from mavplan.mission.model import MissionItem
from mavplan.mission.options import MissionOptions
from mavplan.scenario.files import load_scenario
from mavplan.scenario.model import CircleObstacle, PolygonObstacle, Scenario
from mavplan.world.free_space import World

M = mavutil.mavlink
MISSIONS = Path(__file__).resolve().parent.parent / "missions"
IMPORT_TIMEOUT_S = 20.0

# MAVSDK's importers run in a subprocess (tests/peers/mavsdk_import.py: the C library can hang).
PEERS = Path(__file__).resolve().parent / "peers"


class MavsdkImporter:
    def __init__(self) -> None:
        self.proc = subprocess.Popen([sys.executable, str(PEERS / "mavsdk_import.py")], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        self.sel = selectors.DefaultSelector()
        self.sel.register(self.proc.stdout, selectors.EVENT_READ)
        hello = self._read()
        assert hello["ready"] == ["ardupilot", "px4"], hello

    def _read(self) -> dict:
        if not self.sel.select(IMPORT_TIMEOUT_S):
            raise AssertionError("MAVSDK importer did not answer in time")
        line = self.proc.stdout.readline()
        assert line, "MAVSDK importer exited"
        return json.loads(line)

    def load(self, path: Path, autopilot: str, kind: str = "plan") -> dict[str, list[MissionItem]]:
        self.proc.stdin.write(json.dumps({"path": str(path), "autopilot": autopilot, "kind": kind}) + "\n")
        self.proc.stdin.flush()
        out = self._read()
        assert "error" not in out, out.get("error")
        return {k: [MissionItem(seq=r[0], frame=r[1], command=r[2], current=r[3], autocontinue=r[4],
                                param1=r[5], param2=r[6], param3=r[7], param4=r[8],
                                x=_deg(r[9], r[1]), y=_deg(r[10], r[1]), z=r[11], mission_type=r[12]) for r in rows]
                for k, rows in out.items()}

    def close(self) -> None:
        self.sel.close()
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(timeout=10)


def _deg(value: int, frame: int) -> float:
    return value / 1e7 if frame != M.MAV_FRAME_MISSION else float(value)


@pytest.fixture(scope="module")
def mavsdk_importer():
    importer = MavsdkImporter()
    yield importer
    importer.close()


def independent_to_local(scenario: Scenario, lat, lon) -> np.ndarray:
    return independent_frame.independent_to_local(scenario.origin, lat, lon)


def zigzag(scenario: Scenario, n: int = 10) -> np.ndarray:
    """A collision-free polyline of ``n`` points for the last query (see free_paths)."""
    return free_polyline(scenario, n, len(scenario.queries) - 1)


def variant(name: str, autopilot: str | None = None) -> Scenario:
    s = load_scenario(MISSIONS / name)
    if autopilot:
        s = dataclasses.replace(s, vehicle=dataclasses.replace(s.vehicle, autopilot=autopilot))
    return s


# (scenario file, autopilot override, options)
CASES = [
    ("paper.yaml", None, MissionOptions()),
    ("paper.yaml", "px4", MissionOptions(alt_frame="amsl", end="land")),
    ("paper.yaml", None, MissionOptions(alt_frame="terrain", end="none", speed_item=False, fence_margin=1.0)),
    ("paper.yaml", "px4", MissionOptions(fence="none", max_fence_items=300, end="rtl")),
    ("city.yaml", None, MissionOptions(alt_frame="amsl")),
    ("maze.yaml", None, MissionOptions(end="land")),
]
CASE_IDS = [f"{c[0]}-{c[1] or 'file'}-{c[2].alt_frame}-{c[2].end or 'default'}-{c[2].fence}" for c in CASES]


@pytest.fixture(scope="module", params=range(len(CASES)), ids=CASE_IDS)
def written(request, tmp_path_factory):
    """A mission, its path and the four files mavplan writes for it."""
    name, autopilot, options = CASES[request.param]
    scenario = variant(name, autopilot)
    world = World.from_scenario(scenario)
    path = zigzag(scenario)
    out = tmp_path_factory.mktemp("files")
    files = write_mission_files(scenario, world, path, out / "prm_q0", ("plan", "waypoints", "geojson", "kml"), options)
    mission = build_mission(scenario, path, options, world=world)
    return {"scenario": scenario, "world": world, "path": path, "flown": flown(scenario, path, options),
            "options": options,
            "mission": mission, **{f.suffix[1:]: f for f in files}}


def flown(scenario: Scenario, path: np.ndarray, options: MissionOptions) -> np.ndarray:
    """The waypoints' track: with RTL and no free straight line home, the path back as well."""
    returns = (options.end or "rtl") == "rtl"  # a multicopter returns home by default and bool(indep.violations(scenario, np.array([path[-1], path[0]])))
    return np.concatenate([path, path[-2::-1]]) if returns else path


def assert_same_items(got: list[MissionItem], want: list[MissionItem]) -> None:
    assert len(got) == len(want)
    for g, w in zip(got, want):
        assert g.close_to(w), f"\n got  {g}\n want {w}"


def check_against_path(items: list[MissionItem], case: dict) -> None:
    """Waypoints back to local metres (independently) and their altitude in the chosen frame."""
    scenario, path, options = case["scenario"], case["flown"], case["options"]
    wps = [it for it in items if it.command == M.MAV_CMD_NAV_WAYPOINT]
    if case["mission"].has_home_item or len(wps) == len(path) + 1:
        wps = wps[1:]  # the home line / placeholder
    assert len(wps) == len(path)
    back = independent_to_local(scenario, [w.x for w in wps], [w.y for w in wps])
    assert float(np.max(np.hypot(*(back - path).T))) < 0.05
    frame = {"relative": M.MAV_FRAME_GLOBAL_RELATIVE_ALT, "amsl": M.MAV_FRAME_GLOBAL,
             "terrain": M.MAV_FRAME_GLOBAL_TERRAIN_ALT}[options.alt_frame]
    alt = scenario.vehicle.altitude + (scenario.origin.alt if options.alt_frame == "amsl" else 0.0)
    for w in wps:
        assert w.frame == frame and w.z == pytest.approx(alt, abs=1e-4)


def check_fence_geometry(fence: list[MissionItem], case: dict) -> None:
    scenario, options = case["scenario"], case["options"]
    shapes = fence_shapes(fence)
    if options.fence == "none":
        assert shapes == []
        return
    polys = [s for s in shapes if s.kind == "polygon"]
    circles = [s for s in shapes if s.kind == "circle"]
    expected = [np.asarray(scenario.area)]
    # these maps fit the autopilot as drawn: the fence is the raw obstacles that block at the
    # flight altitude (city.yaml flies over its lower buildings)
    for ob in indep.blocking(scenario):
        if isinstance(ob, PolygonObstacle):
            expected.append(ob.points)
    assert len(polys) == len(expected)
    for shape, ring in zip(polys, expected):
        back = independent_to_local(scenario, [p[0] for p in shape.points], [p[1] for p in shape.points])
        assert back.shape == ring.shape and float(np.max(np.hypot(*(back - ring).T))) < 0.05
    grow = 0.0
    raw_circles = [o for o in indep.blocking(scenario) if isinstance(o, CircleObstacle)]
    assert len(circles) == len(raw_circles)
    for shape, ob in zip(circles, raw_circles):
        assert shape.radius == pytest.approx(ob.radius + grow, abs=1e-4)
        c = independent_to_local(scenario, shape.center[0], shape.center[1])[0]
        assert np.hypot(*(c - np.asarray(ob.center))) < 0.05


# --------------------------------------------------------------------------- .plan


def test_plan_parsed_by_mavsdk_gives_the_same_items(written, mavsdk_importer):
    mission = written["mission"]
    got = mavsdk_importer.load(written["plan"], mission.autopilot)
    assert_same_items(got["mission_items"], mission.mission)
    assert_same_items(got["geofence_items"], mission.fence)
    assert_same_items(got["rally_items"], mission.rally)
    check_against_path(got["mission_items"], written)
    check_fence_geometry(got["geofence_items"], written)


def test_planned_paths_parse_in_mavsdk(tmp_path, mavsdk_importer):
    """Real smoothed paths from the pipeline (many points, rounded corners), not just zigzags."""
    from mavplan.planning.pipeline import plan_scenario

    scenario = variant("paper.yaml")
    world = World.from_scenario(scenario)
    for r in plan_scenario(scenario, world, "prm", queries=[0, 3], seed=1):
        assert r.found
        case = {"scenario": scenario, "world": world, "path": r.smoothed, "options": MissionOptions(),
                "flown": flown(scenario, r.smoothed, MissionOptions()),
                "mission": build_mission(scenario, r.smoothed, MissionOptions(), world=world)}
        write_mission_files(scenario, world, r.smoothed, tmp_path / f"q{r.query}", ("plan",), MissionOptions())
        got = mavsdk_importer.load(tmp_path / f"q{r.query}.plan", "ardupilot")
        assert_same_items(got["mission_items"], case["mission"].mission)
        check_against_path(got["mission_items"], case)
        check_fence_geometry(got["geofence_items"], case)


def test_home_item_is_added_by_mavsdk_only_for_ardupilot(tmp_path, mavsdk_importer):
    for autopilot in ("ardupilot", "px4"):
        scenario = variant("paper.yaml", autopilot)
        path = zigzag(scenario, 5)
        write_mission_files(scenario, None, path, tmp_path / autopilot, ("plan",), MissionOptions())
        for vehicle in ("ardupilot", "px4"):
            items = mavsdk_importer.load(tmp_path / f"{autopilot}.plan", vehicle)["mission_items"]
            first = items[0]
            if vehicle == "ardupilot":  # home from plannedHomePosition, AMSL
                assert first.command == M.MAV_CMD_NAV_WAYPOINT and first.z == pytest.approx(scenario.origin.alt)
                assert items[1].command == M.MAV_CMD_NAV_TAKEOFF
            else:
                assert first.command == M.MAV_CMD_NAV_TAKEOFF


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_mavsdk_imports_waypoints_with_line_0_as_a_waypoint(tmp_path, mavsdk_importer, autopilot):
    """What docs/missions.md says about MAVSDK's .waypoints importer: it keeps line 0 (home) as
    a waypoint, and for ArduPilot adds a home of its own in front; the .plan importer does not."""
    scenario = variant("paper.yaml", autopilot)
    path = zigzag(scenario)
    files = write_mission_files(scenario, None, path, tmp_path / "m", ("plan", "waypoints"), MissionOptions())
    mission = build_mission(scenario, path, MissionOptions())
    from_wp = mavsdk_importer.load(files[1], autopilot, kind="waypoints")["mission_items"]
    from_plan = mavsdk_importer.load(files[0], autopilot)["mission_items"]
    assert len(from_plan) == len(mission.mission)
    home_line = 1 if autopilot == "ardupilot" else 0
    assert len(from_wp) == len(mission.mission) + 1
    line0 = from_wp[home_line]
    assert line0.command == M.MAV_CMD_NAV_WAYPOINT and line0.frame == M.MAV_FRAME_GLOBAL
    assert line0.x == pytest.approx(mission.home.lat, abs=2e-7) and line0.z == pytest.approx(mission.home.alt)
    assert from_wp[home_line + 1].command == M.MAV_CMD_NAV_TAKEOFF


def test_plan_follows_qgroundcontrols_reader(written):
    text = written["plan"].read_text()
    assert "NaN" not in text and "Infinity" not in text
    doc = json.loads(text)
    mission = written["mission"]
    assert (doc["fileType"], doc["version"], doc["groundStation"]) == ("Plan", 1, "QGroundControl")
    m = doc["mission"]
    assert m["version"] == 2
    assert m["firmwareType"] == {"ardupilot": 3, "px4": 12}[mission.autopilot]
    assert isinstance(m["vehicleType"], int) and m["cruiseSpeed"] == m["hoverSpeed"] == written["scenario"].vehicle.speed
    home = mission.home  # the take-off point, on the ground at the origin's altitude
    assert m["plannedHomePosition"] == [home.lat, home.lon, home.alt]
    assert home.alt == written["scenario"].origin.alt
    assert np.hypot(*(independent_to_local(written["scenario"], home.lat, home.lon)[0] - written["path"][0])) < 0.05
    assert len(m["items"]) == len(mission.planned_items())
    for i, item in enumerate(m["items"]):
        assert item["type"] == "SimpleItem" and item["doJumpId"] == i + 1
        assert isinstance(item["autoContinue"], bool) and isinstance(item["command"], int)
        assert isinstance(item["frame"], int) and len(item["params"]) == 7
        alt_keys = {"AltitudeMode", "Altitude", "AMSLAltAboveTerrain"} & set(item)
        assert alt_keys in (set(), {"AltitudeMode", "Altitude", "AMSLAltAboveTerrain"})
        if alt_keys:
            assert item["AltitudeMode"] == {3: 1, 0: 2, 10: 4}[item["frame"]]
            assert item["Altitude"] == item["params"][6] and item["AMSLAltAboveTerrain"] is None
        if item["command"] in (M.MAV_CMD_NAV_WAYPOINT, M.MAV_CMD_NAV_TAKEOFF):
            assert item["params"][3] is None  # NaN yaw is written as null
    g = doc["geoFence"]
    assert g["version"] == 2 and isinstance(g["polygons"], list) and isinstance(g["circles"], list)
    for p in g["polygons"]:
        assert p["version"] == 1 and isinstance(p["inclusion"], bool)
        assert len(p["polygon"]) >= 3 and all(len(v) == 2 for v in p["polygon"])
    for c in g["circles"]:
        assert c["version"] == 1 and c["inclusion"] is False
        assert len(c["circle"]["center"]) == 2 and c["circle"]["radius"] > 0
    r = doc["rallyPoints"]
    assert r["version"] == 2 and all(len(p) == 3 for p in r["points"])


def test_plan_read_back_gives_the_same_items(written):
    mission = written["mission"]
    back = read_plan(written["plan"])
    assert back.autopilot == mission.autopilot and back.home == mission.home
    assert_same_items(back.mission, mission.mission)
    assert_same_items(back.fence, mission.fence)
    assert_same_items(back.rally, mission.rally)


SAMPLE_PLAN = {
    "fileType": "Plan", "version": 1, "groundStation": "QGroundControl", "someToolField": {"x": 1},
    "mission": {
        "version": 2, "firmwareType": 12, "vehicleType": 2, "cruiseSpeed": 15, "hoverSpeed": 5,
        "globalPlanAltitudeMode": 1, "plannedHomePosition": [47.3977419, 8.5455938, 488.0],
        "items": [
            {"AMSLAltAboveTerrain": None, "Altitude": 50, "AltitudeMode": 1, "autoContinue": True, "command": 22,
             "doJumpId": 1, "frame": 3, "params": [15, 0, 0, None, 47.3977507, 8.5456075, 50], "type": "SimpleItem",
             "extra": "ignored"},
            {"autoContinue": True, "command": 178, "doJumpId": 2, "frame": 2, "params": [1, 8, -1, 0, 0, 0, 0],
             "type": "SimpleItem"},
            {"type": "ComplexItem", "complexItemType": "survey", "version": 5, "angle": 0,
             "TransectStyleComplexItem": {"Items": [
                 {"autoContinue": True, "command": 16, "doJumpId": 3, "frame": 3,
                  "params": [0, 0, 0, None, 47.39787, 8.54571, 50], "type": "SimpleItem"},
                 {"autoContinue": True, "command": 16, "doJumpId": 4, "frame": 3,
                  "params": [0, 0, 0, None, 47.39795, 8.54602, 50], "type": "SimpleItem"}]}},
            {"autoContinue": True, "command": 177, "doJumpId": 5, "frame": 2, "params": [3, 2, 0, 0, 0, 0, 0],
             "type": "SimpleItem"},
            {"autoContinue": True, "command": 20, "doJumpId": 6, "frame": 2, "params": [0, 0, 0, 0, 0, 0, 0],
             "type": "SimpleItem"},
        ],
    },
    "geoFence": {"version": 2, "breachReturn": [47.3977, 8.5456, 30],
                 "polygons": [{"version": 1, "inclusion": True, "fenceAction": 2,
                               "polygon": [[47.3970, 8.5440], [47.3970, 8.5470], [47.3990, 8.5470], [47.3990, 8.5440]]}],
                 "circles": [{"version": 1, "inclusion": False, "circle": {"center": [47.398, 8.5458], "radius": 12.5}}]},
    "rallyPoints": {"version": 2, "points": [[47.3981, 8.5452, 30.0]]},
}


def test_plan_from_another_tool_loads(tmp_path):
    path = tmp_path / "other.plan"
    path.write_text(json.dumps(SAMPLE_PLAN, indent=2))
    m = read_plan(path)
    assert m.autopilot == "px4" and m.cruise_speed == 15 and m.home.alt == 488.0
    cmds = [it.command for it in m.mission]
    assert cmds == [22, 178, 16, 16, 177, 20]
    assert math.isnan(m.mission[0].param4) and m.mission[0].current == 1
    assert m.mission[4].param1 == 2  # DO_JUMP to doJumpId 3 = the first survey waypoint, seq 2
    assert [s.kind for s in fence_shapes(m.fence)] == ["polygon", "circle"]
    assert len(m.fence) == 5 and m.fence[4].param1 == 12.5 and len(m.rally) == 1
    # and as ArduPilot: the home placeholder moves everything (and the jump target) by one
    ap = read_plan(path, autopilot="ardupilot")
    assert ap.mission[0].z == 488.0 and ap.mission[5].param1 == 3
    # written again, it is the same plan
    again = loads_plan(render("plan", m))
    assert_same_items(again.mission, m.mission)
    assert_same_items(again.fence, m.fence)


@pytest.mark.parametrize("mutate, where", [
    (lambda d: d.pop("mission"), "mission: missing required key"),
    (lambda d: d.update(fileType="Mission"), "fileType: expected \"Plan\""),
    (lambda d: d.update(version=2), "version: only version 1"),
    (lambda d: d["mission"].update(version=3), "mission.version: only version 2"),
    (lambda d: d["mission"].pop("plannedHomePosition"), "mission.plannedHomePosition: missing required key"),
    (lambda d: d["mission"]["items"][1].update(params=[1, 2]), r"mission.items\[1\].params: expected 7 values"),
    (lambda d: d["mission"]["items"][0].update(frame="three"), r"mission.items\[0\].frame: expected a number"),
    (lambda d: d["mission"]["items"][1].pop("autoContinue"), r"mission.items\[1\].autoContinue: missing"),
    (lambda d: d["mission"]["items"][0].update(type="Odd"), r"mission.items\[0\].type: unknown item type"),
    (lambda d: d["mission"]["items"][2].update(complexItemType="StructureScan"), "not supported"),
    (lambda d: d["mission"]["items"][3]["params"].__setitem__(0, 99), "could not find doJumpId 99"),
    (lambda d: d["geoFence"]["polygons"][0].update(polygon=[[47.397, 8.544], [47.397, 8.547]]),
     r"geoFence.polygons\[0\].polygon: .*at least 3"),
    (lambda d: d["geoFence"]["circles"][0].pop("inclusion"), r"geoFence.circles\[0\].inclusion: missing"),
    (lambda d: d["rallyPoints"]["points"][0].pop(), r"rallyPoints.points\[0\]: expected \[lat, lon, alt\]"),
])
def test_malformed_plan_names_the_json_path(tmp_path, mutate, where):
    doc = json.loads(json.dumps(SAMPLE_PLAN))
    mutate(doc)
    path = tmp_path / "bad.plan"
    path.write_text(json.dumps(doc))
    with pytest.raises(FormatError, match=where) as err:
        read_plan(path)
    assert str(err.value).startswith(str(path)) and "\n" not in str(err.value)


def test_plan_syntax_errors_give_line_and_column(tmp_path):
    path = tmp_path / "broken.plan"
    path.write_text('{\n  "fileType": "Plan",\n  "version": 1,\n  "mission": {,\n}\n')
    with pytest.raises(FormatError, match=r"broken.plan: line 4 column 15: malformed JSON"):
        read_plan(path)
    path.write_text('{"fileType": "Plan", "version": NaN}')
    with pytest.raises(FormatError, match="NaN is not JSON"):
        read_plan(path)
    with pytest.raises(FormatError, match="file not found"):
        read_plan(tmp_path / "missing.plan")


# --------------------------------------------------------------------------- .waypoints


def nan_as_zero(items: list[MissionItem]) -> list[MissionItem]:
    """What a .waypoints file holds for these items: NaN parameters are written as 0."""
    return [it.replace(**{f"param{k}": 0.0 for k in range(1, 5) if math.isnan(getattr(it, f"param{k}"))})
            for it in items]


def test_waypoints_load_with_pymavlink(written):
    mission = written["mission"]
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(written["waypoints"])) == loader.count()
    rows = [loader.wp(i) for i in range(loader.count())]
    items = [MissionItem(seq=w.seq, frame=w.frame, command=w.command, current=w.current, autocontinue=w.autocontinue,
                         param1=w.param1, param2=w.param2, param3=w.param3, param4=w.param4, x=w.x, y=w.y, z=w.z)
             for w in rows]
    expected = nan_as_zero(mission.mission)
    if not mission.has_home_item:  # PX4: line 0 is home, then the items from seq 0
        home, items = items[0], [it.replace(seq=it.seq - 1) for it in items[1:]]
        assert (home.x, home.y, home.z) == pytest.approx((mission.home.lat, mission.home.lon, mission.home.alt))
    assert_same_items(items, expected)
    check_against_path(items, written)


def test_waypoints_layout(written):
    raw = written["waypoints"].read_bytes()
    assert b"\r" not in raw
    lines = raw.decode().splitlines()
    assert lines[0] == "QGC WPL 110"
    for i, line in enumerate(lines[1:]):
        fields = line.split("\t")
        assert len(fields) == 12 and int(fields[0]) == i
        if int(fields[2]) != M.MAV_FRAME_MISSION:
            assert len(fields[8].split(".")[1]) >= 7  # lat/lon to 1e-7 degrees or better


def test_waypoints_write_no_nan(written):
    """Mission Planner refuses lines with "nan" (pymavlink issue #1096) and writes 0 itself;
    the mission keeps its NaN yaw (MAVLink's "no change"), the file has 0."""
    mission = written["mission"]
    assert any(math.isnan(it.param4) for it in mission.mission)
    text = written["waypoints"].read_text()
    assert "nan" not in text.lower()
    for line in text.splitlines()[1:]:
        assert all(math.isfinite(float(v)) for v in line.split("\t")[4:11])


def test_waypoints_read_back(written):
    mission = written["mission"]
    back = read_waypoints(written["waypoints"], autopilot=mission.autopilot)
    assert_same_items(back.mission, nan_as_zero(mission.mission))
    assert back.home.lat == pytest.approx(mission.home.lat, abs=1e-8)


MP_FILE = ("QGC WPL 110\r\n"
           "0\t1\t0\t0\t0\t0\t0\t0\t-35.363261\t149.165230\t584.090000\t1\r\n"
           "# takeoff\r\n"
           "1  0  3  22  0.0  0.0  0.0  0.0  -35.3632  149.1652  20.0  1\r\n"
           "\r\n"
           "2\t0\t3\t16\t0.000000\t0.000000\t0.000000\t0.000000\t-35.36280000\t149.16540000\t20.000000\t1\r\n"
           "3\t0\t3\t21\t0\t0\t0\t0\t-35.3629\t149.1655\t0\t1\r\n")


def test_waypoints_from_other_tools_load():
    m = loads_waypoints(MP_FILE, "mp.waypoints", "ardupilot")
    assert [it.command for it in m.mission] == [16, 22, 16, 21]
    assert [it.seq for it in m.mission] == [0, 1, 2, 3] and m.home.alt == pytest.approx(584.09)
    px4 = loads_waypoints(MP_FILE, "mp.waypoints", "px4")
    assert [it.command for it in px4.mission] == [22, 16, 21] and px4.mission[0].current == 1


@pytest.mark.parametrize("text, where", [
    ("QGC WPL 120\n0\t0\t0\t16\t0\t0\t0\t0\t1\t2\t3\t1\n", "line 1: expected the header"),
    ("QGC WPL 110\n0\t0\t0\t16\t0\t0\t0\t0\t1\t2\t3\t1\n1\t0\t3\t16\t0\t0\t0\t1\t2\t3\t1\n", "line 3: expected 12"),
    ("QGC WPL 110\n0\t0\t0\t16\t0\t0\t0\t0\t1\t2\t3\t1\n\n1\t0\tx\t16\t0\t0\t0\t0\t1\t2\t3\t1\n",
     "line 4: frame: must be an integer"),
    ("QGC WPL 110\n0\t0\t0\t16\t0\t0\t0\t0\t1\t2\t3\t1\n1\t0\t3\t16\t0\t0\tabc\t0\t1\t2\t3\t1\n",
     "line 3: param3: must be a number"),
    ("QGC WPL 110\n", "no home line"),
    ("QGC WPL 110\n0\t0\t2\t178\t0\t0\t0\t0\t1\t2\t3\t1\n", "line 2: the home line must have a global frame"),
])
def test_malformed_waypoints_name_the_line(tmp_path, text, where):
    path = tmp_path / "bad.waypoints"
    path.write_text(text)
    with pytest.raises(FormatError, match=where) as err:
        read_waypoints(path)
    assert str(err.value).startswith(str(path)) and "\n" not in str(err.value)


# --------------------------------------------------------------------------- map layers


def test_geojson_layers(written):
    doc = json.loads(written["geojson"].read_text())
    assert doc["type"] == "FeatureCollection"
    feats = doc["features"]
    kinds = [f["properties"]["kind"] for f in feats]
    scenario, path = written["scenario"], written["path"]
    line = next(f for f in feats if f["properties"]["kind"] == "path")["geometry"]
    assert line["type"] == "LineString" and len(line["coordinates"]) == len(path)
    lon, lat = np.asarray(line["coordinates"]).T  # RFC 7946: [lon, lat]
    assert float(np.max(np.hypot(*(independent_to_local(scenario, lat, lon) - path).T))) < 0.05
    assert kinds.count("obstacle") == len(scenario.obstacles)
    assert kinds.count("waypoint") == len(written["flown"])
    n_fence = len(fence_shapes(written["mission"].fence))
    assert kinds.count("fence") == n_fence and kinds.count("rally") == len(scenario.rally)
    for f in feats:
        geom = shapely.geometry.shape(f["geometry"])
        assert geom.is_valid or f["properties"]["kind"] != "obstacle"
        if f["geometry"]["type"] == "Polygon":
            ring = f["geometry"]["coordinates"][0]
            assert ring[0] == ring[-1] and shapely.geometry.LinearRing(ring).is_ccw


def test_kml_layers(written):
    root = ET.parse(written["kml"]).getroot()
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    assert root.tag == "{http://www.opengis.net/kml/2.2}kml"
    coords = root.find(".//k:LineString/k:coordinates", ns).text.split()
    assert len(coords) == len(written["path"])
    lon, lat, _alt = (float(v) for v in coords[0].split(","))
    start = independent_to_local(written["scenario"], lat, lon)[0]
    assert np.hypot(*(start - written["path"][0])) < 0.05
    polygons = root.findall(".//k:Polygon", ns)
    assert len(polygons) == len(written["scenario"].obstacles) + len(fence_shapes(written["mission"].fence))


# --------------------------------------------------------------------------- nothing half-written


def test_an_error_writes_no_file(tmp_path):
    scenario = variant("paper.yaml")
    stem = tmp_path / "prm_q0"
    old = tmp_path / "prm_q0.plan"
    old.write_text("previous plan")
    with pytest.raises(MavplanError, match=r"the mission has \d+ items, more than the limit of 5"):
        write_mission_files(scenario, None, zigzag(scenario), stem, ("waypoints", "plan", "kml"),
                            MissionOptions(max_items=5))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["prm_q0.plan"]
    assert old.read_text() == "previous plan"


def test_write_mission_files_names_and_formats(tmp_path):
    scenario = variant("paper.yaml")
    (tmp_path / "sub").mkdir()
    files = write_mission_files(scenario, None, zigzag(scenario), tmp_path / "sub" / "visibility_q2",
                                ("plan", "waypoints", "geojson"), MissionOptions())
    assert [f.name for f in files] == ["visibility_q2.plan", "visibility_q2.waypoints", "visibility_q2.geojson"]
    assert all(f.stat().st_size > 0 for f in files)
    assert sorted(os.listdir(tmp_path / "sub")) == sorted(f.name for f in files)  # no temporary files left
