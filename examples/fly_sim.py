"""Plan, upload and fly the paper scenario against mavplan's simulated vehicle, then check the report.

    python examples/fly_sim.py [--autopilot ardupilot|px4] [--out DIR]

The simulated vehicle (the same one as `mavplan sim --fly`) runs in this process at speedup 20,
standing at query 0's start. Exit status 0 when every query was flown and the track kept the
wingspan from every obstacle.
"""

import argparse
import socket
import sys

from mavplan.fly import FlyOptions, build_report, fly, write_report
from mavplan.fly.flight_plan import start_as_home
from mavplan.frame import GeoPoint
from mavplan.mavlink.link import connect
from mavplan.mavlink.sim import SimConfig, SimVehicle
from mavplan.scenario import load_scenario


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--autopilot", choices=("ardupilot", "px4"), default="ardupilot")
    ap.add_argument("--queries", default="all", help="queries to fly: 'all' or a comma-separated list (default: all)")
    ap.add_argument("--out", default="out/fly_sim")
    args = ap.parse_args()

    scenario = load_scenario(None)  # the paper scenario
    lat, lon, alt = map(float, start_as_home(scenario, scenario.queries[0]).split(","))
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:  # a free port for the vehicle
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    vehicle = SimVehicle(f"udpin:127.0.0.1:{port}", SimConfig(autopilot=args.autopilot, fly=True, speedup=20,
                                                              home=GeoPoint(lat, lon, alt))).start()
    try:
        link = connect(f"udpout:127.0.0.1:{port}")
        link.wait_vehicle(timeout=10)
        queries = list(range(len(scenario.queries))) if args.queries == "all" else \
            [int(q) for q in args.queries.split(",")]
        result = fly(link, scenario, FlyOptions(planner="visibility", queries=queries), progress=print)
        link.close()
    finally:
        vehicle.stop()
    report = build_report(result, scenario)
    write_report(report, scenario, result.plan.world, args.out)
    print(f"closest approach {report['closest_approach_m']} m, wingspan {report['wingspan_m']} m, "
          f"largest cross-track error {report['max_cross_track_m']} m: {'pass' if report['ok'] else 'FAIL'}")
    return 0 if report["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
