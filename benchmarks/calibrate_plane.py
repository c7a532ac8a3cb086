"""What ArduPlane's guidance really flies, measured on ArduPlane 4.6.2 SITL from its dataflash log:

    python benchmarks/calibrate_plane.py                  # 15, 18 and 20 m/s, about 12 min
    python benchmarks/calibrate_plane.py --speeds 18 --json calib.json

Per airspeed, on one SITL (instance --instance, speedup --speedup), flights that each take off,
fly a pattern and land:

- sharp corners (waypoints flown through): the radius L1 flies in 90 and 180 degree turns
  against v^2 / (g tan ROLL_LIMIT_DEG), how early it turns and how far it overshoots the next
  leg, with WP_RADIUS 50 (this SITL's default), 20 and 5; the speed by DO_CHANGE_SPEED, and
  once by AIRSPEED_CRUISE alone;
- arcs planned as mavplan plans them (waypoints circumscribing the arc, every STEP degrees) at
  three radii: the largest distance of the flown track from the planned polyline, outside and
  inside the arc;
- NAV_LOITER_UNLIM with a radius in param3, and with 0 (WP_LOITER_RAD): the radius flown,
  and the farthest the capture swings out;
- every flight's take-off (the distance to the take-off altitude and the lateral deviation
  on the way) and landing (touchdown and stop relative to NAV_LAND, and the roll-out).

The vehicle's guidance parameters are read first by PARAM_REQUEST_READ. The numbers come from
the dataflash log (POS, ATT, ARSP), cut at each flight's arming and disarming.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from plane_flown import (TAKEOFF_ALT, Flown, _unit, arc_error, corner, landing_flown, loiter_flown,  # noqa: E402
                         rotate, takeoff_flown)
from plane_sitl import (Plane, land, loiter_unlim, newest_bin, output_arguments, print_table, read_log,  # noqa: E402
                        sitl_arguments, speed, start_sitl, takeoff, wp)

GRAVITY = 9.80665
CRUISE_ALT = 40.0
GLIDE_DEG = 4.5
APPROACH_STEP = 25.0


def landing_items(at: np.ndarray, direction: np.ndarray, alt: float) -> tuple[list, np.ndarray]:
    """Approach waypoints down a GLIDE_DEG glide from ``at`` along ``direction``, every
    APPROACH_STEP m (as mavplan plans a landing), and NAV_LAND; and the NAV_LAND point."""
    glide = alt / math.tan(math.radians(GLIDE_DEG))
    n = int(math.ceil(glide / APPROACH_STEP))
    items = []
    for k in range(n):
        s = k * glide / n
        p = at + direction * s
        items.append(wp(p[0], p[1], alt - s * math.tan(math.radians(GLIDE_DEG))))
    touch = at + direction * glide
    items.append(land(touch[0], touch[1]))
    return items, touch


def arc_points(start: np.ndarray, heading: np.ndarray, radius: float, turn_deg: float, step_deg: float,
               right: bool) -> np.ndarray:
    """mavplan's arc (mavplan.smoothing): tangent ends, vertices at mid-angles on radius
    r / cos(step / 2) so that every chord is tangent to the arc."""
    normal = np.array([heading[1], -heading[0]]) if right else np.array([-heading[1], heading[0]])
    centre = start + normal * radius
    a0 = math.atan2(start[1] - centre[1], start[0] - centre[0])
    sign = -1.0 if right else 1.0
    steps = max(1, int(math.ceil(turn_deg / step_deg)))
    step = math.radians(turn_deg) / steps
    mids = a0 + sign * step * (np.arange(steps) + 0.5)
    mid = centre + radius / math.cos(step / 2) * np.c_[np.cos(mids), np.sin(mids)]
    end_a = a0 + sign * math.radians(turn_deg)
    end = centre + radius * np.array([math.cos(end_a), math.sin(end_a)])
    return np.vstack([start, mid, end]), centre


# ---------------------------------------------------------------- one flight
class Flight:
    """A pattern in body metres, flown from where the plane stands: take-off, the pattern's
    waypoints (``points``, at CRUISE_ALT, each with its acceptance radius), and a landing
    straight on from the last one."""

    def __init__(self, plane: Plane, v: float, by_param: bool = False):
        self.plane, self.v, self.by_param = plane, v, by_param
        self.frame = plane.frame()
        self.heading = plane.heading()
        self.items = [takeoff(TAKEOFF_ALT)] + ([] if by_param else [speed(v)])
        self.marks: dict[str, int] = {}
        self.body_points: list = []  # every waypoint of the pattern, body metres

    def world(self, body) -> np.ndarray:
        return rotate(body, self.heading)

    def add(self, body_xy, accept: float = 0.0, mark: str | None = None) -> None:
        self.body_points += [np.asarray(b, float) for b in np.atleast_2d(body_xy)]
        for p in self.world(body_xy):
            if mark:
                self.marks.setdefault(mark, len(self.items) + 1)  # +1: ArduPilot's home at seq 0
            self.items.append(wp(p[0], p[1], CRUISE_ALT, accept))

    def loiter(self, body_centre, radius: float, mark: str) -> None:
        c = self.world(body_centre)[0]
        self.marks[mark] = len(self.items) + 1
        self.items.append(loiter_unlim(c[0], c[1], CRUISE_ALT, radius))

    def finish(self, body_from, body_to) -> np.ndarray:
        a, b = self.world(body_from)[0], self.world(body_to)[0]
        d = (b - a) / np.linalg.norm(b - a)
        self.marks["land"] = len(self.items) + 1
        items, touch = landing_items(a, d, CRUISE_ALT)
        self.items += items
        self.touch, self.land_dir = touch, d
        return touch

    def fly(self, on_item=None, timeout_s: float = 1500.0) -> tuple[float, float]:
        """Upload, fly to the disarm after landing; ``on_item(seq, telemetry)`` may jump."""
        if self.by_param:
            self.plane.set("AIRSPEED_CRUISE", self.v)
        self.plane.upload(self.frame, self.items)
        t = self.plane.t

        def done(tel) -> bool:
            if on_item is not None:
                on_item(tel)
            return not tel.armed and len(tel.track) > 50

        armed = self.plane.fly(done, timeout_s)
        return armed, t.vehicle_time()


# ---------------------------------------------------------------- the experiments
LEG = 350.0


def landing_of(fl: Flight, f: Flown) -> dict:
    return landing_flown(f, fl.touch, fl.land_dir, f.starts.get(fl.marks["land"]))


def corners_flight(plane: Plane, v: float, wp_radius: float, by_param: bool, params: dict) -> dict:
    """Climb out, then 90 degrees right, 90 right, a U-turn, 90 left, and land straight on."""
    plane.set("WP_RADIUS", wp_radius)
    fl = Flight(plane, v, by_param)
    body = np.array([[0, LEG], [0, 2 * LEG], [LEG, 2 * LEG], [LEG, LEG], [LEG, 2.6 * LEG], [0, 2.6 * LEG]])
    fl.add(body[:1])
    for k in range(1, len(body)):
        fl.add(body[k:k + 1], mark=f"c{k}")
    fl.finish(body[-1], body[-1] + [-100.0, 0.0])
    armed, ended = fl.fly()
    plane.set("WP_RADIUS", params["WP_RADIUS"])
    if by_param:
        plane.set("AIRSPEED_CRUISE", params["AIRSPEED_CRUISE"])
    f = Flown(read_log(newest_bin(plane_logs)), fl.frame, armed - 1.0, ended + 1.0)
    w = fl.world(body)
    out = {"wp_radius": wp_radius, "speed_by": "AIRSPEED_CRUISE" if by_param else "DO_CHANGE_SPEED",
           "takeoff": takeoff_flown(f, fl.heading),
           "landing": landing_of(fl, f)}
    seqs = [fl.marks[f"c{k}"] for k in range(1, len(body))]
    out["corners"] = [corner(f, w[k - 1], w[k], w[k + 1], seqs[k - 1], seqs[k])
                      for k in range(1, len(body) - 1)]
    t_leg0, t_leg1 = f.starts.get(seqs[0]), f.starts.get(seqs[1])
    out["airspeed_m_s"], out["groundspeed_m_s"] = f.speeds(t_leg0 + 8, t_leg1 - 2) if t_leg0 and t_leg1 else (math.nan,) * 2
    return out


def arcs_flight(plane: Plane, v: float, turns: list[dict]) -> list[dict]:
    """Arcs one after another: each ``{"turn": degrees (+ right, - left), "r": radius, "step":
    degrees between waypoints, "accept": their acceptance radius, "straight": metres before}``,
    as mavplan plans them; every arc is measured from where it starts to the next arc."""
    fl = Flight(plane, v)
    at, heading = np.array([0.0, 300.0]), np.array([0.0, 1.0])
    fl.add(at[None])
    arcs = []
    for spec in turns:
        if spec["straight"] > 0:
            at = at + heading * spec["straight"]
            fl.add(at[None])
        pts, centre = arc_points(at, heading, spec["r"], abs(spec["turn"]), spec["step"], spec["turn"] > 0)
        first = len(fl.items) + 1
        if spec.get("taper"):  # accepted no earlier than the turn's end: not into the next turn
            left = np.r_[np.cumsum(np.hypot(*np.diff(pts[::-1], axis=0).T))[::-1], 0.0][1:]
            for q, rest in zip(pts[1:], left):
                fl.add(q[None], float(min(spec["accept"], math.floor(rest))))
        else:
            fl.add(pts[1:], spec["accept"])
        out_dir = _unit(pts[-1] - pts[-2])
        arcs.append((spec, pts, centre, first))
        at, heading = pts[-1], out_dir
    end = at + heading * 250.0
    fl.add(end[None])
    fl.finish(end, end + heading * 100.0)
    armed, ended = fl.fly()
    f = Flown(read_log(newest_bin(plane_logs)), fl.frame, armed - 1.0, ended + 1.0)
    planned = fl.world(np.vstack([[0.0, 0.0], fl.body_points]))
    out = []
    for k, (spec, pts, centre, first) in enumerate(arcs):
        nxt = arcs[k + 1][0]["straight"] if k + 1 < len(arcs) else 250.0
        e = arc_error(f, planned, fl.world(pts), fl.world(centre)[0], spec["r"], max(spec["straight"] / 2, 1.0),
                      max(nxt / 2, 1.0), f.starts.get(first - 1, 0.0) - 2.0)
        out.append({**spec, "spacing_m": 2 * spec["r"] * math.tan(math.radians(spec["step"]) / 2), **e})
    return out


def loiters_flight(plane: Plane, v: float, radii: list[float], turns: float = 2.5) -> list[dict]:
    """Loiters round one centre, one after another (each left after ``turns`` turns by a jump)."""
    fl = Flight(plane, v)
    fl.add(np.array([[0.0, 300.0], [0.0, 600.0]]))
    centre = np.array([0.0, 900.0])
    for k, r in enumerate(radii):
        fl.loiter(centre[None], r, f"l{k}")
    exit_to = np.array([[0.0, 1300.0]])
    fl.add(exit_to, mark="out")
    fl.finish(exit_to[0], exit_to[0] + [0.0, 100.0])
    c = fl.world(centre)[0]
    state = {"seq": None, "angle": 0.0, "last": None}
    seqs = [fl.marks[f"l{k}"] for k in range(len(radii))] + [fl.marks["out"]]

    def on_item(tel) -> None:
        cur, pos = tel.mission_current, tel.position
        if cur not in seqs[:-1] or pos is None:
            return
        xy = np.asarray(fl.frame.to_local(pos.lat, pos.lon), float) - c
        a = math.atan2(xy[1], xy[0])
        if state["seq"] != cur:
            state.update(seq=cur, angle=0.0, last=a)
        state["angle"] += (a - state["last"] + math.pi) % (2 * math.pi) - math.pi
        state["last"] = a
        if abs(state["angle"]) >= 2 * math.pi * (turns + 0.6):  # the capture takes about half a turn
            plane.jump(seqs[seqs.index(cur) + 1])
            state["seq"] = None

    armed, ended = fl.fly(on_item)
    f = Flown(read_log(newest_bin(plane_logs)), fl.frame, armed - 1.0, ended + 1.0)
    out = []
    for k, r in enumerate(radii):
        t0, t1 = f.starts.get(seqs[k]), f.starts.get(seqs[k + 1])
        if t0 is not None and t1 is not None:
            out.append({"param3_m": r, **loiter_flown(f, c, r if r > 0 else params_seen["WP_LOITER_RAD"], t0, t1)})
    return out


plane_logs: Path = Path()
params_seen: dict = {}


L1_FACTOR = 0.3183099  # ArduPlane's L1 distance: 1/pi * NAVL1_DAMPING * NAVL1_PERIOD * ground speed


def arc_set(l1: float, quick: bool) -> list[dict]:
    """Arcs at 1, 1.3 and 1.6 L1 distances, waypoints every 10 degrees accepted at one L1
    distance; at 1.3: every 20 degrees, accepted at 0.7 L1 and at the default (0), 90 degree
    turns; S-bends (a turn straight into one the other way) of 90 degrees at 1 and 1.3 L1, of
    45 degrees, and of 90 degrees with half an L1 distance straight between."""
    acc = float(round(l1))

    def arc(k, turn=180.0, step=10.0, accept=acc, straight=250.0):
        """k L1 distances of radius; negative: a left turn."""
        return {"turn": math.copysign(turn, k), "r": float(round(abs(k) * l1)), "step": step, "accept": accept,
                "straight": straight, "k": abs(k)}

    if quick:
        return [arc(1.3), arc(-1.3, turn=90.0), arc(1.3, turn=90.0, straight=0.0)]
    return [arc(1.0), arc(-1.3), arc(1.6), arc(-1.3, step=20.0), arc(1.3, accept=float(round(0.7 * l1))),
            arc(-1.3, accept=0.0), arc(1.3, turn=90.0), arc(-1.3, turn=90.0, straight=0.0),
            arc(1.0, turn=90.0), arc(-1.0, turn=90.0, straight=0.0),
            arc(1.3, turn=90.0), arc(-1.3, turn=90.0, straight=float(round(0.5 * l1))),
            arc(1.3, turn=45.0), arc(-1.3, turn=45.0, straight=0.0)]


def calibrate(v: float, instance: int, speedup: float, workdir: Path, quick: bool, periods: list[float]) -> list[dict]:
    """Every experiment at airspeed ``v``, once per NAVL1_PERIOD in ``periods`` (0: the vehicle's own)."""
    from mavplan.fly.params import ARDUPLANE_GUIDANCE

    global plane_logs, params_seen
    sitl = start_sitl(workdir / f"plane-{v:g}", instance, speedup, home="-35.363262,149.165237,584,0")
    plane_logs = sitl.logs
    results = []
    try:
        plane = Plane(sitl.url)
        params_seen = plane.params(ARDUPLANE_GUIDANCE)
        own = dict(params_seen)
        for period in periods:
            period = period or own["NAVL1_PERIOD"]
            plane.set("NAVL1_PERIOD", period)
            params_seen = {**own, "NAVL1_PERIOD": period}
            out: dict = {"speed": v, "period": period, "params": params_seen}
            bank = own["ROLL_LIMIT_DEG"]
            out["model_radius_m"] = v ** 2 / (GRAVITY * math.tan(math.radians(bank)))
            runs = [(own["WP_RADIUS"], False)]
            if not quick and period == own["NAVL1_PERIOD"]:
                runs += [(own["WP_RADIUS"], True), (20.0, False), (5.0, False)]
            out["corners"] = []
            for wp_radius, by_param in runs:
                out["corners"].append(corners_flight(plane, v, wp_radius, by_param, own))
                say(f"{v:g} m/s, period {period:g}: corners, WP_RADIUS {wp_radius:g}: "
                    + ", ".join(f"{c.get('turn_deg')}: r {c.get('radius_m', math.nan):.1f}"
                                for c in out["corners"][-1]["corners"]))
            vg = out["corners"][0]["groundspeed_m_s"]
            l1 = L1_FACTOR * own["NAVL1_DAMPING"] * period * vg
            out["l1_m"] = l1
            out["arcs"] = arcs_flight(plane, v, arc_set(l1, quick))
            say(f"{v:g} m/s, period {period:g}: L1 {l1:.0f} m; arcs " + ", ".join(
                f"r {a['r']:g}/{a['step']:g}/{a['accept']:g}: +{a.get('outside_m', math.nan):.1f} "
                f"-{a.get('inside_m', math.nan):.1f}" for a in out["arcs"]))
            out["loiters"] = loiters_flight(plane, v, [float(round(1.3 * l1)), 0.0])
            say(f"{v:g} m/s, period {period:g}: loiters " + ", ".join(
                f"{lo['param3_m']:g}: {lo['min_m']:.0f}-{lo['max_m']:.0f} (capture {lo['capture_max_m']:.0f})"
                for lo in out["loiters"]))
            results.append(out)
        plane.set("NAVL1_PERIOD", own["NAVL1_PERIOD"])
        plane.close()
        return results
    finally:
        sitl.stop()


def say(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def _f(x, nd=1) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{nd}f}"


def _section(header: str, results: list[dict], key: str, cells) -> list[str]:
    """A markdown table: one row per entry under ``key`` of each result (its speed and period
    first, then ``cells(result, entry)``)."""
    rows = [header, "|" + "---:|" * (header.count("|") - 1)]
    for r in results:
        for entry in r[key]:
            row = cells(r, entry)
            if row is not None:
                rows.append(f"| {r['speed']:g} | {r['period']:g} | " + " | ".join(row) + " |")
    return rows + [""]


def table(results: list[dict]) -> str:
    """The calibration as markdown tables (docs/flying.md)."""
    f = _f

    def corners(r, c):
        nineties = [k for k in c["corners"] if 0 < k.get("turn_deg", 0) < 150]
        uturn = next((k for k in c["corners"] if k.get("turn_deg", 0) >= 150), {})
        if not nineties:
            return None
        return [f"{f(c['airspeed_m_s'])} / {f(c['groundspeed_m_s'])}", f(r["model_radius_m"]), f"{c['wp_radius']:g}",
                c["speed_by"], f"{f(np.mean([k['radius_m'] for k in nineties]), 0)} "
                f"({f(min(k['tightest_m'] for k in nineties), 0)})", f(max(k["turns_before_m"] for k in nineties), 0),
                f(max(k["overshoot_m"] for k in nineties)),
                f"{f(uturn.get('loop_width_m'), 0)} ({f(uturn.get('radius_m'), 0)})",
                f"{f(max(k['max_roll_deg'] for k in c['corners']), 0)}°"]

    def arcs(r, a):
        return [f(r["l1_m"], 0), f"{a['turn']:g}°", f"{a['r']:g}", f"{a['step']:g}° ({f(a['spacing_m'])})",
                f"{a['accept']:g}", f"{f(a.get('entry_out_m'))} / {f(a.get('arc_out_m'))} / {f(a.get('exit_out_m'))}",
                f(a.get("inside_m")), f(a.get("radius_flown_m")), f"{f(a.get('max_roll_deg'), 0)}°"]

    def loiters(r, lo):
        return [f"{lo['param3_m']:g}", f"{lo['planned_m']:g}", f"{f(lo['min_m'])} - {f(lo['mean_m'])} - {f(lo['max_m'])}",
                f(lo["capture_max_m"]), f"{f(lo['max_roll_deg'], 0)}°"]

    def ends(r, c):
        t, lnd = c["takeoff"], c["landing"]
        return [f(t["ground_roll_m"], 0), f(t["to_takeoff_alt_m"], 0), f(t["lateral_m"]),
                f"{f(lnd.get('touchdown_along_m'), 0)} / {f(lnd.get('touchdown_across_m'))}",
                f(lnd.get("stop_along_m"), 0), f(lnd.get("rollout_m"), 0)]

    lead = "| airspeed | NAVL1_PERIOD | "
    lines = _section(lead + "flown (air / ground) | v²/(g tan ROLL_LIMIT_DEG) | WP_RADIUS | speed by | 90° turn: radius "
                     "(tightest) | starts before | overshoots next leg | 180° loop width (radius) | max roll |",
                     results, "corners", corners)
    lines += _section(lead + "L1 distance | turn | arc radius | step (spacing) | acceptance radius | outside: rolling "
                      "in / on the arc / after | inside | radius flown | max roll |", results, "arcs", arcs)
    lines += _section(lead + "NAV_LOITER_UNLIM param3 | radius asked | flown (min - mean - max) | capture swings to | "
                      "max roll |", results, "loiters", loiters)
    lines += _section(lead + "take-off: ground roll | to the take-off altitude | lateral | landing: touchdown from "
                      "NAV_LAND (along / across) | stopped at (along) | roll-out |", results, "corners", ends)
    return "\n".join(lines).rstrip()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--speeds", default="15,18,20", help="airspeeds, m/s (default: 15,18,20)")
    sitl_arguments(ap, 53)
    ap.add_argument("--periods", default="0,10",
                    help="NAVL1_PERIOD values to fly each speed with, 0 for the vehicle's own (default: 0,10)")
    ap.add_argument("--quick", action="store_true", help="one corners flight and fewer arcs per speed")
    output_arguments(ap)
    args = ap.parse_args()
    if print_table(args, table):
        return 0
    workdir = Path(tempfile.mkdtemp(prefix="calibrate-plane-"))
    results = []
    started = time.monotonic()
    periods = [float(p) for p in args.periods.split(",")]
    for v in (float(s) for s in args.speeds.split(",")):
        results += calibrate(v, args.instance, args.speedup, workdir, args.quick, periods)
        if args.json:
            Path(args.json).write_text(json.dumps(results, indent=1))
    print(table(results))
    say(f"{time.monotonic() - started:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
