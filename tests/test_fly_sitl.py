"""`mavplan fly` on real autopilots: ArduCopter 4.6.2 SITL flies every query of the paper scenario with
each planner, ArduPlane a scenario sized for a plane, and PX4 1.15 SIH every query. The track is
taken from the autopilot's own log (dataflash POS via pymavlink's DFReader; PX4's ULog via
pyulog) and its clearance is checked here independently of mavplan's report. Each test writes
its per-query figures to $MAVPLAN_FLIGHT_FIGURES (a JSON file) when that is set."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely

from mavplan.scenario import CircleObstacle, load_scenario

from mavlink_helpers import query_start_home
from sitl_support import start_ardupilot, start_px4

MISSIONS = Path(__file__).resolve().parent.parent / "missions"
SPEEDUP = 20


def fly(*args, timeout: float = 400) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mavplan", "fly", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout)


def clearance_of(scenario, lat, lon) -> float:
    xy = np.asarray(scenario.frame.to_local(np.asarray(lat), np.asarray(lon)))
    line = shapely.LineString(xy)
    return min((line.distance(shapely.Point(o.center)) - o.radius) if isinstance(o, CircleObstacle)
               else line.distance(shapely.Polygon(o.points)) for o in scenario.obstacles)


def dataflash_positions(log: Path, t0: float, t1: float):
    """POS lat/lon while flying, read with pymavlink's DFReader directly."""
    from pymavlink import DFReader

    reader = DFReader.DFReader_binary(str(log), zero_time_base=False)
    lat, lon = [], []
    while True:
        m = reader.recv_match(type="POS")
        if m is None:
            break
        if t0 <= m.TimeUS / 1e6 <= t1 and m.RelHomeAlt >= 0.5:
            lat.append(m.Lat)
            lon.append(m.Lng)
    return lat, lon


def record(name: str, doc: dict) -> None:
    target = os.environ.get("MAVPLAN_FLIGHT_FIGURES")
    if not target:
        return
    path = Path(target)
    data = json.loads(path.read_text()) if path.exists() else {}
    data[name] = {"closest_approach_m": doc["closest_approach_m"], "max_cross_track_m": doc["max_cross_track_m"],
                  "flight_time_s": doc["flight_time_s"], "legs": doc["legs"], "track_source": doc["track_source"],
                  "simulator_truth": doc.get("simulator_truth")}
    path.write_text(json.dumps(data, indent=1))


@pytest.fixture(scope="module")
def copter_at_query_0():
    sitl = start_ardupilot("copter", speedup=SPEEDUP, home=query_start_home(0) + ",0")
    yield sitl
    sitl.stop()


@pytest.mark.parametrize("planner", ["visibility", "prm", "voronoi"])
def test_arducopter_flies_every_query_and_its_log_keeps_the_wingspan(copter_at_query_0, planner, tmp_path):
    sitl = copter_at_query_0
    r = fly(MISSIONS / "paper.yaml", "--connect", sitl.url, "--planner", planner, "--query", "all", "--report",
            tmp_path, "--log", sitl.workdir / "logs", "--json", "--wait", "30")
    assert r.returncode == 0, r.stderr[-2000:]
    doc = json.loads(r.stdout)
    assert doc["track_source"].startswith("log ") and doc["all_waypoints_reached"] and doc["kept_wingspan"]
    assert [leg["query"] for leg in doc["legs"] if leg["kind"] == "query"] == [0, 1, 2, 3, 4]
    full = json.loads((tmp_path / "flight.json").read_text())
    t0, t1 = full["track"][0][0], full["track"][-1][0]
    log = max((sitl.workdir / "logs").glob("*.BIN"), key=lambda p: p.stat().st_mtime)
    lat, lon = dataflash_positions(log, t0, t1)
    assert len(lat) > 100
    assert clearance_of(load_scenario(None), lat, lon) >= doc["wingspan_m"]
    assert doc["simulator_truth"]["source"] == "SIM" and doc["simulator_truth"]["samples"] > 100
    record(f"arducopter/{planner}", doc)


def test_arduplane_flies_a_scenario_sized_for_a_plane(tmp_path):
    scenario = load_scenario(MISSIONS / "plane.yaml")
    sitl = start_ardupilot("plane", speedup=SPEEDUP, home=query_start_home(0, scenario) + ",90")  # heading east
    try:
        r = fly(MISSIONS / "plane.yaml", "--connect", sitl.url, "--planner", "visibility", "--query", "0",
                "--report", tmp_path, "--log", sitl.workdir / "logs", "--json", "--wait", "30")
    finally:
        sitl.stop_process()
    assert r.returncode == 0, r.stderr[-2000:]
    doc = json.loads(r.stdout)
    assert doc["all_waypoints_reached"] and doc["kept_wingspan"]
    full = json.loads((tmp_path / "flight.json").read_text())
    log = max((sitl.workdir / "logs").glob("*.BIN"), key=lambda p: p.stat().st_mtime)
    lat, lon = dataflash_positions(log, full["track"][0][0], full["track"][-1][0])
    assert clearance_of(scenario, lat, lon) >= doc["wingspan_m"]
    record("arduplane/visibility", doc)
    sitl.stop()


def test_arduplane_lands_by_its_landing_sequence(tmp_path):
    """DO_LAND_START, the approach down the glide slope and NAV_LAND, flown to the ground (fly
    sets RTL_AUTOLAND, without which ArduPlane will not arm such a mission)."""
    scenario = load_scenario(MISSIONS / "plane.yaml")
    sitl = start_ardupilot("plane", speedup=SPEEDUP, home=query_start_home(0, scenario) + ",90")  # heading east
    try:
        r = fly(MISSIONS / "plane.yaml", "--connect", sitl.url, "--planner", "visibility", "--query", "0",
                "--end", "land", "--report", tmp_path, "--json", "--wait", "30")
    finally:
        sitl.stop_process()
    assert r.returncode == 0, r.stderr[-2000:]
    doc = json.loads((tmp_path / "flight.json").read_text())
    commands = [it["command"] for it in doc["items"]]
    assert "MAV_CMD_DO_LAND_START" in commands and commands[-1] == "MAV_CMD_NAV_LAND"
    assert doc["all_waypoints_reached"] and doc["kept_wingspan"]
    assert doc["track"][-1][3] < 1.0  # on the ground at the end
    assert doc["items"][-1]["reached"] and all(leg["reached"] and leg["time_s"] > 0 for leg in doc["legs"])
    record("arduplane/visibility/land", doc)
    sitl.stop()


def test_px4_flies_every_query_and_its_ulog_keeps_the_wingspan(tmp_path):
    # Speedup 6, which keeps the PX4 tests within 3 minutes: at 10 PX4 needs a whole core, falls
    # behind its lockstep on two shared ones (sensor time-outs) and strays further from its legs.
    sitl = start_px4(speedup=6, home=query_start_home(0), ulog=True)
    try:
        r = fly(MISSIONS / "paper.yaml", "--connect", sitl.url, "--planner", "visibility", "--query", "all",
                "--report", tmp_path, "--log", sitl.workdir / "log", "--json", "--wait", "120")
        assert r.returncode == 0, r.stderr[-2000:]
        doc = json.loads(r.stdout)
        assert doc["track_source"].startswith("log ") and doc["all_waypoints_reached"] and doc["kept_wingspan"]
        truth = doc["simulator_truth"]  # SIH's own position, beside PX4's estimate
        assert truth["source"] == "vehicle_global_position_groundtruth" and truth["samples"] > 100
        from pyulog import ULog

        ulg = max((sitl.workdir / "log").rglob("*.ulg"), key=lambda p: p.stat().st_mtime)
        g = next(d for d in ULog(str(ulg), ["vehicle_global_position"]).data_list)
        alt = g.data["alt"] - g.data["alt"][0]
        keep = alt >= 0.5
        assert clearance_of(load_scenario(None), g.data["lat"][keep], g.data["lon"][keep]) >= doc["wingspan_m"]
        record("px4/visibility", doc)
    finally:
        sitl.stop()
