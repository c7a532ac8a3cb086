"""What a fleet's timelines are predicted with, measured on ArduCopter 4.6.2 SITL.

    python benchmarks/fleet_calibrate.py [--instance 20] [--speedup 5] [--json FILE] [--table FILE]

Flies `mavplan fly`'s missions (corner stops, tracking margin) on a field of its own, at 3, 5
and 8 m/s and 10, 15 and 20 m up, ending with a landing or RTL, and reads each flight from
the dataflash log (POS): the position projected onto the mission's route (mavplan's
Progress) gives, for every metre of the route, when the vehicle was there. Then:

- **timing**: the kinematics (acceleration between stops, rest at each stop, take-off,
  climb and descent rates) fitted by least squares to when the vehicle reached every metre;
  what is left is the timing error, whose envelope |error| <= b0 + rate * t is the time buffer;
- **stopping**: on a second SITL at speedup 1 (the ground's latency as a fleet flight has it),
  MAV_CMD_DO_PAUSE_CONTINUE sent at speed on long legs (3, 5, 8 m/s) and just after the
  vehicle sets off from a stop; how far it runs on, fitted as latency * v + v^2 / (2 decel);
- **tracking**: how far the track strays from the route (the stretches' tolerance).

Timing flights run at --speedup (the log's time is the simulation's); the stopping flights at
speedup 1. About 8 minutes. The fitted numbers are mavplan.planning.fleet.kinematics'.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from plane_sitl import newest_bin, output_arguments, print_table, read_log, start_sitl  # noqa: E402

FIELD = {
    "name": "fleet-calibration", "origin": {"lat": -35.363262, "lon": 149.165237, "alt": 584.0},
    "area": [[0, 0], [240, 0], [240, 140], [0, 140]],
    "vehicle": {"wingspan": 1.0, "speed": 5.0, "altitude": 20.0},
    "obstacles": [{"polygon": [[60, 40], [80, 40], [80, 100], [60, 100]]},
                  {"polygon": [[150, 20], [170, 20], [170, 90], [150, 90]]},
                  {"circle": {"center": [200, 115], "radius": 8}}],
    "queries": [{"start": [20, 70], "goal": [120, 70], "speed": 5, "alt": 20, "end": "land"},
                {"start": [120, 70], "goal": [220, 50], "speed": 3, "alt": 10, "end": "rtl"},
                {"start": [120, 70], "goal": [110, 125], "speed": 8, "alt": 15, "end": "land"},
                {"start": [110, 125], "goal": [12, 125], "speed": 5, "alt": 20, "end": "land"},
                {"start": [12, 125], "goal": [12, 12], "speed": 8, "alt": 20, "end": "land"},
                {"start": [12, 12], "goal": [140, 10], "speed": 3, "alt": 10, "end": "land"}],
}
TIMING = (0, 1, 2)  # flown one after another from where the last left the vehicle
STOPPING = (3, 4, 5)  # each with a stop commanded just after it sets off, and one at speed
# fitted; the climb and descent rates are ArduCopter's defaults (WPNAV_SPEED_UP, WPNAV_SPEED_DN, LAND_SPEED)
# (on the horizontal path, where a vehicle's time decides where it is; the take-off's two parts
# are one sum there)
FITTED = ("accel", "accel_lag", "stop_dwell", "takeoff_overhead", "climb", "rtl_loiter")


def scenario():
    from mavplan.scenario.files import parse_scenario

    return parse_scenario(FIELD, label="fleet-calibration")


def home_of(sc, q: int) -> str:
    lat, lon = sc.frame.to_geodetic(np.asarray(sc.queries[q].start, float))
    return f"{float(lat):.7f},{float(lon):.7f},{sc.origin.alt:g},0"


class Stopper:
    """A fleet coordinator's stand-in: pauses the mission once just after the vehicle sets off
    from its first waypoint and once on the long leg at speed, each for ``hold`` seconds."""

    def __init__(self, sc, hold: float = 4.0):
        self.sc, self.hold = sc, hold
        self.progress = None
        self.wanted: list[tuple[str, float]] = []
        self.events: list[dict] = []
        self.paused_at: float | None = None

    def __call__(self, cmd, plan) -> None:
        from mavplan.dialect import MAV
        from mavplan.mavlink.results import MavlinkError
        from mavplan.mission.fleet_route import route_of_mission
        from mavplan.planning.fleet.progress import Progress

        if self.progress is None:
            route = route_of_mission("v", plan.mission, self.sc.frame).route
            self.progress = Progress(route)
            top = float(route.s[1])
            self.wanted = [("setting off", top + 0.3), ("at speed", top + 0.45 * (route.length - top))]
        t = cmd.telemetry
        if t.position is None:
            return
        xy = self.sc.frame.to_local(t.position.lat, t.position.lon)
        s = self.progress.update((float(xy[0]), float(xy[1]), t.position.alt_rel))
        now = t.vehicle_time()
        if self.paused_at is not None:
            if now - self.paused_at >= self.hold:
                cmd.command(MAV.MAV_CMD_DO_PAUSE_CONTINUE, 1.0)
                self.events[-1]["continued"] = now
                self.paused_at = None
            return
        if self.wanted and s >= self.wanted[0][1]:
            what, _ = self.wanted.pop(0)
            speed = math.hypot(t.position.vx, t.position.vy)
            try:
                cmd.command(MAV.MAV_CMD_DO_PAUSE_CONTINUE, 0.0)
                accepted = True
            except MavlinkError:
                accepted = False
            self.events.append({"what": what, "t": now, "s": s, "speed": speed, "accepted": accepted})
            if accepted:
                self.paused_at = now


def fly(url: str, sc, q: int, stopper: Stopper | None = None):
    """`mavplan fly`'s flight of query ``q`` from where the vehicle stands (the library's)."""
    from mavplan.fly import FlyOptions
    from mavplan.fly.session import fly as fly_it
    from mavplan.mavlink import link as links
    from mavplan.mavlink.link import connect

    links.LOST_FLOOR_S = 5.0  # a shared machine stalls SITL for seconds at times
    link = connect(url, timeout=20)
    try:
        link.wait_vehicle(timeout=30)
        return fly_it(link, sc, FlyOptions(planner="visibility", queries=[q], ready_timeout_s=900, tick=stopper),
                      lambda text: None)
    finally:
        link.close()


def flown_progress(sc, mission, armed: float, ended: float, log) -> tuple[np.ndarray, np.ndarray, np.ndarray, object]:
    """Times since arming, arc lengths on the mission's route, and distances off it, from the log."""
    from mavplan.mission.fleet_route import route_of_mission
    from mavplan.planning.fleet.progress import Progress

    track = log.between(armed, ended)
    xy = np.asarray(sc.frame.to_local(track.lat, track.lon), float).reshape(-1, 2)
    route = route_of_mission("v", mission, sc.frame).route
    progress = Progress(route)
    s, off = [], []
    for p, z in zip(xy, track.alt):
        s.append(progress.update((p[0], p[1], max(float(z), 0.0))))
        off.append(progress.off)
    return track.t - armed, np.maximum.accumulate(np.asarray(s)), np.asarray(off), route


def timing_errors(mission, sc, t_act: np.ndarray, s_act: np.ndarray, kin,
                  horizontal: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(predicted time, actual - predicted) for every metre of the route the vehicle reached
    (``horizontal``: of its horizontal path only, where its time decides where it is)."""
    from mavplan.mission.fleet_route import route_of_mission
    from mavplan.planning.fleet.timeline import timeline

    route = route_of_mission("v", mission, sc.frame, kin).route
    tl = timeline(route)
    grid = np.arange(0.5, min(route.length, float(s_act.max())) - 0.2, 1.0)
    if horizontal:
        seg = np.clip(np.searchsorted(route.s, grid, side="right") - 1, 0, len(route.vertical) - 1)
        grid = grid[~route.vertical[seg]]
        # where it rests, a vehicle wobbles a few centimetres past the point while it holds: the
        # metre after each stop says when it arrived, not when it set off
        rests = route.s[route.rest]
        before = rests[np.clip(np.searchsorted(rests, grid, side="right") - 1, 0, len(rests) - 1)]
        grid = grid[grid - before > 1.0]
    reached = np.searchsorted(s_act, grid, side="left")
    ok = reached < len(s_act)
    grid, reached = grid[ok], reached[ok]
    pred = np.array([tl.enter(g) for g in grid])
    return pred, t_act[reached] - pred


def fit(flights: list, sc, base):
    """Kinematics fitted to every flight's timing on its horizontal path (least squares)."""
    import dataclasses

    from scipy.optimize import least_squares

    def kin_of(x):
        return dataclasses.replace(base, **dict(zip(FITTED, map(float, x))))

    def residuals(x):
        kin = kin_of(x)
        return np.concatenate([timing_errors(mission, sc, t, s, kin, horizontal=True)[1] for mission, t, s in flights])

    x0 = np.array([max(getattr(base, k), 0.1) for k in FITTED])
    got = least_squares(residuals, x0, bounds=(np.full(len(x0), 0.0), np.full(len(x0), 30.0)), diff_step=1e-3)
    return kin_of(got.x)


def envelope(errors: list[tuple[np.ndarray, np.ndarray]], typical_s: float = 60.0) -> tuple[float, float]:
    """(b0, rate) with |error| <= b0 + rate * t for every point, the least b0 + rate * typical_s."""
    best = None
    for rate in np.linspace(0.0, 0.2, 201):
        b0 = max(float(np.max(np.abs(e) - rate * np.maximum(p, 0.0))) for p, e in errors)
        if best is None or b0 + rate * typical_s < best[0] + best[1] * typical_s:
            best = (b0, float(rate))
    return best


def stopping(t: np.ndarray, s: np.ndarray, armed: float, events: list[dict]) -> list[dict]:
    """How far the vehicle ran on after each stop it was told to make."""
    out = []
    for e in events:
        if not e["accepted"]:
            out.append({**e, "ran_on_m": None})
            continue
        t0, t1 = e["t"] - armed, e.get("continued", e["t"] + 5) - armed
        at = float(np.interp(t0, t, s))
        sel = (t >= t0) & (t <= t1)
        out.append({**e, "ran_on_m": float(s[sel].max() - at) if sel.any() else None,
                    "stopped_after_s": float(t[sel][np.argmax(s[sel])] - t0) if sel.any() else None})
    return out


def fly_all(sc, args) -> list[dict]:
    """Every flight of the calibration, as rows (where its log is, when it flew)."""
    work = Path(args.work)
    rows = []
    for phase, queries, speedup in (("timing", TIMING, args.speedup), ("stopping", STOPPING, 1.0)):
        sitl = start_sitl(work / phase, args.instance, speedup, home=home_of(sc, queries[0]), vehicle="copter")
        try:
            for q in queries:
                stopper = Stopper(sc) if phase == "stopping" else None
                result = fly(sitl.url, sc, q, stopper)
                if not result.ok:
                    raise SystemExit(f"query {q}: the flight failed: {result.error}")
                rows.append({"query": q, "phase": phase, "speedup": speedup, "log": str(newest_bin(sitl.logs)),
                             "armed_at": result.armed_at, "ended_at": result.ended_at,
                             "from": [float(v) for v in result.plan.path[0]],
                             "events": stopper.events if stopper is not None else []})
                print(f"{phase} query {q}: flown", flush=True)
        finally:
            sitl.stop()
    return rows


def analyse(sc, rows: list[dict]) -> dict:
    from mavplan.fly.plan import plan_flight
    from mavplan.planning.fleet.kinematics import ARDUCOPTER

    flights, stops = [], []
    logs: dict[str, object] = {}
    for r in rows:
        q = r["query"]
        mission = plan_flight(sc, "visibility", [q], np.asarray(r["from"], float), "ardupilot").mission
        log = logs.setdefault(r["log"], read_log(Path(r["log"])))
        t, s, off, route = flown_progress(sc, mission, r["armed_at"], r["ended_at"], log)
        flights.append((mission, t, s))
        r.update({"speed": sc.queries[q].mission.speed, "altitude": sc.queries[q].alt, "end": sc.queries[q].mission.end,
                  "route_m": route.length, "flight_s": float(t[-1]), "max_off_route_m": float(off.max()),
                  "pauses": stopping(t, s, r["armed_at"], r["events"])})
        stops += [(r["speed"], p) for p in r["pauses"]]
    timing = [f for f, r in zip(flights, rows) if r["phase"] == "timing"]
    kin = fit(timing, sc, ARDUCOPTER)
    errors = []
    for (mission, t, s), r in zip(flights, rows):
        pred, err = timing_errors(mission, sc, t, s, kin)
        r["timing_error_s"] = {"max_abs": float(np.max(np.abs(err))), "mean": float(np.mean(err)),
                               "at_end": float(err[-1]), "predicted_end_s": float(pred[-1])}
        r["errors"] = [[float(p), float(e)] for p, e in zip(pred[::5], err[::5])]
        if r["phase"] == "timing":
            errors.append(timing_errors(mission, sc, t, s, kin, horizontal=True))
            h = errors[-1][1]
            r["timing_error_s"]["horizontal_max_abs"] = float(np.max(np.abs(h)))
    b0, rate = envelope(errors)
    moving = [p for _, p in stops if p["ran_on_m"] is not None and p["what"] == "at speed"]
    a = np.array([[p["speed"], p["speed"] ** 2 / 2] for p in moving])
    (latency, inv_decel), *_ = np.linalg.lstsq(a, np.array([p["ran_on_m"] for p in moving]), rcond=None)
    off = [(v, p["ran_on_m"]) for v, p in stops if p["ran_on_m"] is not None and p["what"] == "setting off"]
    (lin, quad), *_ = np.linalg.lstsq(np.array([[v, v * v] for v, _ in off]), np.array([d for _, d in off]), rcond=None)
    return {"flights": rows, "fitted": {k: float(getattr(kin, k)) for k in FITTED},
            "buffer": {"b0_s": b0, "rate": rate},
            "stopping": {"latency_s": float(latency), "decel": float(1 / inv_decel) if inv_decel > 0 else None,
                         "setting_off": {"lin": float(lin), "quad": float(quad), "max_m": max(d for _, d in off)}}}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--instance", type=int, default=20)
    ap.add_argument("--speedup", type=float, default=5.0, help="speedup of the timing flights (default 5)")
    ap.add_argument("--work", default="/tmp/mavplan-fleet-calibration")
    ap.add_argument("--analyse", default=None, metavar="FILE",
                    help="analyse again the flights of an earlier --json (their logs still in --work)")
    output_arguments(ap)
    args = ap.parse_args()
    if print_table(args, table):
        return 0
    sc = scenario()
    rows = json.loads(Path(args.analyse).read_text())["flights"] if args.analyse else fly_all(sc, args)
    doc = analyse(sc, rows)
    if args.json:
        Path(args.json).write_text(json.dumps(doc, indent=1) + "\n")
    print(table(doc))
    return 0


def table(doc: dict) -> str:
    lines = ["| query | phase | speed | altitude | end | route | flown | predicted | largest timing error (on the "
             "horizontal path) | off the route |", "|---:|---|---:|---:|---|---:|---:|---:|---:|---:|"]
    for r in doc["flights"]:
        e = r["timing_error_s"]
        flat = f" ({e['horizontal_max_abs']:.2f} s)" if "horizontal_max_abs" in e else " (paused: not fitted)"
        lines.append(f"| {r['query']} | {r['phase']} | {r['speed']:g} m/s | {r['altitude']:g} m | {r['end']} | "
                     f"{r['route_m']:.0f} m | {r['flight_s']:.1f} s | {e['predicted_end_s']:.1f} s | "
                     f"{e['max_abs']:.2f} s{flat} | {r['max_off_route_m']:.2f} m |")
    lines += ["", "| pause | speed | ran on | stopped after |", "|---|---:|---:|---:|"]
    for r in doc["flights"]:
        for p in r["pauses"]:
            ran = "refused" if p["ran_on_m"] is None else f"{p['ran_on_m']:.2f} m"
            after = f"{p['stopped_after_s']:.1f} s" if p.get("stopped_after_s") is not None else ""
            lines.append(f"| {p['what']} (query {r['query']}) | {p['speed']:.2f} m/s | {ran} | {after} |")
    f, b, st = doc["fitted"], doc["buffer"], doc["stopping"]
    lines += ["", "fitted: " + ", ".join(f"{k} {v:.3g}" for k, v in f.items()),
              f"time buffer: {b['b0_s']:.2f} s + {b['rate']:.4f} x t",
              f"stopping at speed: latency {st['latency_s']:.2f} s, deceleration {st['decel']:.2f} m/s^2; setting off "
              f"towards a leg at v: {st['setting_off']['lin']:.3f} v + {st['setting_off']['quad']:.4f} v^2 "
              f"(at most {st['setting_off']['max_m']:.2f} m)" if st["decel"] else "stopping: not fitted"]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
