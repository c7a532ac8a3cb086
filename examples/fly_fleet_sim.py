"""Plan and fly a fleet of three together on mavplan's simulated vehicles, then check the report.

    python examples/fly_fleet_sim.py [--scenario missions/fleet.yaml] [--out DIR] [--late SECONDS]

The vehicles (the same as `mavplan sim --fly --vehicles 3`) run in this process on one clock
at speedup 10, each at its fleet member's first start. ``--late S`` makes the first vehicle
through the shared stretch S seconds late at its first waypoint: the coordinator then holds
the vehicle due after it at its gate until it has passed. Exit status 0 when every vehicle
flew its queries, kept the wingspan from every obstacle, and every pair kept the separation.

With SITL instead, connect one link per vehicle (ArduCopter: `run-sitl copter DIR --instance I
--sysid S --home ...`, tcp:127.0.0.1:5760+10I) and call the same fly_fleet.
"""

import argparse
import socket
import sys

import numpy as np

from mavplan.fly.fleet import FleetOptions, fly_fleet
from mavplan.fly.fleet_plan import plan_fleet
from mavplan.fly.fleet_report import fleet_report, write_fleet_report
from mavplan.frame import GeoPoint
from mavplan.mavlink.link import connect
from mavplan.mavlink.sim import SimConfig
from mavplan.mavlink.sim.fleet import SimFleet, fleet_configs
from mavplan.planning.inputs import load_world


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default="missions/fleet.yaml")
    ap.add_argument("--out", default="out/fly_fleet_sim")
    ap.add_argument("--late", type=float, default=0.0)
    args = ap.parse_args()

    scenario, _ = load_world(args.scenario)
    homes = []
    for m in scenario.fleet:  # each vehicle stands at its first start
        lat, lon = scenario.frame.to_geodetic(np.asarray(scenario.queries[m.queries[0]].start, float))
        homes.append(GeoPoint(round(float(lat), 7), round(float(lon), 7), scenario.origin.alt))
    late = None
    if args.late > 0:  # the first through a shared stretch, behind its schedule at its first waypoint
        stands = {m.name: np.asarray(scenario.frame.to_local(h.lat, h.lon), float) for m, h in zip(scenario.fleet, homes)}
        plan = plan_fleet(scenario, "visibility", stands)
        first = plan.schedule.orders[0].first.vehicle
        items = plan.members[first].flight.mission.mission
        late = {first: {next(k for k, it in enumerate(items) if k > 0 and it.command == 16): args.late}}
        print(f"{plan.members[first].name} will be {args.late:g} s late")
    ports = [free_port() for _ in scenario.fleet]
    configs = fleet_configs(SimConfig(fly=True, speedup=10), homes, 1)
    with SimFleet([f"udpin:127.0.0.1:{p}" for p in ports], configs, late=late):
        links = {}
        try:
            for m, p in zip(scenario.fleet, ports):
                links[m.name] = connect(f"udpout:127.0.0.1:{p}")
                links[m.name].wait_vehicle(timeout=10)
            result = fly_fleet(links, scenario, FleetOptions(planner="visibility"), progress=print)
        finally:
            for link in links.values():
                link.close()
    report = fleet_report(result, scenario)
    write_fleet_report(report, result, scenario, args.out)
    for p in report["pairs"]:
        print(f"{p['pair'][0]} and {p['pair'][1]}: closest {p['closest_m']} m at {p['t']} s")
    for e in report["holds"]:
        print(f"{e['vehicle']} {'held' if e['held'] else 'let go'} at {e['t']} s: {e['why']}")
    print(f"makespan {report['makespan_s']} s: {'pass' if report['ok'] else 'FAIL'}")
    return 0 if report["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
