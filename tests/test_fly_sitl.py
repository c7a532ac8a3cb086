"""`mavplan fly` on real ArduPilot: ArduCopter 4.6.2 SITL flies every query of the paper scenario
with each planner, ArduPlane a scenario sized for a plane (PX4: test_fly_px4_sitl.py). The track
is taken from the autopilot's own log (dataflash POS via pymavlink's DFReader) and its clearance
is checked here independently of mavplan's report. Each test writes its per-query figures to
$MAVPLAN_FLIGHT_FIGURES (a JSON file) when that is set."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mavplan.scenario.files import load_scenario

from mavlink_helpers import query_start_home
from sitl_support import clearance_of, fly, record, start_ardupilot

MISSIONS = Path(__file__).resolve().parent.parent / "missions"
SPEEDUP = 20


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
