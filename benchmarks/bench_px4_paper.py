"""The paper map on PX4 SIH, every query in one flight, N times: does the ULog track keep the wingspan?

Each run starts PX4 1.15 SITL with SIH (the launcher in $MAVPLAN_PX4_SITL, called as
``LAUNCHER WORKDIR --instance I --speedup N --wipe --home LAT,LON,ALT``) at query 0's start,
flies ``mavplan fly missions/paper.yaml --query all`` and reads the track from PX4's own ULog
(pyulog): PX4's estimate (vehicle_global_position) and SIH's true position
(vehicle_global_position_groundtruth). The closest approach to any raw obstacle is computed
here with shapely on the scenario's shapes, not taken from mavplan's report.

    MAVPLAN_PX4_SITL=PATH/TO/run-px4-sitl python benchmarks/bench_px4_paper.py [--runs 5] [--speedup 7]

PX4's lockstep needs about a core at speedup 7: run it on an otherwise idle machine.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from mavplan.fly.flight_plan import start_as_home  # noqa: E402
from mavplan.scenario.files import load_scenario  # noqa: E402
from sitl_support import clearance_of, start_px4  # noqa: E402  (the tests' PX4 start-up and clearance)


def one_flight(speedup: float, scenario) -> dict:
    from pyulog import ULog

    sitl = start_px4(speedup=speedup, home=start_as_home(scenario, scenario.queries[0]), ulog=True)
    try:
        t = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "mavplan", "fly", "--connect", sitl.url, "--planner", "visibility",
                            "--query", "all", "--log", str(sitl.workdir / "log"), "--json", "--wait", "120"],
                           capture_output=True, text=True, timeout=900)
        wall = time.perf_counter() - t
        doc = json.loads(r.stdout) if r.stdout.strip() else {}
        out = {"exit": r.returncode, "wall_s": wall, "report_closest_m": doc.get("closest_approach_m"),
               "error": None if r.returncode == 0 else (r.stderr.strip().splitlines() or [""])[-1],
               "ulog_closest_m": None, "truth_closest_m": None}
        logs = sorted((sitl.workdir / "log").rglob("*.ulg"), key=lambda p: p.stat().st_mtime)
        for topic, key in (("vehicle_global_position", "ulog_closest_m"),
                           ("vehicle_global_position_groundtruth", "truth_closest_m")):
            if not logs:
                break
            try:
                g = ULog(str(logs[-1]), [topic]).data_list[0]
            except (IndexError, ValueError):
                continue
            keep = (g.data["alt"] - g.data["alt"][0]) >= 0.5
            out[key] = clearance_of(scenario, g.data["lat"][keep], g.data["lon"][keep])
        return out
    finally:
        sitl.stop()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--speedup", type=float, default=7)
    args = ap.parse_args()
    if not os.environ.get("MAVPLAN_PX4_SITL"):
        print("set MAVPLAN_PX4_SITL to a PX4 SIH launcher (see this script's docstring)", file=sys.stderr)
        return 2
    scenario = load_scenario(None)
    wingspan = scenario.vehicle.wingspan
    kept = 0
    for k in range(args.runs):
        r = one_flight(args.speedup, scenario)
        ok = r["exit"] == 0 and r["ulog_closest_m"] is not None and r["ulog_closest_m"] >= wingspan
        kept += ok
        truth = "n/a" if r["truth_closest_m"] is None else f"{r['truth_closest_m']:.2f} m"
        track = "n/a" if r["ulog_closest_m"] is None else f"{r['ulog_closest_m']:.2f} m"
        print(f"run {k + 1}: exit {r['exit']}, closest approach on the ULog track {track} "
              f"(report {r['report_closest_m']}), in truth {truth}, {r['wall_s']:.0f} s: "
              f"{'kept' if ok else 'NOT kept'} the {wingspan:g} m wingspan" + (f"; {r['error']}" if r["error"] else ""),
              flush=True)
    print(f"{kept} of {args.runs} runs kept the wingspan on PX4's ULog track")
    return 0 if kept == args.runs else 1


if __name__ == "__main__":
    sys.exit(main())
