"""The fleet bars, read from every vehicle's own log by this script alone:

    python benchmarks/check_fleet_flight.py SCENARIO --log NAME=FILE|DIR ... [--separation M] [--json FILE]
                                            [--solo NAME=FILE|DIR ...]

For a scenario with a fleet (local metres), and each vehicle's dataflash log (.BIN: POS and
GPS through pymavlink's DFReader; the newest in DIR) or PX4 ULog (.ulg: vehicle_global_position,
and vehicle_gps_position's UTC time, through pyulog), with shapely on the scenario file's raw
obstacles and pyproj's azimuthal equidistant frame round its origin, and none of mavplan's code:

- every log is put on GPS time (UTC): a straight line from the log's clock to the GPS fixes'
  time (ArduPilot: GWk, GMS, less the 18 leap seconds; PX4: time_utc_usec), fitted over the
  whole log, less the vehicle's ``--utc-offset`` where given (SITL's simulated GPS time is not
  the wall clock's: fleet_sitl.py measures each instance's, on a port of its own); the tracks
  are compared on one grid of that time (20 Hz), each interpolated
  between its samples, a vehicle before its first sample standing where that is, after its
  last where that is (landed);
- every pair at least SEPARATION apart horizontally at every instant (the scenario's
  separation.horizontal_m, default 5 m), the closest and when;
- every track at least its vehicle's wingspan from every raw obstacle, and inside the area;
- every goal of the vehicle's queries reached within 3 m;
- the makespan: from the first arming to the last disarm; with --solo, each vehicle's flight on
  its own (its log), and the ratio to the longest.

Exit status 1 if a bar fails.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
import shapely
import yaml
from pyproj import CRS, Transformer

GOAL_M = 3.0
LEAP_S = 18.0  # GPS - UTC since 2017
GPS_EPOCH_UNIX = 315964800.0  # 1980-01-06 00:00:00 UTC
GRID_S = 0.05


class Fleet:
    """The scenario file as this script reads it."""

    def __init__(self, path: Path):
        doc = yaml.safe_load(path.read_text())
        o = doc["origin"]
        crs = CRS.from_proj4(f"+proj=aeqd +lat_0={o['lat']} +lon_0={o['lon']} +x_0=0 +y_0=0 +datum=WGS84 +units=m")
        self.to_xy = Transformer.from_crs(CRS.from_epsg(4326), crs, always_xy=True)
        self.area = shapely.Polygon(doc["area"])
        self.obstacles = []
        for ob in doc.get("obstacles", []):
            if "circle" in ob:
                self.obstacles.append(shapely.Point(ob["circle"]["center"]).buffer(float(ob["circle"]["radius"]),
                                                                                   quad_segs=256))
            else:
                self.obstacles.append(shapely.Polygon(ob["polygon"]))
        self.circles = [(shapely.Point(ob["circle"]["center"]), float(ob["circle"]["radius"]))
                        for ob in doc.get("obstacles", []) if "circle" in ob]
        self.polygons = [shapely.Polygon(ob["polygon"]) for ob in doc.get("obstacles", []) if "polygon" in ob]
        self.separation = float((doc.get("separation") or {}).get("horizontal_m", 5.0))
        wing = float(doc["vehicle"]["wingspan"])
        self.members = {m["name"]: {"wingspan": float(m.get("wingspan", wing)),
                                    "goals": [np.array(doc["queries"][q]["goal"], float) for q in m["queries"]]}
                        for m in doc["fleet"]}

    def xy(self, lat, lon) -> np.ndarray:
        x, y = self.to_xy.transform(np.asarray(lon, float), np.asarray(lat, float))
        return np.c_[np.atleast_1d(x), np.atleast_1d(y)]


def newest(path: str) -> Path:
    p = Path(path)
    if p.is_file():
        return p
    logs = [f for f in p.rglob("*") if f.suffix.lower() in (".bin", ".ulg")]
    return max(logs, key=lambda f: f.stat().st_mtime)


def read_dataflash(path: Path) -> dict:
    from pymavlink import DFReader

    log = DFReader.DFReader_binary(str(path), zero_time_base=False)
    t, lat, lon, alt, gps_t, gps_utc, arms = [], [], [], [], [], [], []
    while True:
        m = log.recv_match(type=["POS", "GPS", "ARM"])
        if m is None:
            break
        kind = m.get_type()
        if kind == "POS":
            t.append(m.TimeUS / 1e6)
            lat.append(m.Lat)
            lon.append(m.Lng)
            alt.append(m.RelHomeAlt)
        elif kind == "GPS" and m.Status >= 3 and m.GWk > 0:
            gps_t.append(m.TimeUS / 1e6)
            gps_utc.append(GPS_EPOCH_UNIX + m.GWk * 604800.0 + m.GMS / 1000.0 - LEAP_S)
        elif kind == "ARM":
            arms.append((m.TimeUS / 1e6, bool(m.ArmState)))
    return {"t": np.array(t), "lat": np.array(lat), "lon": np.array(lon), "alt": np.array(alt),
            "clock": (np.array(gps_t), np.array(gps_utc)), "arms": arms}


def read_ulog(path: Path) -> dict:
    from pyulog import ULog

    u = ULog(str(path), ["vehicle_global_position", "vehicle_gps_position", "sensor_gps", "vehicle_status"])
    data = {d.name: d.data for d in u.data_list}
    pos = data["vehicle_global_position"]
    gps = data.get("vehicle_gps_position") or data.get("sensor_gps")
    ok = gps["time_utc_usec"] > 0
    arms = []
    if "vehicle_status" in data:
        st = data["vehicle_status"]
        state = st["arming_state"] == 2
        for k in range(len(state)):
            if k == 0 or state[k] != state[k - 1]:
                arms.append((st["timestamp"][k] / 1e6, bool(state[k])))
    return {"t": pos["timestamp"] / 1e6, "lat": pos["lat"], "lon": pos["lon"], "alt": pos["alt"] - pos["alt"][0],
            "clock": (gps["timestamp"][ok] / 1e6, gps["time_utc_usec"][ok] / 1e6), "arms": arms}


def read(path: Path, boot: tuple[float, float] | None = None) -> dict:
    """A log on UTC: by its GPS fixes' time, else (PX4 SIH sets none) by ``boot``, the wall
    time at the vehicle's boot and its clock's rate (fleet_sitl.py measures them from the
    messages it streams)."""
    log = read_dataflash(path) if path.suffix.lower() == ".bin" else read_ulog(path)
    ct, utc = log["clock"]
    if len(ct) < 2:
        if boot is None:
            raise SystemExit(f"{path}: no GPS time in the log: give the vehicle's boot time (--boot-utc NAME=S, "
                             "or --offsets-from fleet_sitl.py's fly.json)")
        ct = np.asarray(log["t"], float)
        utc = boot[0] + boot[1] * ct
    slope, offset = np.polyfit(ct, utc, 1)
    log["utc"] = offset + slope * log["t"]
    log["clock_fit"] = {"slope": float(slope), "residual_max_s": float(np.max(np.abs(offset + slope * ct - utc)))}
    log["arm_utc"] = [(offset + slope * t, a) for t, a in log["arms"]]
    return log


def flight_window(log: dict) -> tuple[float, float]:
    """The last arming to the disarm after it (UTC), else to the log's end."""
    arms = [t for t, a in log["arm_utc"] if a]
    start = arms[-1] if arms else float(log["utc"][0])
    ends = [t for t, a in log["arm_utc"] if not a and t > start]
    return start, ends[0] if ends else float(log["utc"][-1])


def clearance(f: Fleet, xy: np.ndarray) -> float:
    line = shapely.LineString(xy)
    worst = math.inf
    for c, r in f.circles:
        worst = min(worst, line.distance(c) - r)
    for p in f.polygons:
        d = line.distance(p)
        if d == 0.0:
            inside = shapely.get_coordinates(shapely.segmentize(line.intersection(p), 0.02))
            d = -float(max((p.exterior.distance(shapely.Point(q)) for q in inside), default=0.0))
        worst = min(worst, d)
    return float(worst)


def check(f: Fleet, logs: dict[str, str], offsets: dict[str, float] | None = None,
          boots: dict[str, tuple[float, float]] | None = None) -> dict:
    tracks, vehicles = {}, {}
    for name, where in logs.items():
        path = newest(where)
        log = read(path, (boots or {}).get(name))
        shift = float((offsets or {}).get(name, 0.0))
        log["utc"] = log["utc"] - shift
        log["arm_utc"] = [(t - shift, a) for t, a in log["arm_utc"]]
        t0, t1 = flight_window(log)
        sel = (log["utc"] >= t0 - 1.0) & (log["utc"] <= t1 + 1.0)
        xy = f.xy(log["lat"][sel], log["lon"][sel])
        t = log["utc"][sel]
        air = log["alt"][sel] >= 0.5
        tracks[name] = (t, xy)
        m = f.members[name]
        flown = xy[air] if air.sum() > 1 else xy
        goals = [float(np.min(np.hypot(*(xy - g).T))) for g in m["goals"]]
        vehicles[name] = {"log": str(path), "utc_offset_s": shift, "armed_utc": t0, "disarmed_utc": t1, "flight_s": round(t1 - t0, 2),
                          "clock": log["clock_fit"], "samples": int(sel.sum()),
                          "closest_obstacle_m": round(clearance(f, flown), 3) if f.obstacles else None,
                          "wingspan_m": m["wingspan"],
                          "outside_area_m": round(float(shapely.LineString(flown).difference(f.area).length), 3),
                          "goals_missed_by_m": [round(g, 3) for g in goals]}
        v = vehicles[name]
        v["ok"] = bool((v["closest_obstacle_m"] is None or v["closest_obstacle_m"] >= m["wingspan"])
                       and v["outside_area_m"] == 0.0 and all(g <= GOAL_M for g in goals))
    start = min(v["armed_utc"] for v in vehicles.values())
    end = max(v["disarmed_utc"] for v in vehicles.values())
    grid = np.arange(start, end, GRID_S)
    pos = {n: np.c_[np.interp(grid, t, xy[:, 0]), np.interp(grid, t, xy[:, 1])] for n, (t, xy) in tracks.items()}
    names = list(logs)
    pairs = []
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            d = np.hypot(*(pos[a] - pos[b]).T)
            k = int(np.argmin(d))
            pairs.append({"pair": [a, b], "closest_m": round(float(d[k]), 3), "t_s": round(float(grid[k] - start), 2),
                          "where": [[round(float(v), 2) for v in pos[a][k]], [round(float(v), 2) for v in pos[b][k]]],
                          "held": bool(d[k] >= f.separation)})
    return {"separation_m": f.separation, "pairs": pairs, "vehicles": vehicles, "makespan_s": round(float(end - start), 2),
            "ok": all(p["held"] for p in pairs) and all(v["ok"] for v in vehicles.values())}


def named(values: list[str]) -> dict[str, str]:
    return dict(v.split("=", 1) for v in values or [])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scenario", type=Path)
    ap.add_argument("--log", action="append", required=True, metavar="NAME=FILE|DIR")
    ap.add_argument("--solo", action="append", default=[], metavar="NAME=FILE|DIR",
                    help="a vehicle's log of its flight on its own (the makespan bar)")
    ap.add_argument("--separation", type=float, default=None)
    ap.add_argument("--utc-offset", action="append", default=[], metavar="NAME=SECONDS",
                    help="the vehicle's UTC less the true one (subtracted from its log's GPS time)")
    ap.add_argument("--offsets-from", default=None, metavar="FLY.JSON",
                    help="--utc-offset for every vehicle from fleet_sitl.py's fly.json (its median)")
    ap.add_argument("--boot-utc", action="append", default=[], metavar="NAME=SECONDS",
                    help="the wall time at the vehicle's boot, for a log without GPS time (PX4 SIH)")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    f = Fleet(args.scenario)
    if args.separation is not None:
        f.separation = args.separation
    offsets = {n: float(v) for n, v in named(args.utc_offset).items()}
    boots = {n: (float(v), 1.0) for n, v in named(args.boot_utc).items()}
    if args.offsets_from:
        flown = json.loads(Path(args.offsets_from).read_text())
        offsets = {**{n: v["median_s"] for n, v in flown.get("utc_offsets", {}).items()}, **offsets}
        boots = {**{n: (v["boot_utc_s"], v["rate"]) for n, v in flown.get("boot_clocks", {}).items()}, **boots}
    doc = check(f, named(args.log), offsets, boots)
    if args.solo:
        solo = {}
        for name, where in named(args.solo).items():
            log = read(newest(where), (0.0, 1.0))  # (a duration: the boot clock will do)
            a, b = flight_window(log)
            solo[name] = round(float(b - a), 2)
        doc["solo_s"] = solo
        doc["makespan_ratio"] = round(float(doc["makespan_s"] / max(solo.values())), 3)
        doc["ok"] = bool(doc["ok"] and doc["makespan_ratio"] <= 1.5)
    if args.json:
        Path(args.json).write_text(json.dumps(doc, indent=1) + "\n")
    for p in doc["pairs"]:
        print(f"{p['pair'][0]} and {p['pair'][1]}: closest {p['closest_m']:.2f} m at {p['t_s']:.1f} s "
              f"({'held' if p['held'] else 'LOST'}, separation {doc['separation_m']:g} m)")
    for n, v in doc["vehicles"].items():
        print(f"{n}: {v['flight_s']:.1f} s armed, closest to an obstacle {v['closest_obstacle_m']} m (wingspan "
              f"{v['wingspan_m']:g}), outside the area {v['outside_area_m']} m, goals missed by {v['goals_missed_by_m']} m, "
              f"GPS clock fit within {v['clock']['residual_max_s']:.3f} s: {'pass' if v['ok'] else 'FAIL'}")
    print(f"makespan {doc['makespan_s']:.1f} s" + (f", alone {doc['solo_s']}, ratio {doc['makespan_ratio']:.3f}"
                                                   if "solo_s" in doc else ""))
    print("every bar: " + ("pass" if doc["ok"] else "FAIL"))
    return 0 if doc["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
