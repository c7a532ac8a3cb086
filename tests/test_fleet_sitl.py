"""A fleet of three on real ArduCopter 4.6.2 SITL: one `mavplan fly` with a --connect and a
--log per vehicle, each SITL with its own system id at its first start.

The SITLs run at speedup 2, each on its own simulated clock: the report puts the tracks on
the ground's clock, and the test checks that the three clocks ran at one rate (within 1 %), so
that the flights were simultaneous in truth. The pairs are judged on each vehicle's own log
(mapped to the ground's clock by the report); each track's clearance and goals are checked
here on the logs, with shapely on the scenario's own shapes. (The bars are measured at
speedup 1 by benchmarks/fleet_sitl.py and check_fleet_flight.py.)"""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from mavplan.scenario.files import load_scenario

from sitl_support import clearance_of, fly, start_ardupilot
from test_fleet_sim import SMALL
from test_fly_sitl import dataflash_positions

SPEEDUP = 2


@pytest.fixture
def fleet_file(tmp_path):
    doc = json.loads(json.dumps(SMALL))
    doc["obstacles"] = [{"circle": {"center": [16, 44], "radius": 4}}]
    for k, m in enumerate(doc["fleet"]):
        m["sysid"] = k + 1
    path = tmp_path / "fleet.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def test_three_arducopters_fly_together_and_their_logs_keep_apart(fleet_file, tmp_path):
    scenario = load_scenario(fleet_file)
    sitls = {}
    try:
        for m in scenario.fleet:
            lat, lon = scenario.frame.to_geodetic(np.asarray(scenario.queries[m.queries[0]].start, float))
            sitls[m.name] = start_ardupilot("copter", speedup=SPEEDUP, home=f"{float(lat):.7f},{float(lon):.7f},584,0",
                                            sysid=m.sysid)
        args = [fleet_file, "--planner", "visibility", "--report", tmp_path / "report", "--json", "--wait", "30"]
        for name, sitl in sitls.items():
            args += ["--connect", f"{name}={sitl.url}", "--log", f"{name}={sitl.workdir / 'logs'}"]
        r = fly(*args, timeout=600)
        for sitl in sitls.values():
            sitl.stop_process()
        assert r.returncode == 0, r.stderr[-3000:]
        doc = json.loads((tmp_path / "report" / "fleet.json").read_text())
        assert doc["ok"] and doc["separation_held"] and doc["clocks"]["together"], doc["clocks"]
        assert all(src.startswith("log ") for src in doc["track_sources"].values())
        assert min(p["closest_m"] for p in doc["pairs"]) >= scenario.separation.horizontal_m
        for m in scenario.fleet:
            log = max((sitls[m.name].workdir / "logs").glob("*.BIN"), key=lambda p: p.stat().st_mtime)
            lat, lon = dataflash_positions(log, 0.0, 1e9)  # a fresh SITL: its log holds this flight alone
            assert len(lat) > 50
            assert clearance_of(scenario, lat, lon) >= m.vehicle.wingspan
            xy = np.asarray(scenario.frame.to_local(np.asarray(lat), np.asarray(lon))).reshape(-1, 2)
            goal = np.asarray(scenario.queries[m.queries[0]].goal, float)
            assert np.min(np.hypot(*(xy - goal).T)) <= 3.0
    finally:
        for sitl in sitls.values():
            sitl.stop()
