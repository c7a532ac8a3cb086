"""Plan a survey with mavplan's Python API, write its mission, and fly it on the simulated vehicle.

    python examples/survey.py [--out DIR] [--no-fly]

The survey of missions/survey.yaml (a field with a shed, a pylon and a pond in it, a camera with
70 % side and 75 % front overlap): its lanes round the obstacles, the camera on along them, the
.plan QGroundControl loads, the figure, and the coverage; then (unless --no-fly) the mission
flown by mavplan's simulated ArduPilot vehicle at speedup 20, standing at the survey's start, and
the ground the camera saw from the flown track. Exit status 0 when the survey covers at least
98 % of its free part and the flight kept the wingspan from every obstacle.
"""

import argparse
import socket
import sys
from pathlib import Path

from mavplan.atomic import write_text
from mavplan.figures.survey import survey_figure
from mavplan.formats.survey import survey_texts
from mavplan.mission.survey import build_survey_mission
from mavplan.planning.survey import plan_survey
from mavplan.scenario import load_scenario
from mavplan.scenario.files import builtin_scenario_path


def fly_it(scenario, out: Path) -> bool:
    from mavplan.fly import FlyOptions, build_report, fly, write_report
    from mavplan.fly.survey import survey_report
    from mavplan.frame import GeoPoint
    from mavplan.mavlink.link import connect
    from mavplan.mavlink.sim import SimConfig, SimVehicle

    lat, lon = scenario.frame.to_geodetic(scenario.surveys[0].start)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:  # a free port for the vehicle
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    vehicle = SimVehicle(f"udpin:127.0.0.1:{port}", SimConfig(autopilot="ardupilot", fly=True, speedup=20,
                                                              home=GeoPoint(float(lat), float(lon),
                                                                            scenario.origin.alt))).start()
    try:
        link = connect(f"udpout:127.0.0.1:{port}")
        link.wait_vehicle(timeout=10)
        result = fly(link, scenario, FlyOptions(planner="visibility", survey=0), lambda text: None)
        link.close()
    finally:
        vehicle.stop()
    report = build_report(result, scenario)
    report["survey"] = survey_report(report, result, None)
    write_report(report, scenario, result.plan.world, out)
    seen = report["survey"]
    print(f"flown: {report['distance_m']:.0f} m, closest approach {report['closest_approach_m']:.2f} m "
          f"(wingspan {report['wingspan_m']:g} m); the camera saw {100 * seen['coverage']:.2f} % of the free part "
          f"-> {'pass' if report['ok'] else 'FAIL'}")
    return bool(report["ok"])


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="out/survey_example")
    ap.add_argument("--no-fly", action="store_true", help="plan and write the mission only")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    scenario = load_scenario(builtin_scenario_path("survey.yaml"))
    plan = plan_survey(scenario, 0)  # lanes, cells, their order, transits (visibility planner), coverage
    mission = build_survey_mission(plan)  # take-off, waypoints, the camera on each lane, RTL, fence
    for name, text in survey_texts(plan, mission, ["plan", "waypoints"]).items():
        write_text(out / name, text)
    survey_figure(plan, out / "survey0.png")
    s = plan.settings
    print(f"{len(plan.route.lanes)} lanes {s.spacing:.1f} m apart at {s.heading:.0f} degrees (GSD {s.gsd_cm:.2f} cm/px), "
          f"a photo every {s.trigger:.1f} m: {plan.photos} photos, {plan.route.length_m:.0f} m, "
          f"{len(mission.mission)} mission items; coverage {100 * plan.coverage.fraction:.2f} %, "
          f"clearance {plan.min_clearance_m:.2f} m; wrote {out}/survey0.plan")
    ok = plan.coverage.fraction >= 0.98
    if not args.no_fly:
        ok = fly_it(scenario, out) and ok
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
