"""A fleet flown on mavplan's simulated vehicles (one clock for all): the Python API, the
run-time holds when a vehicle falls behind its schedule, the refusal of two vehicles with one
system id, and `mavplan sim --vehicles` with `mavplan fly --connect NAME=URL` as a user runs them."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mavplan.cli import main
from mavplan.errors import MavplanError
from mavplan.fly.fleet import FleetOptions, fly_fleet
from mavplan.fly.fleet_plan import plan_fleet
from mavplan.fly.fleet_report import fleet_report, write_fleet_report
from mavplan.frame import GeoPoint
from mavplan.mavlink.link import connect
from mavplan.mavlink.sim import SimConfig
from mavplan.mavlink.sim.fleet import SimFleet, fleet_configs
from mavplan.mavlink.sim.flight import FlightConfig
from mavplan.planning.inputs import load_world

MISSIONS = Path(__file__).resolve().parent.parent / "missions"
# One process flies three simulated vehicles and follows them: at speedup 20 on two busy cores
# its loop falls behind the simulation's clock, and the vehicles with it.
SPEEDUP = 10
SMALL = {  # three straight lines crossing in the middle of a 60 m square, flown low
    "name": "small-cross", "origin": {"lat": -35.363262, "lon": 149.165237, "alt": 584.0},
    "area": [[0, 0], [60, 0], [60, 60], [0, 60]], "vehicle": {"wingspan": 1.0, "altitude": 6.0, "speed": 5.0},
    "queries": [{"start": [5, 30], "goal": [55, 30]}, {"start": [30, 5], "goal": [30, 55]},
                {"start": [8, 8], "goal": [52, 52]}],
    "mission": {"end": "land"},
    "fleet": [{"name": "alpha", "queries": [0]}, {"name": "bravo", "queries": [1]}, {"name": "charlie", "queries": [2]}],
}


def free_ports(n: int) -> list[int]:
    socks = []
    for _ in range(n):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1", 0))
        socks.append(s)
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


def homes(scenario) -> list[GeoPoint]:
    out = []
    for m in scenario.fleet:
        lat, lon = scenario.frame.to_geodetic(np.asarray(scenario.queries[m.queries[0]].start, float))
        out.append(GeoPoint(round(float(lat), 7), round(float(lon), 7), scenario.origin.alt))
    return out


def fly_on_sim(scenario, late=None, sysids=None):
    ports = free_ports(len(scenario.fleet))
    base = SimConfig(fly=True, speedup=SPEEDUP, flight=FlightConfig(ready_s=2.0))
    configs = fleet_configs(base, homes(scenario), 1)
    if sysids is not None:
        configs = [c.__class__(**{**c.__dict__, "sysid": s}) for c, s in zip(configs, sysids)]
    with SimFleet([f"udpin:127.0.0.1:{p}" for p in ports], configs, late=late):
        links = {}
        try:
            for m, p in zip(scenario.fleet, ports):
                links[m.name] = connect(f"udpout:127.0.0.1:{p}")
                links[m.name].wait_vehicle(timeout=10)
            return fly_fleet(links, scenario, FleetOptions(planner="visibility"))
        finally:
            for link in links.values():
                link.close()


@pytest.fixture(scope="module")
def small_file(tmp_path_factory):
    import yaml

    path = tmp_path_factory.mktemp("fleet") / "small.yaml"
    path.write_text(yaml.safe_dump(SMALL))
    return path


@pytest.fixture(scope="module")
def fleet_scenario(small_file):
    return load_world(small_file)[0]


def test_a_fleet_flies_together_and_keeps_apart(fleet_scenario, tmp_path):
    result = fly_on_sim(fleet_scenario)
    assert result.flown, result.error
    report = fleet_report(result, fleet_scenario)
    assert report["ok"] and report["separation_held"] and report["clocks"]["together"]
    assert {tuple(p["pair"]) for p in report["pairs"]} == {("alpha", "bravo"), ("alpha", "charlie"),
                                                           ("bravo", "charlie")}
    assert min(p["closest_m"] for p in report["pairs"]) >= 5.0
    assert all(v["all_waypoints_reached"] and v["kept_wingspan"] for v in report["vehicles"].values())
    planned = report["planned"]
    assert planned["min_separation_m"] >= 5.0 and any(f["holds"] for f in planned["fleet"])
    written = write_fleet_report(report, result, fleet_scenario, tmp_path)
    assert (tmp_path / "fleet.json").exists() and (tmp_path / "alpha" / "flight.json").exists()
    assert (tmp_path / "fleet.png") in written


def test_a_vehicle_behind_its_schedule_holds_the_one_after_it_at_run_time(fleet_scenario):
    # the first through the middle, made 10 s late at its first waypoint: the vehicle due after
    # it must be held at its gate until it has passed, which the mission's own holds do not do
    stands = {m.name: np.asarray(fleet_scenario.frame.to_local(h.lat, h.lon), float)
              for m, h in zip(fleet_scenario.fleet, homes(fleet_scenario))}
    plan = plan_fleet(fleet_scenario, "visibility", stands)
    first = plan.schedule.orders[0].first.vehicle
    name = plan.members[first].name
    mission = plan.members[first].flight.mission
    seq = next(k for k, it in enumerate(mission.mission) if k > 0 and it.command == 16)
    result = fly_on_sim(fleet_scenario, late={first: {seq: 10.0}})
    assert result.flown, (result.error, [e.__dict__ for e in result.events])
    assert [(o.first.vehicle, o.second.vehicle) for o in result.plan.schedule.orders] == \
        [(o.first.vehicle, o.second.vehicle) for o in plan.schedule.orders]
    report = fleet_report(result, fleet_scenario)
    holds = [e for e in report["holds"] if e["held"]]
    assert holds and all(e["vehicle"] != name for e in holds)
    assert any(name in e["why"] for e in holds)
    assert report["separation_held"], report["pairs"]
    assert {e["vehicle"] for e in report["holds"] if not e["held"]} == {e["vehicle"] for e in holds}  # let go


def test_two_vehicles_with_one_system_id_are_refused(fleet_scenario):
    with pytest.raises(MavplanError) as info:
        fly_on_sim(fleet_scenario, sysids=[1, 2, 2])
    assert "SYSID_THISMAV" in str(info.value) or "answers as system" in str(info.value)


def test_fly_names_each_vehicle_of_the_fleet(capsys):
    path = str(MISSIONS / "fleet.yaml")
    assert main(["fly", path, "--connect", "alpha=udpout:127.0.0.1:9", "--connect", "bravo=udpout:127.0.0.1:9"]) == 2
    assert "no --connect for charlie" in capsys.readouterr().err
    assert main(["fly", path, "--connect", "delta=udpout:127.0.0.1:9"]) == 2
    assert "has no vehicle 'delta'" in capsys.readouterr().err
    assert main(["fly", path, "--connect", "udpout:127.0.0.1:9"]) == 2
    assert "NAME=VALUE" in capsys.readouterr().err


def test_sim_serves_a_fleet_that_fly_flies_from_the_command_line(small_file, tmp_path):
    port = free_ports(1)[0]
    ports = [port, port + 1, port + 2]
    sim = subprocess.Popen([sys.executable, "-m", "mavplan", "sim", "--fly", "--vehicles", "3", "--scenario",
                            str(small_file), "--listen", f"udpin:127.0.0.1:{port}", "--speedup",
                            str(SPEEDUP), "--duration", "120", "--ready-after", "2"], stderr=subprocess.PIPE,
                           text=True)
    try:
        r = subprocess.run([sys.executable, "-m", "mavplan", "fly", str(small_file), "--planner",
                            "visibility", "--report", str(tmp_path), "--json"]
                           + [a for n, p in zip(("alpha", "bravo", "charlie"), ports)
                              for a in ("--connect", f"{n}=udpout:127.0.0.1:{p}")],
                           capture_output=True, text=True, timeout=120)
    finally:
        sim.terminate()
        sim.wait(timeout=10)
    assert r.returncode == 0, r.stderr[-3000:]
    doc = json.loads(r.stdout)
    assert doc["ok"] and len(doc["pairs"]) == 3
    assert "alpha and bravo: closest" in r.stderr
    saved = json.loads((tmp_path / "fleet.json").read_text())
    assert set(saved["vehicles"]) == {"alpha", "bravo", "charlie"}
