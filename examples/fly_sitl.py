"""Plan, upload and fly the paper scenario on ArduCopter SITL, and prove clearance from its own log.

    MAVPLAN_SITL=PATH/TO/LAUNCHER python examples/fly_sitl.py [--speedup 20] [--out DIR]

Starts ArduCopter SITL at query 0's start through a launcher (the program in $MAVPLAN_SITL,
called as ``LAUNCHER copter WORKDIR --speedup N --instance I --wipe --home LAT,LON,ALT,YAW``;
a few lines of shell round ArduPilot's `arducopter` binary do: docs/flying.md says how to get
SITL and how it is started), flies every query
with `mavplan fly`'s Python API, reads the track from the dataflash log the autopilot wrote,
and exits 0 when every waypoint was reached and the logged track kept the wingspan from every
obstacle.
"""

import argparse
import os
import shutil
import socket
import subprocess
import sys
import tempfile
from pathlib import Path

from mavplan.fly import FlyOptions, build_report, fly, write_report
from mavplan.fly.logs import read_track
from mavplan.fly.flight_plan import start_as_home
from mavplan.mavlink.link import connect
from mavplan.scenario import load_scenario


def free_instance() -> int:
    for i in range(3, 60):
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", 5760 + 10 * i)) != 0:
                return i
    raise SystemExit("no free SITL instance")


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--speedup", type=float, default=20)
    ap.add_argument("--queries", default="all", help="queries to fly: 'all' or a comma-separated list (default: all)")
    ap.add_argument("--out", default="out/fly_sitl")
    args = ap.parse_args()
    launcher = os.environ.get("MAVPLAN_SITL")
    if not launcher:
        print("set MAVPLAN_SITL to an ArduPilot SITL launcher (see this script's docstring and docs/flying.md)",
              file=sys.stderr)
        return 2

    scenario = load_scenario(None)
    home = start_as_home(scenario, scenario.queries[0]) + ",0"
    workdir = Path(tempfile.mkdtemp(prefix="mavplan-example-"))
    instance = free_instance()
    sitl = subprocess.Popen([launcher, "copter", str(workdir), "--speedup", str(args.speedup), "--instance",
                             str(instance), "--wipe", "--home", home], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        link = connect(f"tcp:127.0.0.1:{5760 + 10 * instance}", timeout=20)
        link.wait_vehicle(timeout=30)
        queries = list(range(len(scenario.queries))) if args.queries == "all" else \
            [int(q) for q in args.queries.split(",")]
        result = fly(link, scenario, FlyOptions(planner="visibility", queries=queries), progress=print)
        link.close()
        report = build_report(result, scenario, read_track(workdir / "logs"), "dataflash log")
        write_report(report, scenario, result.plan.world, args.out)
    finally:
        sitl.terminate()
        sitl.wait(timeout=10)
        shutil.rmtree(workdir, ignore_errors=True)
    print(f"closest approach {report['closest_approach_m']} m (from the log), wingspan {report['wingspan_m']} m, "
          f"largest cross-track error {report['max_cross_track_m']} m: {'pass' if report['ok'] else 'FAIL'}")
    return 0 if report["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
