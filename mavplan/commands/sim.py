"""`mavplan sim`: a simulated vehicle that speaks MAVLink like PX4 or ArduPilot, with faults."""

from __future__ import annotations

import argparse
import math

from mavplan.commands.arg_types import item_seq, mavlink_id, number, positive_seconds, probability

latency_ms = number(float, 0, 60_000, "a latency in milliseconds", " ms")
baud_rate = number(int, 0, 10_000_000, "a baud rate")


def reject_spec(text: str) -> tuple[int, int]:
    """``NO_SPACE@3`` (or ``MAV_MISSION_NO_SPACE@3``, or ``4@3``) -> (seq 3, result 4)."""
    from mavplan.dialect import MAV

    name, sep, seq = text.partition("@")
    if not sep:
        raise argparse.ArgumentTypeError(f"expected RESULT@SEQ, e.g. NO_SPACE@3, got {text!r}")
    results = {e.name.replace("MAV_MISSION_", ""): v for v, e in MAV.enums["MAV_MISSION_RESULT"].items()
               if not e.name.endswith("ENUM_END")}
    key = name.strip().upper().replace("MAV_MISSION_", "")
    if key.isdigit() and int(key) in results.values():
        code = int(key)
    elif key in results:
        code = results[key]
    else:
        raise argparse.ArgumentTypeError(f"unknown MAV_MISSION_RESULT {name!r} (one of {', '.join(results)})")
    if code == MAV.MAV_MISSION_ACCEPTED:
        raise argparse.ArgumentTypeError("ACCEPTED is not a rejection")
    return item_seq(seq), code


def drift_spec(text: str) -> tuple[int, float]:
    seq, sep, metres = text.partition(":")
    try:
        value = (int(seq), float(metres))
    except ValueError:
        value = None
    if not sep or value is None or value[0] < 0 or not 0 < abs(value[1]) < 10000:
        raise argparse.ArgumentTypeError(f"expected SEQ:METRES, e.g. 5:20, got {text!r}")
    return value


def home_spec(text: str):
    """``LAT,LON,ALT`` or ``LAT,LON,ALT,YAW`` (as ArduPilot SITL's --home; YAW a compass bearing in
    degrees, the way the vehicle faces) -> (GeoPoint, yaw or None)."""
    from mavplan.frame import GeoPoint

    parts = text.split(",")
    try:
        values = [float(p) for p in parts] if len(parts) in (3, 4) else []
    except ValueError:
        values = []
    if not values or not (-90 <= values[0] <= 90 and -180 <= values[1] <= 180 and -1000 < values[2] < 10000) \
            or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"expected LAT,LON,ALT[,YAW] (degrees, metres AMSL, a compass bearing in "
                                         f"degrees), got {text!r}")
    yaw = values[3] % 360.0 if len(values) == 4 else None
    return GeoPoint(*values[:3]), yaw


# Where the simulated vehicle stands by default: the start of the built-in scenario's query 0
# (missions/paper.yaml, (10, 90) m from its origin), as LAT, LON, ALT AMSL; written out so that
# the command starts without pyproj, and checked against the scenario by the tests.
BUILTIN_START = (-35.3624508, 149.165347, 584.0)
DEFAULT_YAW = 90.0  # the way the simulated vehicle faces without a YAW: east


def scenario_start(path: str | None):
    """The home a vehicle for ``path`` stands at: its first query's start (without queries: its
    first survey's start, else a point of its polygon), on the ground at the origin's altitude
    (mavplan.fly.plan.start_as_home); the built-in scenario's without a path."""
    from mavplan.frame import GeoPoint

    if path is None:
        return GeoPoint(*BUILTIN_START)
    import numpy as np

    from mavplan.scenario.files import load_scenario

    scenario = load_scenario(path)
    if scenario.queries:
        start = scenario.queries[0].start
    else:
        survey = scenario.surveys[0]
        start = survey.start if survey.start is not None else survey.polygon_shape.representative_point().coords[0]
    lat, lon = scenario.frame.to_geodetic(np.asarray(start, float))
    return GeoPoint(round(float(lat), 7), round(float(lon), 7), scenario.origin.alt)


def fleet_size(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = 0
    if not 1 <= n <= 250:
        raise argparse.ArgumentTypeError(f"expected a number of vehicles, 1 to 250, got {text!r}")
    return n


def fleet_homes(path: str | None, n: int):
    """Where each of ``n`` vehicles stands: its fleet member's first start (in the scenario's
    fleet order), else the scenario's queries' starts in order."""
    import numpy as np

    from mavplan.errors import MavplanError
    from mavplan.frame import GeoPoint
    from mavplan.scenario.files import load_scenario

    if path is None:
        raise MavplanError("--vehicles: give --scenario FILE, whose starts the vehicles stand at")
    scenario = load_scenario(path)
    starts = [scenario.queries[m.queries[0]].start for m in scenario.fleet] or [q.start for q in scenario.queries]
    if len(starts) < n:
        raise MavplanError(f"--vehicles {n}: {path} has only {len(starts)} starts to stand the vehicles at")
    out = []
    for xy in starts[:n]:
        lat, lon = scenario.frame.to_geodetic(np.asarray(xy, float))
        out.append(GeoPoint(round(float(lat), 7), round(float(lon), 7), scenario.origin.alt))
    return out


def register(sub) -> None:
    p = sub.add_parser(
        "sim", help="run a simulated vehicle that serves the MAVLink mission protocol like PX4 or ArduPilot",
        description="A MAVLink vehicle on --listen: it heartbeats once a second and serves uploads, downloads "
                    "and clears of missions, fences and rally points the way the chosen autopilot does, "
                    "including its faults. Every fault is reproducible from --seed. Stop it with Ctrl-C.")
    p.add_argument("--listen", required=True, metavar="URL", action="append",
                   help="pymavlink connection string to serve on: udpin:HOST:PORT (answers whoever speaks first), "
                        "tcpin:HOST:PORT, udpout:HOST:PORT; repeated, one vehicle on each (a fleet, on one clock)")
    p.add_argument("--vehicles", type=fleet_size, default=None, metavar="N",
                   help="a fleet of N vehicles on one clock: on --listen's port and the N - 1 after it, system ids "
                        "--sysid and up, standing at the first starts of --scenario's fleet (else of its queries)")
    p.add_argument("--autopilot", choices=("ardupilot", "px4"), default="ardupilot",
                   help="whose behaviour on the wire to follow (default: ardupilot)")
    p.add_argument("--sysid", type=mavlink_id, default=1, help="its MAVLink system id (default: 1)")
    p.add_argument("--capacity", type=item_seq, default=None, metavar="N",
                   help="mission items it stores (default: ArduPilot SITL's 650, PX4 SITL's 65534)")
    p.add_argument("--frame", choices=("copter", "plane"), default="copter", help="airframe (default: copter)")
    p.add_argument("--home", type=home_spec, default=None, metavar="LAT,LON,ALT[,YAW]",
                   help="home position, and the compass bearing the vehicle faces there (default: the first "
                        "query's start of --scenario, else of the built-in paper scenario: %s; facing %g "
                        "degrees)" % (",".join(f"{v:g}" for v in BUILTIN_START), DEFAULT_YAW))
    p.add_argument("--scenario", default=None, metavar="FILE",
                   help="stand at this scenario's first query's start (unless --home is given), so that "
                        "`mavplan fly FILE` flies from there")
    p.add_argument("--speedup", type=positive_seconds, default=1.0, metavar="N",
                   help="simulation time runs N times faster than the wall clock (default: 1)")
    f = p.add_argument_group("flying (with --fly)")
    f.add_argument("--fly", action="store_true",
                   help="also answer commands (modes, arming, mission start) and fly the uploaded mission")
    f.add_argument("--refuse-arm", default=None, metavar="REASON", help="refuse every arming, saying REASON")
    f.add_argument("--vanish-after", type=positive_seconds, default=None, metavar="S",
                   help="go silent S seconds (simulation time) after arming: a link lost in flight")
    f.add_argument("--drift", type=drift_spec, default=None, metavar="SEQ:M",
                   help="when it starts mission item SEQ, be blown M metres to the left of its course")
    f.add_argument("--ready-after", type=float, default=4.0, metavar="S",
                   help="GPS fix and pre-arm checks pass S seconds after boot (default: 4)")
    g = p.add_argument_group("faults (both directions)")
    g.add_argument("--drop", type=probability, default=0.0, metavar="P", help="lose each message with probability P")
    g.add_argument("--duplicate", type=probability, default=0.0, metavar="P", help="deliver a message twice")
    g.add_argument("--reorder", type=probability, default=0.0, metavar="P",
                   help="hold a message back behind the next one")
    g.add_argument("--delay-ms", type=float, default=0.0, metavar="M", help="deliver every message M ms late")
    r = p.add_argument_group("radio link (after the faults; a SiK radio: --latency 65 --baud 57600)")
    r.add_argument("--latency", type=latency_ms, default=0.0, metavar="MS",
                   help="one-way latency of a telemetry radio, after its serialiser (default: 0)")
    r.add_argument("--baud", type=baud_rate, default=0, metavar="N",
                   help="serial rate of the radio, 10 bits a byte, one serialiser per direction, so bytes queue "
                        "(default: 0, no radio)")
    r.add_argument("--link-loss", type=probability, default=0.0, metavar="P", dest="link_loss",
                   help="lose each whole frame on the radio with probability P, each direction (default: 0)")
    g.add_argument("--reject", type=reject_spec, action="append", default=[], metavar="RESULT@SEQ",
                   help="answer upload item SEQ with MISSION_ACK RESULT, e.g. NO_SPACE@3 (repeatable)")
    g.add_argument("--stall-at", type=item_seq, default=None, metavar="SEQ",
                   help="stop taking part in the first upload that reaches item SEQ")
    g.add_argument("--vanish-at", type=item_seq, default=None, metavar="SEQ",
                   help="go silent (no heartbeat, nothing) when an upload reaches item SEQ")
    g.add_argument("--corrupt-at", type=item_seq, default=None, metavar="SEQ",
                   help="store upload item SEQ with its latitude 1e-5 degrees off, as a faulty vehicle would "
                        "(a verifying download then differs)")
    g.add_argument("--seed", type=int, default=0, metavar="S", help="random seed for the faults (default: 0)")
    g.add_argument("--signing-key", default=None, metavar="HEX|FILE",
                   help="require MAVLink 2 signing with this key, and sign what it sends")
    p.add_argument("--duration", type=positive_seconds, default=None, metavar="S",
                   help="stop after S seconds (default: run until interrupted)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from mavplan.commands.mavlink_common import info
    from mavplan.errors import MavplanError
    from mavplan.mavlink.radio import RadioLink
    from mavplan.mavlink.server import TransferFaults
    from mavplan.mavlink.signing import parse_key
    from mavplan.mavlink.sim import LinkFaults, SimConfig, SimVehicle
    from mavplan.mavlink.sim.flight_config import FlightConfig, FlightFaults

    try:
        faults = LinkFaults(args.drop, args.duplicate, args.reorder, args.delay_ms)
        radio = RadioLink(args.latency, args.baud, args.link_loss)
    except ValueError as exc:
        raise MavplanError(str(exc)) from None
    key = parse_key(args.signing_key) if args.signing_key is not None else None
    if len(args.listen) > 1 or (args.vehicles or 1) > 1:
        return _fleet(args, faults, radio, key)
    args.listen = args.listen[0]
    home, yaw = args.home or (scenario_start(args.scenario), None)
    yaw = DEFAULT_YAW if yaw is None else yaw
    config = SimConfig(autopilot=args.autopilot, sysid=args.sysid, capacity=args.capacity, link=faults, radio=radio,
                       transfer=TransferFaults(reject=dict(args.reject), stall_at=args.stall_at,
                                               vanish_at=args.vanish_at, corrupt_at=args.corrupt_at),
                       signing_key=key, seed=args.seed, speedup=args.speedup, home=home,
                       plane=args.frame == "plane", fly=args.fly,
                       flight=FlightConfig(plane=args.frame == "plane", ready_s=max(args.ready_after, 0.0), heading_deg=yaw,
                                           faults=FlightFaults(refuse_arm=args.refuse_arm,
                                                               vanish_after_s=args.vanish_after, drift=args.drift)))
    try:
        sim = SimVehicle(args.listen, config)
        if args.fly:
            from mavplan.mavlink.sim.fleet import holding

            holding(sim)
    except OSError as exc:
        raise MavplanError(f"--listen {args.listen}: cannot listen there ({exc.strerror or exc})") from None
    except ValueError as exc:
        raise MavplanError(f"--listen {args.listen}: not a connection string pymavlink understands ({exc})") \
            from None
    info(f"mavplan sim: {args.autopilot} {args.frame}, system {args.sysid}, on {args.listen}, home "
         f"{home.lat:.7f},{home.lon:.7f},{home.alt:g},{yaw:g}"
         + (f", faults: drop {args.drop:g}, duplicate {args.duplicate:g}, reorder {args.reorder:g}, "
            f"delay {args.delay_ms:g} ms, seed {args.seed}" if faults.any else "")
         + (f", radio: {args.latency:g} ms, {args.baud or 'any'} baud, loss {args.link_loss:g}" if radio.active else ""))
    return _serve(sim, args.duration)


def _serve(sim, duration) -> int:
    import gc

    gc.freeze()  # this process is the vehicle: what exists now lives as long as it, out of every collection
    try:
        sim.serve(duration)
    except KeyboardInterrupt:
        pass
    finally:
        sim.stop()
    return 0


def _fleet(args: argparse.Namespace, faults, radio, key) -> int:
    """Several vehicles, one clock (mavplan.mavlink.sim.fleet)."""
    from mavplan.commands.mavlink_common import info
    from mavplan.errors import MavplanError
    from mavplan.mavlink.sim import SimConfig
    from mavplan.mavlink.sim.fleet import SimFleet, fleet_configs, fleet_urls
    from mavplan.mavlink.sim.flight import FlightConfig

    if args.home is not None:
        raise MavplanError("--home: a fleet stands at its scenario's starts (--scenario); leave --home out")
    n = args.vehicles or len(args.listen)
    if len(args.listen) > 1 and args.vehicles not in (None, len(args.listen)):
        raise MavplanError(f"--vehicles {args.vehicles}: {len(args.listen)} --listen given, one per vehicle")
    try:
        urls = args.listen if len(args.listen) > 1 else fleet_urls(args.listen[0], n)
    except ValueError as exc:
        raise MavplanError(f"--listen: {exc}") from None
    if args.sysid + n - 1 > 255:
        raise MavplanError(f"--sysid {args.sysid}: {n} vehicles need system ids up to {args.sysid + n - 1}, beyond 255")
    base = SimConfig(autopilot=args.autopilot, capacity=args.capacity, link=faults, radio=radio, signing_key=key, seed=args.seed,
                     speedup=args.speedup, plane=args.frame == "plane", fly=args.fly,
                     flight=FlightConfig(plane=args.frame == "plane", ready_s=max(args.ready_after, 0.0)))
    configs = fleet_configs(base, fleet_homes(args.scenario, n), args.sysid)
    try:
        fleet = SimFleet(urls, configs)
    except OSError as exc:
        raise MavplanError(f"--listen: cannot listen there ({exc.strerror or exc})") from None
    for url, c in zip(urls, configs):
        info(f"mavplan sim: {args.autopilot} {args.frame}, system {c.sysid}, on {url}, home "
             f"{c.home.lat:.7f},{c.home.lon:.7f},{c.home.alt:g}")
    return _serve(fleet, args.duration)
