"""`mavplan fly` against the simulated vehicle (`mavplan sim --fly`): whole flights of the paper
scenario in both autopilot flavours, transits, the report files, and the failures a flight must
end cleanly on (a refused arm, a link lost in flight, a fence breach, a vehicle outside the
free space). The clearance of every flown track is checked here independently of the report."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely

from mavplan.scenario.files import load_scenario
from mavplan.scenario.model import CircleObstacle

from cli_run import mavplan
from mavlink_helpers import SimProcess, query_start_home, sim_processes

MISSIONS = Path(__file__).resolve().parent.parent / "missions"
SPEEDUP = 80


def fly(*args) -> subprocess.CompletedProcess:
    """`mavplan fly ARGS` (through mavplan.cli.main in this process; the vehicle is a process)."""
    return mavplan("fly", *args)


@pytest.fixture
def sim():
    with sim_processes("--fly", "--speedup", SPEEDUP, "--ready-after", "2") as start:
        yield start


def independent_clearance(doc: dict) -> float:
    """The flown track's distance to the raw obstacles, from flight.json's own samples."""
    scenario = load_scenario(None)
    track = [r for r in doc["track"] if r[3] >= 0.5]
    xy = np.asarray(scenario.frame.to_local(np.array([r[1] for r in track]), np.array([r[2] for r in track])))
    line = shapely.LineString(xy)
    out = []
    for ob in scenario.obstacles:
        if isinstance(ob, CircleObstacle):
            out.append(line.distance(shapely.Point(ob.center)) - ob.radius)
        else:
            out.append(line.distance(shapely.Polygon(ob.points)))
    return min(out)


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_every_query_is_flown_and_keeps_the_wingspan(autopilot, sim, tmp_path):
    s = sim("--autopilot", autopilot, "--home", query_start_home(0))
    r = fly(MISSIONS / "paper.yaml", "--connect", s.url, "--query", "all", "--planner", "visibility",
            "--report", tmp_path, "--json")
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    doc = json.loads((tmp_path / "flight.json").read_text())
    assert summary["ok"] and doc["ok"] and doc["all_waypoints_reached"] and doc["kept_wingspan"]
    assert [leg["query"] for leg in doc["legs"] if leg["kind"] == "query"] == [0, 1, 2, 3, 4]
    assert all(leg["reached"] for leg in doc["legs"])
    assert independent_clearance(doc) >= doc["wingspan_m"]
    assert doc["closest_approach_m"] == pytest.approx(independent_clearance(doc), abs=1e-3)
    geo = json.loads((tmp_path / "track.geojson").read_text())
    flown = next(f for f in geo["features"] if f["properties"]["name"] == "flown track")
    assert len(flown["geometry"]["coordinates"]) == len(doc["track"])
    assert (tmp_path / "flight.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert doc["autopilot"] == autopilot and doc["flight_time_s"] > 0 and doc["distance_m"] > 500


def test_a_vehicle_away_from_the_start_flies_a_planned_transit_first(sim, tmp_path):
    s = sim("--autopilot", "px4", "--home", query_start_home(4))  # query 4's start, flying query 2
    r = fly(MISSIONS / "paper.yaml", "--connect", s.url, "--query", "2", "--report", tmp_path, "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert [(leg["kind"], leg["query"]) for leg in doc["legs"]][:2] == [("transit", 2), ("query", 2)]
    assert doc["kept_wingspan"]


CMAC = "-35.363262,149.165237,584"  # ArduPilot SITL's default home: the paper area's corner (0, 0)


def test_a_vehicle_outside_the_free_space_is_refused_with_the_start_to_use(sim):
    s = sim("--home", CMAC)  # outside the free space
    r = fly(MISSIONS / "paper.yaml", "--connect", s.url)
    assert r.returncode == 2
    line = next(ln for ln in r.stderr.splitlines() if ln.startswith("mavplan: error"))
    assert "outside the free space" in line and f"--home {query_start_home(0)},0" in line


def test_a_refused_arm_ends_the_flight_with_the_reason(sim):
    s = sim("--home", query_start_home(0), "--refuse-arm", "Battery too low")
    r = fly(MISSIONS / "paper.yaml", "--connect", s.url)
    assert r.returncode == 5
    assert "refused MAV_CMD_COMPONENT_ARM_DISARM" in r.stderr and "Battery too low" in r.stderr


def test_a_link_lost_in_flight_is_exit_4_and_a_safe_attempt(sim):
    s = sim("--autopilot", "px4", "--home", query_start_home(0), "--vanish-after", "20")
    r = fly(MISSIONS / "paper.yaml", "--connect", s.url, "--json")
    assert r.returncode == 4, r.stderr
    doc = json.loads(r.stdout)
    assert doc["failure"] == "link_lost" and "no heartbeat" in doc["error"]
    assert doc["safe_action"] and "tried" in doc["safe_action"]


def test_a_fence_breach_ends_the_flight_and_the_vehicle_returns(sim, tmp_path):
    # blown 15 m to the left on the leg after the first corner: into obstacles[1], inside its fence
    s = sim("--autopilot", "ardupilot", "--home", query_start_home(0), "--drift", "5:15")
    r = fly(MISSIONS / "paper.yaml", "--connect", s.url, "--json", "--report", tmp_path)
    assert r.returncode == 7, r.stderr
    doc = json.loads(r.stdout)
    assert doc["failure"] == "fence_breach" and "fence" in doc["error"].lower()
    assert doc["safe_action"] == "RTL" and not doc["ok"]
    assert (tmp_path / "flight.json").exists()


def test_a_plane_lands_at_the_goal_with_its_landing_sequence(sim, tmp_path):
    plane = load_scenario(MISSIONS / "plane.yaml")
    s = sim("--frame", "plane", "--home", query_start_home(0, plane))
    r = fly(MISSIONS / "plane.yaml", "--connect", s.url, "--planner", "visibility", "--end", "land",
            "--report", tmp_path, "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads((tmp_path / "flight.json").read_text())
    commands = [it["command"] for it in doc["items"]]
    assert "MAV_CMD_DO_LAND_START" in commands and commands[-1] == "MAV_CMD_NAV_LAND"
    assert doc["ok"] and doc["all_waypoints_reached"] and "warning" not in r.stderr
    # ArduPlane reports no MISSION_ITEM_REACHED for NAV_LAND: the touchdown completes it and its leg
    assert doc["items"][-1]["reached"] and not doc["items"][-1]["reported"]
    assert all(leg["reached"] and leg["time_s"] > 0 for leg in doc["legs"])


def test_fly_says_when_the_vehicle_is_not_the_scenarios_type(sim):
    plane = load_scenario(MISSIONS / "plane.yaml")
    s = sim("--home", query_start_home(0, plane))  # a copter
    # (the warning, given before the flight, is what is looked at: the flight is cut short)
    r = fly(MISSIONS / "plane.yaml", "--connect", s.url, "--planner", "visibility", "--json", "--flight-timeout", "2",
            "--fence", "none")
    assert "vehicle.type is plane, but the vehicle reports itself as a multicopter" in r.stderr
    assert r.returncode != 0 and "fly: planned" in r.stderr


def test_px4s_mission_start_arms_the_vehicle_and_a_refused_arming_leaves_it_disarmed():
    """PX4's Commander switches to AUTO.MISSION and arms on MAV_CMD_MISSION_START; a refused
    arming makes it TEMPORARILY_REJECTED and leaves the mode alone. (`fly` arms PX4 only that
    way, so that PX4's auto-disarm timer does not run while PX4 still checks the mission: the
    next test sees it in the refusal's words.)"""
    from mavplan.mavlink import operations as ops
    from mavplan.mavlink.control import Commander
    from mavplan.dialect import MAV
    from mavplan.mavlink.results import MavlinkError
    from mavplan.mavlink.sim import SimConfig
    from mavplan.mavlink.sim.flight_config import FlightConfig, FlightFaults

    from mavlink_helpers import paper_mission, running_sim, vehicle_link

    from mavplan.frame import GeoPoint

    home = GeoPoint(*map(float, query_start_home(0).split(",")))  # inside the fence
    for refuse in (None, "Battery too low"):
        config = SimConfig(autopilot="px4", fly=True, speedup=20, home=home, flight=FlightConfig(
            ready_s=0.0, faults=FlightFaults(refuse_arm=refuse)))
        with running_sim(config) as (sim, url), vehicle_link(url) as link:
            assert all(r.ok for r in ops.upload(link, paper_mission("px4")))
            cmd = Commander(link, "px4")
            if refuse is None:
                cmd.command(MAV.MAV_CMD_MISSION_START, 0, 0, patience=5.0)
                cmd.wait_armed()
                assert sim.autopilot.armed and sim.autopilot.mode == "MISSION"
            else:
                with pytest.raises(MavlinkError) as caught:
                    cmd.command(MAV.MAV_CMD_MISSION_START, 0, 0, patience=1.0)
                assert caught.value.result == MAV.MAV_RESULT_TEMPORARILY_REJECTED
                assert not sim.autopilot.armed and sim.autopilot.mode == "LOITER"


def test_a_refused_arm_on_px4_ends_the_flight_with_the_reason(sim):
    s = sim("--home", query_start_home(0), "--autopilot", "px4", "--refuse-arm", "Battery too low")
    r = fly(MISSIONS / "paper.yaml", "--connect", s.url, "--query", "0")
    assert r.returncode == 5
    assert "refused MAV_CMD_MISSION_START" in r.stderr and "Battery too low" in r.stderr


def test_with_no_options_the_sim_stands_at_the_built_in_start_and_fly_flies_it(sim):
    """`mavplan sim --fly` then `mavplan fly --connect URL --json`: nothing else to give."""
    s = sim()
    r = fly("--connect", s.url, "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["ok"] and doc["kept_wingspan"] and doc["all_waypoints_reached"]
    assert "fly: planned query 0" in r.stderr  # the built-in scenario's first query, from where the sim stands
    assert "FENCE_MARGIN is 2 m, within the fence's margin of 2 m" in r.stderr


def test_the_sim_stands_at_its_scenario_first_start(tmp_path):
    from mavplan.commands.sim import BUILTIN_START, scenario_start

    start = query_start_home(0)  # computed from the scenario through pyproj
    assert ",".join(f"{v:.7f}" for v in BUILTIN_START[:2]) == ",".join(start.split(",")[:2])
    assert BUILTIN_START[2] == float(start.split(",")[2])
    city = scenario_start(str(MISSIONS / "city.yaml"))
    want = query_start_home(0, load_scenario(MISSIONS / "city.yaml")).split(",")
    assert (f"{city.lat:.7f}", f"{city.lon:.7f}", city.alt) == (want[0], want[1], float(want[2]))
    s = SimProcess("--scenario", MISSIONS / "city.yaml", "--duration", "1")
    try:
        line = s.proc.stderr.readline()
    finally:
        s.stop()
    assert f"home {want[0]},{want[1]}" in line
    bad = subprocess.run([sys.executable, "-m", "mavplan", "sim", "--listen", "udpin:127.0.0.1:0", "--scenario",
                          tmp_path / "missing.yaml"], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1 and "missing.yaml" in bad.stderr


def test_a_vehicle_that_sends_no_gps_is_told_apart_from_one_without_a_fix():
    """`mavplan sim` without --fly sends no GPS_RAW_INT: fly says so (and gives up after 30 s)
    instead of waiting five minutes for a fix that cannot come."""
    from mavplan.dialect import MAV
    from mavplan.mavlink.control import Telemetry

    t = Telemetry(1, 1)
    assert "sends no GPS_RAW_INT" in t.waiting_for("ardupilot") and "without --fly" in t.waiting_for("px4")
    gps = MAV.MAVLink_gps_raw_int_message(0, 1, 0, 0, 0, 65535, 65535, 65535, 65535, 0)
    gps.pack(MAV.MAVLink(None, srcSystem=1, srcComponent=1))  # from the vehicle
    t(gps, 0.0)
    assert t.waiting_for("ardupilot") == "a 3D GPS fix (fix type 1, 0 satellites)"


FIELD_E = Path(__file__).resolve().parent.parent / "benchmarks" / "data" / "plane_maps_unseen" / "plane-field-e.yaml"


def test_sim_home_takes_a_yaw_as_ardupilot_sitl_does():
    from mavplan.commands.sim import home_spec

    point, yaw = home_spec("-35.3614593,149.1657871,584,74")
    assert (point.lat, point.lon, point.alt, yaw) == (-35.3614593, 149.1657871, 584.0, 74.0)
    assert home_spec("-35.36,149.16,584")[1] is None
    assert home_spec("-35.36,149.16,584,-90")[1] == 270.0  # a compass bearing, 0 to 360
    for bad in ("-35.36,149.16,584,east", "-35.36,149.16,584,nan", "-35.36,149.16,584,1,2"):
        with pytest.raises(Exception, match="LAT,LON,ALT\\[,YAW\\]"):
            home_spec(bad)


def test_a_plane_facing_the_yaw_fly_suggests_flies_the_field_whose_climb_out_east_is_blocked(sim):
    """plane-field-e: the simulated plane faces east by default, where its climb-out leaves the free
    space; `fly` refuses with a --home whose yaw follows the first leg, and from there it flies."""
    from mavplan.fly.flight_plan import start_as_home

    field = load_scenario(FIELD_E)
    home = start_as_home(field, field.queries[0])
    refused = fly(FIELD_E, "--connect", sim("--frame", "plane", "--home", home).url, "--planner", "visibility",
                  "--query", "all")
    assert refused.returncode == 2 and "the vehicle heads 90 degrees" in refused.stderr
    suggested = refused.stderr.split("--home ")[-1].split(")")[0]
    assert suggested.startswith(home + ",") and suggested != home + ",90"
    flown = fly(FIELD_E, "--connect", sim("--frame", "plane", "--home", suggested).url, "--planner", "visibility",
                "--query", "all")
    yaw = suggested.split(",")[-1]
    assert flown.returncode == 0, flown.stderr[-2000:]
    assert f"climbing out on {yaw} degrees" in flown.stderr + flown.stdout
