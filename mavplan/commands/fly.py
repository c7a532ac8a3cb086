"""`mavplan fly`: plan from where the vehicle stands, upload, arm, fly every chosen query, and
report whether the flown track kept the wingspan from every obstacle."""

from __future__ import annotations

import argparse

from mavplan.commands.arg_types import hold_seconds, metres, positive_seconds, turns
from mavplan.commands.mavlink_common import add_connection_arguments
from mavplan.commands.flags import add_mission_arguments


def register(sub) -> None:
    p = sub.add_parser(
        "fly", help="fly a scenario's queries on a vehicle (SITL or mavplan sim) and report the flown track",
        description="Wait until the vehicle at --connect can arm, plan from where it stands (a transit to each "
                    "query's start, then the query), upload mission and fence (verified), arm, fly, and follow "
                    "it to the end. Exit codes: 0 flown and cleared; 2 bad input; 3 no path; 4 no vehicle or "
                    "link lost; 5 a command or upload refused; 7 the flight was aborted (fence breach, time-out, "
                    "early disarm); 8 flown, but the track came closer than the wingspan to an obstacle.")
    p.add_argument("source", metavar="SCENARIO|RESULT", nargs="?", default=None,
                   help="a scenario file, or a result.json of mavplan plan (default: the built-in paper scenario)")
    p.add_argument("--planner", default=None, help="planner (default: prm, or the result's first planner)")
    p.add_argument("--query", default="0", help="query index, or 'all' to fly them in turn (default: 0)")
    p.add_argument("--survey", default=None, metavar="N",
                   help="fly survey N of the scenario instead of its queries (mavplan survey's lanes, from where the "
                        "vehicle stands, the camera on along the lanes); the report adds the ground the camera saw "
                        "(default planner: visibility)")
    p.add_argument("--seed", type=int, default=0, help="random seed for the planner (default: 0)")
    p.add_argument("--report", default=None, metavar="DIR",
                   help="write flight.json, track.geojson and flight.png to DIR")
    p.add_argument("--log", default=None, metavar="FILE|DIR", action="append",
                   help="take the report's track from the autopilot's own log (.BIN dataflash or .ulg; the newest "
                        "in DIR) instead of the telemetry; for a fleet, NAME=FILE|DIR once per vehicle")
    p.add_argument("--margin", type=metres, default=None, metavar="M",
                   help="plan this far beyond the wingspan, for the vehicle's tracking error (default: 0.25 m "
                        "for an ArduCopter, 1.5 m for a PX4 multicopter, 0.22 L1 distances for a plane, from "
                        "what ArduPlane was measured to fly; a start or goal within it is reached by a short "
                        "straight hop)")
    p.add_argument("--corner-hold", type=hold_seconds, default=None, metavar="S", dest="corner_hold",
                   help="stop S seconds at every corner (default: 1 s for a copter, 0 for a plane)")
    p.add_argument("--flight-timeout", type=positive_seconds, default=None, metavar="S", dest="flight_timeout",
                   help="give up after S seconds of the vehicle's time (default: twice the estimate plus a minute)")
    p.add_argument("--loiter-turns", type=turns, default=1.0, metavar="N", dest="loiter_turns",
                   help="a flight that ends circling is followed (and judged) for N turns of its loiter (default: 1)")
    p.add_argument("--restore-params", action="store_true", dest="restore_params",
                   help="after the flight, set every vehicle parameter the flight changed back to what it was "
                        "(the report lists them either way)")
    add_mission_arguments(p, with_formats=False)
    add_connection_arguments(p, with_types=False, fleet=True)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import json
    import sys

    from mavplan.commands.common import load_world
    from mavplan.planning.results import read_result_document, result_scenario_location
    from mavplan.commands.mavlink_common import info, open_vehicle, timing_from_args
    from mavplan.commands.common import choose_queries
    from mavplan.errors import MavplanError
    from mavplan.commands.flags import mission_options_from_args
    from mavplan.fly.report import build_report, write_report
    from mavplan.fly.runner import EXIT_CLEARANCE, FlyOptions
    from mavplan.fly.session import fly
    from mavplan.planners import available
    from mavplan.atomic import check_writable_dir
    from pathlib import Path

    source = Path(args.source) if args.source else None
    if source is not None and source.suffix.lower() in (".plan", ".waypoints"):
        raise MavplanError(f"{args.source}: mavplan fly needs the scenario (to plan transits and to prove "
                           "clearance); give the scenario file or the result.json of mavplan plan")
    planner = args.planner
    doc = read_result_document(source) if source is not None else None
    location = args.source
    if doc is not None:
        ref = doc.get("scenario_file")
        if not isinstance(ref, str):
            raise MavplanError(f"{args.source}: scenario_file: missing")
        location = result_scenario_location(source, ref)
        if planner is None:
            planner = next((r.get("planner") for r in doc.get("results", []) if isinstance(r, dict)), None)
    planner = planner or ("visibility" if args.survey is not None else "prm")
    if planner not in available():
        raise MavplanError(f"--planner: unknown planner {planner!r} (available: {', '.join(available())})")
    scenario, world = load_world(location)
    if scenario.fleet or any("=" in c for c in args.connect):
        if args.survey is not None:
            raise MavplanError("--survey: a fleet flies its vehicles' queries; fly a survey with one --connect "
                               "on a scenario without a fleet")
        return _fly_fleet(args, scenario, planner)
    if len(args.connect) > 1:
        raise MavplanError("--connect: one vehicle flies a scenario without a fleet: give --connect once")
    args.connect = args.connect[0]
    if args.log is not None and len(args.log) > 1:
        raise MavplanError("--log: one vehicle flies a scenario without a fleet: give --log once")
    args.log = args.log[0] if args.log else None
    if args.survey is not None:
        from mavplan.planning.survey import choose_survey

        survey = choose_survey(scenario, args.survey)
        if len(survey) != 1:
            raise MavplanError("--survey: fly one survey at a time (an index, not all)")
        queries = []
    else:
        survey = [None]
        queries = choose_queries(args.query, len(scenario.queries))
    if args.report:
        check_writable_dir(args.report, "--report")
    if args.log and not (Path(args.log).exists() or Path(args.log).parent.is_dir()):
        # the autopilot creates its log folder when it arms: its parent must exist now
        raise MavplanError(f"--log {args.log}: no such file or directory")
    options = FlyOptions(planner=planner, queries=queries, mission=mission_options_from_args(args),
                         margin=args.margin, corner_hold_s=args.corner_hold, timeout_s=args.flight_timeout,
                         timing=timing_from_args(args), seed=args.seed, loiter_turns=args.loiter_turns,
                         restore_params=args.restore_params, survey=survey[0])
    tty = sys.stderr.isatty()

    def say(text: str) -> None:
        if text.startswith("item ") and not tty:
            return  # progress lines only on a terminal
        end = "\r" if text.startswith("item ") else "\n"
        sys.stderr.write(("\r" if tty else "") + f"fly: {text}" + ("   " if tty else "") + end)
        sys.stderr.flush()

    link, vehicle = open_vehicle(args)
    try:
        result = fly(link, scenario, options, say)
    finally:
        link.close()
    track, source_name, truth = None, "telemetry", None
    if args.log:
        from mavplan.fly.logs import newest_log, read_track, read_truth

        log = newest_log(args.log)
        track, source_name, truth = read_track(log), f"log {log}", read_truth(log)
    report = build_report(result, scenario, track, source_name, truth)
    if args.survey is not None:
        from mavplan.fly.survey import survey_report

        report["survey"] = survey_report(report, result, args.log)
    if args.report and result.plan is not None:
        written = write_report(report, scenario, result.plan.world, args.report)
        info(f"wrote {', '.join(str(p) for p in written)}")
    summary = {k: v for k, v in report.items() if k not in ("track", "planned_path_xy", "statustext")}
    if args.json:
        print(json.dumps(summary), flush=True)
    if not result.ok:
        info(f"mavplan: error: flight failed: {result.error}"
             + (f"; {result.safe_action}" if result.safe_action else ""))
        return result.exit_code
    closest = report["closest_approach_m"]
    info(f"flown: {report['distance_m']:.0f} m in {report['flight_time_s']:.0f} s of vehicle time; closest approach "
         f"{closest:.2f} m (wingspan {report['wingspan_m']:g} m), largest cross-track error "
         f"{report['max_cross_track_m']:.2f} m; every waypoint reached: {report['all_waypoints_reached']}")
    true = report.get("simulator_truth")
    if true and true["closest_approach_m"] is not None:
        info(f"the simulator's true position ({true['source']}): closest approach {true['closest_approach_m']:.2f} m, "
             f"largest cross-track error {true['max_cross_track_m']:.2f} m"
             + ("" if true["kept_wingspan"] else " - closer than the wingspan"))
    seen = report.get("survey")
    if seen:
        info(f"survey {seen['survey']}: the camera saw {100 * seen['coverage']:.2f} % of the free part from the track "
             f"({seen['lanes_flown']} of {seen['lanes_planned']} lanes, camera times from the {seen['camera_on_from']}; "
             f"planned {100 * seen['planned_coverage']:.2f} %), {seen['uncovered_m2']:.0f} m2 not seen")
    for key, what in (("loiter", "loiter"), ("landing", "landing"), ("fence", "fence")):
        if report.get(key):
            info(f"{what}: " + ", ".join(f"{k} {v}" for k, v in report[key].items() if not isinstance(v, (list, dict))))
    if report.get("area") and report["area"]["outside_area_m"] == 0:
        info("the track stayed in the area")
    if not report["ok"]:
        whys = []
        if not report["all_waypoints_reached"]:
            whys.append("not every waypoint was reached")
        if not report["kept_wingspan"]:
            where = "inside" if closest < 0 else "from"
            whys.append(f"the track came {abs(closest):.2f} m {where} {report['closest_approach']['obstacle']}, "
                        "closer than the wingspan")
        whys += report.get("faults") or []
        info(f"mavplan: error: the flight does not pass: {'; '.join(whys)}")
        return EXIT_CLEARANCE
    return 0


def named(values: list[str] | None, flag: str, names: list[str], scenario_file: str, required: bool) -> dict[str, str]:
    """NAME=VALUE pairs of a repeated flag, one per fleet member (all of them when ``required``)."""
    from mavplan.errors import MavplanError

    out: dict[str, str] = {}
    for value in values or []:
        name, sep, rest = value.partition("=")
        if not sep or not rest or ":" in name or "/" in name:
            raise MavplanError(f"{flag} {value}: a fleet takes {flag} NAME=VALUE, one per vehicle ({', '.join(names)})")
        if name not in names:
            raise MavplanError(f"{flag} {value}: {scenario_file}'s fleet has no vehicle {name!r} "
                               f"(it has {', '.join(names)})")
        if name in out:
            raise MavplanError(f"{flag} {value}: {name} is given twice")
        out[name] = rest
    missing = [n for n in names if n not in out]
    if required and missing:
        raise MavplanError(f"{flag}: no {flag} for {', '.join(missing)}: a fleet flies every vehicle of its fleet: "
                           f"section, {flag} NAME=URL for each")
    return out


def _fly_fleet(args: argparse.Namespace, scenario, planner: str) -> int:
    """Every vehicle of the scenario's fleet, each on its --connect NAME=URL (mavplan.fly.fleet)."""
    import json
    import sys

    from mavplan.atomic import check_writable_dir
    from mavplan.commands.flags import mission_options_from_args
    from mavplan.commands.mavlink_common import info, timing_from_args
    from mavplan.errors import MavplanError
    from mavplan.fly.fleet import FleetOptions, fly_fleet
    from mavplan.fly.fleet_report import fleet_report, write_fleet_report
    from mavplan.fly.runner import EXIT_CLEARANCE
    from mavplan.mavlink.link import connect
    from mavplan.mavlink.signing import signing_from_args

    if not scenario.fleet:
        raise MavplanError(f"--connect {args.connect[0]}: NAME=URL is for a fleet, and {scenario.file} has no fleet: "
                           "section")
    if args.query != "0" or args.target_system is not None:
        raise MavplanError("--query, --target-system: a fleet flies the queries its fleet: section gives each "
                           "vehicle, each answering with its own system id (the fleet's sysid:)")
    names = [m.name for m in scenario.fleet]
    urls = named(args.connect, "--connect", names, scenario.file, required=True)
    logs = named(args.log, "--log", names, scenario.file, required=False)
    if args.report:
        check_writable_dir(args.report, "--report")
    signing = signing_from_args(args.signing_key, args.allow_unsigned)
    links = {}
    try:
        for m in scenario.fleet:
            link = connect(urls[m.name], source_system=args.source_system, signing=signing, timeout=args.wait)
            links[m.name] = link
            vehicle = link.wait_vehicle(args.wait, None, args.target_component)  # its system id: checked after
            info(f"{m.name}: {vehicle.describe()} on {urls[m.name]}")
        options = FleetOptions(planner=planner, mission=mission_options_from_args(args), margin=args.margin,
                               corner_hold_s=args.corner_hold, seed=args.seed, timing=timing_from_args(args),
                               restore_params=args.restore_params)
        tty = sys.stderr.isatty()
        result = fly_fleet(links, scenario, options, lambda text: (tty or " item " not in text) and info(f"fly: {text}"))
    finally:
        for link in links.values():
            link.close()
    doc = fleet_report(result, scenario, logs)
    if args.report:
        written = write_fleet_report(doc, result, scenario, args.report)
        info(f"wrote {len(written)} files to {args.report}/")
    if args.json:
        print(json.dumps({k: v for k, v in doc.items() if k != "vehicles"}), flush=True)
    for name, v in doc["vehicles"].items():
        info(f"{name}: closest approach {v['closest_approach_m']} m (wingspan {v['wingspan_m']:g} m), every waypoint "
             f"reached: {v['all_waypoints_reached']}, {v['flight_time_s'] or 0:.0f} s" + ("" if v["ok"] else " - FAILS"))
    for p in doc["pairs"]:
        info(f"{p['pair'][0]} and {p['pair'][1]}: closest {p['closest_m']} m at {p.get('t', 0):.1f} s"
             + ("" if p["held"] else f" - closer than the {scenario.separation.horizontal_m:g} m separation"))
    for e in doc["holds"]:
        info(f"{e['vehicle']} {'held' if e['held'] else 'let go'} at {e['t']:.1f} s: {e['why']}")
    if not doc["clocks"]["together"]:
        info(f"warning: the vehicles' clocks ran at different rates ({doc['clocks']['rates']}): their own times do "
             "not match; the tracks are compared on the ground's clock")
    if result.error:
        info(f"mavplan: error: the fleet's flight failed: {result.error}")
        return result.exit_code or 7
    if not doc["ok"]:
        why = [f"{p['pair'][0]} and {p['pair'][1]} came {p['closest_m']} m apart" for p in doc["pairs"] if not p["held"]]
        why += [f"{n} does not pass" for n, v in doc["vehicles"].items() if not v["ok"]]
        info(f"mavplan: error: the flight does not pass: {'; '.join(why)}")
        return EXIT_CLEARANCE
    return 0
