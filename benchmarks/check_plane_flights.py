"""The plane flight bars, read from ArduPlane's own dataflash log by this script alone:

    python benchmarks/check_plane_flights.py MAP.yaml|DIR [...] [--planner visibility] [--far]

For each map (a scenario in local metres, such as benchmarks/make_plane_maps.py writes), on
ArduPlane 4.6.2 SITL at speedup 10: SITL starts at its default home (or, with --far, the map is
moved to another continent first), `mavplan fly MAP --query all` must refuse with exit 2 and a
``--home LAT,LON,ALT,YAW`` whose yaw follows the first leg; SITL starts again there and the
flight is flown. Then, from the .BIN log (pymavlink's DFReader: POS, ARM, MSG and the mission's
CMD messages), with shapely on the scenario file's raw obstacles and pyproj's azimuthal
equidistant frame round its origin, and none of mavplan's report code:

- the flight from its arming to its disarm, or to one turn of its loiter;
- every track at least the wingspan from every raw obstacle (negative: the depth inside);
- 0 m of track outside the area;
- every goal passed within 15 m;
- the loiter circle or the landing (touchdown and where it stopped) inside the area;
- mavplan's verdict (flight.json) agrees with the log within 0.1 m.

Exit status 1 if any bar fails. ``--json FILE`` writes the figures.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import shapely
import yaml
from pyproj import CRS, Transformer

sys.path.insert(0, str(Path(__file__).resolve().parent))

from plane_sitl import output_arguments, print_table, sitl_arguments, start_sitl  # noqa: E402

GOAL_BAR_M = 15.0
AGREE_M = 0.1
FAR_ORIGIN = {"lat": 47.397742, "lon": 8.545594, "alt": 488.0}  # Zurich: another continent than SITL's home


class Map:
    """The scenario file as this script reads it: area, raw obstacles, queries, local frame."""

    def __init__(self, path: Path):
        doc = yaml.safe_load(path.read_text())
        self.doc, self.path = doc, path
        o = doc["origin"]
        crs = CRS.from_proj4(f"+proj=aeqd +lat_0={o['lat']} +lon_0={o['lon']} +x_0=0 +y_0=0 +datum=WGS84 +units=m")
        self.to_xy = Transformer.from_crs(CRS.from_epsg(4326), crs, always_xy=True)
        self.area = shapely.Polygon(doc["area"])
        self.obstacles = []
        for ob in doc["obstacles"]:
            if "circle" in ob:
                self.obstacles.append(("circle", shapely.Point(ob["circle"]["center"]), float(ob["circle"]["radius"])))
            else:
                self.obstacles.append(("polygon", shapely.Polygon(ob["polygon"]), 0.0))
        self.queries = [(np.array(q["start"], float), np.array(q["goal"], float)) for q in doc["queries"]]
        self.wingspan = float(doc["vehicle"]["wingspan"])

    def xy(self, lat, lon) -> np.ndarray:
        x, y = self.to_xy.transform(np.asarray(lon, float), np.asarray(lat, float))
        return np.c_[np.atleast_1d(x), np.atleast_1d(y)]


def clearance(m: Map, xy: np.ndarray) -> float:
    """The track's smallest distance to any raw obstacle; negative by the depth inside one."""
    line = shapely.LineString(xy)
    worst = math.inf
    for kind, geom, r in m.obstacles:
        if kind == "circle":
            d = line.distance(geom) - r
        else:
            d = line.distance(geom)
            if d == 0.0:
                inside = shapely.get_coordinates(shapely.segmentize(line.intersection(geom), 0.02))
                d = -float(max((geom.exterior.distance(shapely.Point(p)) for p in inside), default=0.0))
        worst = min(worst, d)
    return float(worst)


def outside(m: Map, xy: np.ndarray) -> float:
    return float(shapely.LineString(xy).difference(m.area).length)


def read_bin(path: Path) -> dict:
    from pymavlink import DFReader

    log = DFReader.DFReader_binary(str(path), zero_time_base=False)
    out = {"t": [], "lat": [], "lon": [], "alt": [], "arm": [], "msg": [], "cmd": {}}
    while True:
        msg = log.recv_match(type=["POS", "ARM", "MSG", "CMD"])
        if msg is None:
            break
        t = msg.TimeUS / 1e6
        kind = msg.get_type()
        if kind == "POS":
            out["t"].append(t)
            out["lat"].append(msg.Lat)
            out["lon"].append(msg.Lng)
            out["alt"].append(msg.RelHomeAlt)
        elif kind == "ARM":
            out["arm"].append((t, bool(msg.ArmState)))
        elif kind == "MSG":
            out["msg"].append((t, msg.Message))
        else:
            out["cmd"][int(msg.CNum)] = (int(msg.CId), msg.Lat, msg.Lng, msg.Prm3)
    for k in ("t", "lat", "lon", "alt"):
        out[k] = np.asarray(out[k], float)
    return out


def last_flight(log: dict) -> tuple[float, float | None]:
    """The last arming in the log (its start, when the log begins armed) and its disarm."""
    start, stop = float(log["t"][0]), None
    for t, armed in log["arm"]:
        if armed:
            start, stop = t, None
        elif t >= start:
            stop = t
    return start, stop


def flight_window(m: Map, log: dict, turns: float) -> tuple[float, float, dict]:
    """From the arming to the disarm, or to ``turns`` turns of the loiter (the mission's last
    NAV_LOITER_UNLIM, from when the log says it began)."""
    t0, t1 = last_flight(log)
    t = log["t"]
    end: dict = {}
    last = max(log["cmd"]) if log["cmd"] else None
    if last is not None and log["cmd"][last][0] == 17:  # MAV_CMD_NAV_LOITER_UNLIM
        _, lat, lon, prm3 = log["cmd"][last]
        centre = m.xy(lat, lon)[0]
        began = next((ts for ts, text in log["msg"] if ts >= t0 and re.match(rf"Mission: {last}\b", text)), None)
        if began is not None:
            k = np.flatnonzero(t >= began)
            rel = m.xy(log["lat"][k], log["lon"][k]) - centre
            ang = np.unwrap(np.arctan2(rel[:, 1], rel[:, 0]))
            done = np.flatnonzero(np.abs(ang - ang[0]) >= 2 * math.pi * turns)
            if len(done):
                t1 = float(t[k[done[0]]])
            r = np.hypot(*rel[: (done[0] + 1) if len(done) else len(rel)].T)
            end = {"kind": "loiter", "centre": centre.tolist(), "radius_min_m": float(r.min()),
                   "radius_max_m": float(r.max()), "began": began}
    if t1 is None:
        t1 = float(t[-1])
    return t0, t1, end


def per_query(m: Map, xy: np.ndarray) -> list[dict]:
    """Each query's part of the track: from where it passes nearest the query's start (after the
    last goal) to where it passes nearest its goal; its clearance, metres outside, goal miss."""
    out, k0 = [], 0
    for q, (s, g) in enumerate(m.queries):
        ks = k0 + int(np.argmin(np.hypot(*(xy[k0:] - s).T)))
        kg = ks + int(np.argmin(np.hypot(*(xy[ks:] - g).T)))
        part = xy[ks:kg + 1] if kg > ks else xy[ks:ks + 2]
        miss = float(shapely.LineString(xy[ks:]).distance(shapely.Point(g)))
        out.append({"query": q, "clearance_m": round(clearance(m, part), 3), "outside_m": round(outside(m, part), 3),
                    "goal_miss_m": round(miss, 3), "start_miss_m": round(float(np.hypot(*(xy[ks] - s))), 3)})
        k0 = kg
    return out


def landing(m: Map, log: dict, t0: float, t1: float) -> dict:
    """Touchdown (below 0.3 m after the last NAV_LAND began) and the stop."""
    last = max(log["cmd"]) if log["cmd"] else None
    if last is None or log["cmd"][last][0] != 21:  # MAV_CMD_NAV_LAND
        return {}
    began = next((ts for ts, text in log["msg"] if ts >= t0 and re.match(rf"Mission: {last}\b", text)), t0)
    t, alt = log["t"], log["alt"]
    k = np.flatnonzero((t >= began) & (t <= t1) & (alt < 0.3))
    if not len(k):
        return {"kind": "land", "touched_down": False}
    sel = (t >= t[k[0]]) & (t <= t1)
    xy = m.xy(log["lat"][sel], log["lon"][sel])
    land = m.xy(log["cmd"][last][1], log["cmd"][last][2])[0]
    return {"kind": "land", "touched_down": True, "touchdown": xy[0].round(2).tolist(), "stop": xy[-1].round(2).tolist(),
            "touchdown_from_land_m": round(float(np.hypot(*(xy[0] - land))), 2),
            "rollout_in_area": bool(m.area.contains(shapely.LineString(xy) if len(xy) > 1 else shapely.Point(xy[0])))}


def bearing(v) -> float:
    return float(math.degrees(math.atan2(v[0], v[1])) % 360.0)


def mavplan_fly(scenario: Path, url: str, planner: str, report: Path | None, logs: Path | None,
                timeout: float = 900.0, extra: tuple = ()) -> subprocess.CompletedProcess:
    args = [sys.executable, "-m", "mavplan", "fly", str(scenario), "--connect", url, "--planner", planner, "--query",
            "all", "--json", "--wait", "60", *extra]
    if report is not None:
        args += ["--report", str(report), "--log", str(logs)]
    return subprocess.run(args, capture_output=True, text=True, timeout=timeout)


def check_map(path: Path, planner: str, instance: int, far: bool, work: Path, speedup: float,
              end: str | None = None) -> dict:
    name = path.stem + ("-far" if far else "") + (f"-{end}" if end else "")
    extra = ("--end", end) if end else ()
    if far:  # the same field, on another continent than SITL's default home
        doc = yaml.safe_load(path.read_text())
        doc["origin"] = dict(FAR_ORIGIN)
        path = work / f"{name}.yaml"
        path.write_text(yaml.safe_dump(doc, sort_keys=False))
    m = Map(path)
    out: dict = {"map": name, "planner": planner, "end_asked": end}
    started = time.monotonic()
    sitl = start_sitl(work / f"{name}-refusal", instance, speedup)
    try:
        r = mavplan_fly(path, sitl.url, planner, None, None, timeout=300, extra=extra)
    finally:
        sitl.stop()
    home = re.search(r"--home (\S+?)\)", r.stderr)
    out["refusal"] = {"exit": r.returncode, "home": home.group(1) if home else None,
                      "message": (r.stderr.strip().splitlines() or [""])[-1][:300]}
    if r.returncode != 2 or home is None:
        out["bars"] = {"refused with a --home": False}
        return out
    lat, lon, alt, yaw = (float(v) for v in home.group(1).split(","))
    sitl = start_sitl(work / f"{name}-flight", instance, speedup, home=home.group(1))
    report = work / f"{name}-report"
    try:
        r = mavplan_fly(path, sitl.url, planner, report, sitl.logs, extra=extra)
    finally:
        sitl.stop()
    out["fly"] = {"exit": r.returncode, "last_lines": r.stderr.strip().splitlines()[-4:],
                  "wall_s": round(time.monotonic() - started, 1)}
    doc = json.loads((report / "flight.json").read_text()) if (report / "flight.json").exists() else None
    logs = sorted(sitl.logs.glob("*.BIN"), key=lambda p: p.stat().st_mtime)
    if doc is None or not logs:
        out["bars"] = {"flown": False}
        return out
    log = read_bin(logs[-1])
    t0, t1, end = flight_window(m, log, 1.0)
    k = (log["t"] >= t0) & (log["t"] <= t1)
    xy = m.xy(log["lat"][k], log["lon"][k])
    start_xy = m.xy(lat, lon)[0]
    first_leg = np.asarray(doc["planned_path_xy"][1]) - np.asarray(doc["planned_path_xy"][0])
    climb = xy[np.flatnonzero(np.hypot(*(xy - xy[0]).T) >= 80.0)[0]] - xy[0]
    out["home"] = {"yaw_deg": yaw, "planned_climb_out_deg": round(bearing(first_leg), 1),
                   "flown_climb_out_deg": round(bearing(climb), 1), "home_from_start_m": round(float(
                       np.hypot(*(start_xy - m.queries[0][0]))), 2)}
    if not end:
        end = landing(m, log, t0, t1)
    if end.get("kind") == "loiter":
        c, r_max = np.asarray(end["centre"]), end["radius_max_m"]
        ring = shapely.Point(*c).buffer(r_max)
        end["circle_in_area"] = bool(m.area.contains(ring))
    out["log"] = {"t0": t0, "t1": t1, "samples": int(k.sum()), "closest_m": round(clearance(m, xy), 3),
                  "outside_m": round(outside(m, xy), 3), "queries": per_query(m, xy), "end": end}
    # mavplan's verdict, on its own window of the same log
    w0, w1 = doc["track"][0][0], doc["track"][-1][0]
    kw = (log["t"] >= w0 - 1e-6) & (log["t"] <= w1 + 1e-6)
    xw = m.xy(log["lat"][kw], log["lon"][kw])
    mine = {"closest_m": clearance(m, xw), "outside_m": outside(m, xw),
            "goals": [float(shapely.LineString(xw).distance(shapely.Point(g))) for _, g in m.queries]}
    theirs = {"closest_m": doc["closest_approach_m"], "outside_m": doc["area"]["outside_area_m"],
              "goals": [g["miss_m"] for g in doc["goals"]]}
    diffs = [abs(mine["closest_m"] - theirs["closest_m"]), abs(mine["outside_m"] - theirs["outside_m"])] + \
        [abs(a - b) for a, b in zip(mine["goals"], theirs["goals"])]
    out["verdict"] = {"mavplan_ok": doc["ok"], "mavplan_closest_m": theirs["closest_m"],
                      "log_closest_m_same_window": round(mine["closest_m"], 3), "largest_difference_m": round(max(diffs), 4),
                      "window": [w0, w1], "faults": doc.get("faults")}
    lg = out["log"]
    in_area = end.get("circle_in_area", end.get("rollout_in_area", False))
    out["bars"] = {"refused with a --home facing the first leg": abs((yaw - bearing(first_leg) + 180) % 360 - 180) < 1.0,
                   "wingspan kept": lg["closest_m"] >= m.wingspan, "0 m outside the area": lg["outside_m"] == 0.0,
                   "every goal within 15 m": all(q["goal_miss_m"] <= GOAL_BAR_M for q in lg["queries"]),
                   "loiter or landing in the area": bool(in_area),
                   "verdict agrees within 0.1 m": out["verdict"]["largest_difference_m"] <= AGREE_M,
                   "mavplan says it passed": bool(doc["ok"])}
    return out


def table(results: list[dict]) -> str:
    """The figures as a markdown table, one row per query flown."""
    rows = ["| map | planner | refusal: exit, --home yaw | query | closest approach (log) | outside the area | "
            "goal missed by | end (log) | mavplan's closest / the log's, same window | fly exit |",
            "|---|---|---|---:|---:|---:|---:|---|---:|---:|"]
    for r in results:
        lg, v = r.get("log"), r.get("verdict", {})
        ref = r["refusal"]
        yaw = ref["home"].split(",")[-1] if ref.get("home") else "-"
        if lg is None:
            rows.append(f"| {r['map']} | {r['planner']} | {ref['exit']}, {yaw} | - | - | - | - | - | - | "
                        f"{r.get('fly', {}).get('exit', '-')} |")
            continue
        end = lg["end"]
        if end.get("kind") == "loiter":
            end_text = f"loiter {end['radius_min_m']:.1f}-{end['radius_max_m']:.1f} m, circle in area: {end['circle_in_area']}"
        elif end.get("kind") == "land":
            end_text = (f"landed {end.get('touchdown_from_land_m', '-')} m from NAV_LAND, stopped at {end.get('stop')}, "
                        f"in area: {end.get('rollout_in_area')}")
        else:
            end_text = "-"
        rows.append(f"| {r['map']} | {r['planner']} | {ref['exit']}, {yaw} | all, from arming | {lg['closest_m']:.2f} m | "
                    f"{lg['outside_m']:.1f} m | | | | {r['fly']['exit']} |")
        for k, q in enumerate(lg["queries"]):
            rows.append(f"| {r['map']} | {r['planner']} | {ref['exit']}, {yaw} | {q['query']} | {q['clearance_m']:.2f} m | "
                        f"{q['outside_m']:.1f} m | {q['goal_miss_m']:.2f} m | {end_text if k == len(lg['queries']) - 1 else ''} | "
                        f"{v.get('mavplan_closest_m', 0):.3f} / {v.get('log_closest_m_same_window', 0):.3f} m "
                        f"(largest difference {v.get('largest_difference_m', 0):.4f} m) | {r['fly']['exit']} |")
    return "\n".join(rows)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("maps", nargs="*", type=Path,
                    help="scenario files, or folders of them (each *.yaml in it, by name), such as "
                         "benchmarks/data/plane_maps_unseen")
    ap.add_argument("--planner", default="visibility")
    sitl_arguments(ap, 57)
    ap.add_argument("--far", action="store_true", help="also fly each map moved to another continent")
    ap.add_argument("--end", default=None, choices=("loiter", "land"), help="fly's --end (default: the plane's own)")
    output_arguments(ap)
    args = ap.parse_args()
    if print_table(args, table):
        return 0
    work = Path(tempfile.mkdtemp(prefix="check-plane-"))
    results = []
    maps = [m for p in args.maps for m in (sorted(p.glob("*.yaml")) if p.is_dir() else [p])]
    for path in maps:
        for far in ((False, True) if args.far else (False,)):
            res = check_map(path, args.planner, args.instance, far, work, args.speedup, args.end)
            results.append(res)
            print(json.dumps(res, indent=1), flush=True)
            if args.json:
                Path(args.json).write_text(json.dumps(results, indent=1))
    failed = [(r["map"], k) for r in results for k, v in r.get("bars", {}).items() if not v]
    for name, bar in failed:
        print(f"FAIL {name}: {bar}")
    print(table(results))
    print(f"{len(results)} flights, {len(failed)} bars failed; logs and reports in {work}")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
