"""A plane's mission on real ArduPlane 4.6 SITL: its take-off with a pitch, the approach and the
landing sequence are accepted and come back as verify expects; and `mavplan fly` flies a field
of tight turns round obstacles to a loiter and to a landing, proved on the log's own track.
Skips where MAVPLAN_SITL is not set."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mavlink_helpers import vehicle_link
from mavplan.world.worlds import Worlds
from mavplan.mavlink import operations as ops
from mavplan.mission.builder import build_mission
from mavplan.mission.model import MISSION
from mavplan.mission.options import MissionOptions
from mavplan.dialect import MAV
from mavplan.mavlink.verify import compare
from mavplan.planning.queries import plan_queries
from mavplan.scenario.files import load_scenario
from mavplan.world.checks import check_queries
from mavplan.world.free_space import World
from sitl_support import record, start_ardupilot

MISSIONS = Path(__file__).resolve().parent.parent / "missions"


def test_arduplane_takes_a_landing_sequence_and_gives_it_back():
    scenario = load_scenario(MISSIONS / "city_plane.yaml")
    world = World.from_scenario(scenario)
    check_queries(world, scenario)
    r = plan_queries(scenario, Worlds(scenario, world), "voronoi", [1]).results[0]
    mission = build_mission(scenario, r.smoothed, MissionOptions(), world=r.world, query=1)
    cmds = [it.command for it in mission.mission]
    assert MAV.MAV_CMD_DO_LAND_START in cmds and cmds[-1] == MAV.MAV_CMD_NAV_LAND
    sitl = start_ardupilot("plane", speedup=5)
    try:
        with vehicle_link(sitl.url, wait=30) as link:
            assert link.vehicle.flavour == "ardupilot" and link.vehicle.is_plane
            results = ops.upload(link, mission)
            assert all(res.ok for res in results), [res.error for res in results]
            held, downs = ops.download(link)
            assert all(d.ok for d in downs)
            assert compare(mission.mission, held.mission, "ardupilot", plane=True, mission_type=MISSION) is None
            assert [it.command for it in held.mission][1:] == cmds[1:]  # seq 0 is ArduPilot's home
    finally:
        sitl.stop()


# ---------------------------------------------------------------- flights on a field of the tests' own
def _home_facing_first_leg(scenario) -> str:
    """The first query's start as --home, facing along its first leg: what fly asks for."""
    import re

    import numpy as np

    from mavplan.fly.flight_plan import FlightPlanError
    from mavplan.fly.plan import plan_flight
    from plane_maps import SITL_PLANE

    try:
        plan_flight(scenario, "visibility", [0], np.array([-1e5, -1e5]), "ardupilot", plane=True,
                    vehicle_params=SITL_PLANE)
    except FlightPlanError as exc:
        return re.search(r"--home (\S+?)\)", str(exc)).group(1)
    raise AssertionError("a vehicle far away was not refused")


def _log_window(log_dir: Path, t0: float, t1: float):
    """POS of the newest .BIN between t0 and t1 (DFReader directly): lat, lon, alt above home."""
    from pymavlink import DFReader

    log = max(log_dir.glob("*.BIN"), key=lambda p: p.stat().st_mtime)
    reader = DFReader.DFReader_binary(str(log), zero_time_base=False)
    out = []
    while True:
        m = reader.recv_match(type="POS")
        if m is None:
            break
        if t0 - 1e-6 <= m.TimeUS / 1e6 <= t1 + 1e-6:
            out.append((m.Lat, m.Lng, m.RelHomeAlt))
    return out


@pytest.mark.sitl
@pytest.mark.parametrize("end", ["loiter", "land"])
def test_arduplane_flies_tight_turns_round_obstacles_to_its_end(end, tmp_path):
    """The slalom field (tests/plane_maps.py) on ArduPlane 4.6.2 SITL at speedup 10, to a loiter
    (followed for one turn) and to a landing. The log's own track, read here with DFReader and
    shapely: the wingspan kept from every raw obstacle, nothing outside the area, the goal passed
    within 15 m, the loiter's ring or the touchdown and roll-out in the area; and fly's verdict
    agrees with it."""
    import numpy as np
    import shapely

    from plane_maps import SLALOM, write
    from sitl_support import clearance_of, fly

    path = write(tmp_path, SLALOM, "slalom")
    scenario = load_scenario(path)
    sitl = start_ardupilot("plane", speedup=10, home=_home_facing_first_leg(scenario))
    try:
        args = [path, "--connect", sitl.url, "--planner", "visibility", "--report", tmp_path / "report", "--log",
                sitl.workdir / "logs", "--json", "--wait", "30"]
        r = fly(*args, *(["--end", "land", "--restore-params"] if end == "land" else []), timeout=300)
    finally:
        sitl.stop_process()
    try:
        assert r.returncode == 0, r.stderr[-3000:]
        doc = json.loads((tmp_path / "report" / "flight.json").read_text())
        assert doc["ok"] and doc["end"]["kind"] == end
        changed = {c["name"]: c for c in doc["param_changes"]}
        assert changed["RTL_AUTOLAND"]["old"] == 0.0 and changed["RTL_AUTOLAND"]["confirmed"] == 2.0
        if doc["guidance"]["navl1_period"] != 15.0:  # SITL's own: planned for a tighter one, and set
            assert changed["NAVL1_PERIOD"]["confirmed"] == doc["guidance"]["navl1_period"]
        if end == "land":  # --restore-params
            assert doc["params_restored"] and all(r_["restored"] for r_ in doc["params_restored"])
        assert doc["fence"]["enabled"] and doc["fence"]["breaches"] == 0
        rows = _log_window(sitl.workdir / "logs", doc["track"][0][0], doc["track"][-1][0])
        assert len(rows) > 500
        lat, lon = np.array([r_[0] for r_ in rows]), np.array([r_[1] for r_ in rows])
        xy = np.asarray(scenario.frame.to_local(lat, lon))
        line = shapely.LineString(xy)
        closest = clearance_of(scenario, lat, lon)
        assert closest >= scenario.vehicle.wingspan
        assert abs(closest - doc["closest_approach_m"]) <= 0.1
        area = shapely.Polygon(scenario.area)
        assert line.difference(area).length == 0.0 and doc["area"]["outside_area_m"] == 0.0
        assert line.distance(shapely.Point(scenario.queries[0].goal)) <= 15.0
        if end == "loiter":
            assert doc["loiter"]["turns"] >= 0.95
            centre = shapely.Point(doc["loiter"]["centre"])
            r_max = max(np.hypot(*(xy[-200:] - np.asarray(doc["loiter"]["centre"])).T))
            assert area.contains(centre.buffer(r_max))
        else:
            alt = np.array([r_[2] for r_ in rows])
            assert doc["landing"]["touched_down"] and doc["landing"]["in_area"]
            ground = np.flatnonzero(alt < 0.3)
            assert len(ground) and area.contains(shapely.LineString(xy[ground[-1] - 1:]).buffer(0.01).centroid)
            stop = xy[-1]
            assert area.contains(shapely.Point(stop)) and np.hypot(*(stop - doc["landing"]["stop_xy"])) < 0.5
        record(f"arduplane-slalom/{end}", doc)
    finally:
        sitl.stop()
