"""`mavplan fly` on real PX4: PX4 1.15 SIH flies every query of the paper scenario. The track is
taken from PX4's own ULog (pyulog) and its clearance is checked here independently of mavplan's
report. A module of its own, so that no ArduPilot SITL of another module runs beside it: PX4's
lockstep shares the two cores with whatever else runs. Writes its figures to
$MAVPLAN_FLIGHT_FIGURES (a JSON file) when that is set."""

from __future__ import annotations

import json
from pathlib import Path

from mavplan.scenario.files import load_scenario

from mavlink_helpers import query_start_home
from sitl_support import clearance_of, fly, record, start_px4

MISSIONS = Path(__file__).resolve().parent.parent / "missions"


def test_px4_flies_every_query_and_its_ulog_keeps_the_wingspan(tmp_path):
    # Speedup 7, which keeps the PX4 tests within 3 minutes: at 10 PX4 needs a whole core, falls
    # behind its lockstep on two shared ones (sensor time-outs) and strays further from its legs.
    sitl = start_px4(speedup=7, home=query_start_home(0), ulog=True)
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
