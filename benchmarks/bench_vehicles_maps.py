"""The vehicles-and-maps bars: a plane on the city map, a town of buildings of mixed heights,
and the HTML view of the paper plan in a real browser.

    python benchmarks/bench_vehicles_maps.py            # all three bars, about 20 s
    python benchmarks/bench_vehicles_maps.py --json -   # the measurements as JSON on stdout
    python benchmarks/bench_vehicles_maps.py --bars plane,heights

1. plane (`missions/city_plane.yaml`: the city map, `type: plane`, 12 m/s, landing at every
   goal): for every planner and query, the mission `mavplan plan` writes must have `.plan`
   `vehicleType` 1, a landing sequence (DO_LAND_START, approach waypoints, NAV_LAND last, the
   approach waypoint no steeper above the touchdown than PX4's FW_LND_ANG), no turn tighter
   than v^2 / (g tan 45 degrees) (measured here on the flown waypoints, corner to corner), and
   MAVSDK's `import_qgroundcontrol_mission` must read it back item for item. A path for which
   no flyable mission exists counts as a failure of the bar.
2. heights (`missions/town.yaml`: 30 buildings, 15 low enough to fly over at 30 m): exactly the
   15 taller ones block and are fenced, and every query's path is shorter than with every
   building blocking (the same map with the heights taken away).
3. html (the paper plan, `mavplan plan --formats html`): headless Chromium loads the file,
   takes a screenshot (obstacles and paths must be drawn: pixels of the obstacle and path
   colours), and the page's DOM (as its scripts leave it) must hold the 5 queries with each
   path's waypoints, numbered with the .plan's sequence numbers, for every planner. Skipped,
   and said so, where Chromium is missing.

Exit status 1 if a bar that ran fails.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from pymavlink import mavutil

ROOT = Path(__file__).resolve().parent.parent
MISSIONS = ROOT / "missions"
PEERS = ROOT / "tests" / "peers"
M = mavutil.mavlink
PLANNERS = ("prm", "voronoi", "visibility")


def flyable_radius(points: np.ndarray) -> float:
    """The largest radius a vehicle can fly this polyline with, corner to corner: leg i allows
    r <= length_i / (tan(turn_i / 2) + tan(turn_i+1 / 2)) (collinear points are not corners)."""
    p = np.asarray(points, float)
    p = p[np.r_[True, np.hypot(*np.diff(p, axis=0).T) > 1e-9]]
    while True:
        if len(p) < 3:
            return math.inf
        d = np.diff(p, axis=0)
        h = np.arctan2(d[:, 1], d[:, 0])
        turn = np.abs((np.diff(h) + np.pi) % (2 * np.pi) - np.pi)
        straight = np.flatnonzero(turn < 1e-9)
        if not len(straight):
            break
        p = np.delete(p, straight + 1, axis=0)
    t = np.tan(turn / 2)
    return float(np.min(np.hypot(*d.T) / (np.r_[0.0, t] + np.r_[t, 0.0])))


def local(scenario, lat, lon) -> np.ndarray:
    return np.asarray(scenario.frame.to_local(np.asarray(lat, float), np.asarray(lon, float)), float).reshape(-1, 2)


def _plan(scenario_path: Path, planner: str, out: Path, extra: tuple[str, ...] = ()) -> dict:
    cmd = [sys.executable, "-m", "mavplan", "plan", str(scenario_path), "--planner", planner, "--out", str(out),
           "--no-figures", *extra]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    doc = json.loads((out / "result.json").read_text()) if (out / "result.json").exists() else {"results": []}
    return {"returncode": proc.returncode, "stderr": proc.stderr, "doc": doc}


# --------------------------------------------------------------------------- bar 1: plane


class Importer:
    """MAVSDK's .plan importer in a subprocess (tests/peers/mavsdk_import.py)."""

    def __init__(self):
        self.proc = subprocess.Popen([sys.executable, str(PEERS / "mavsdk_import.py")], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        hello = json.loads(self.proc.stdout.readline())
        assert hello.get("ready") == ["ardupilot", "px4"], hello

    def load(self, path: Path, autopilot: str) -> dict:
        self.proc.stdin.write(json.dumps({"path": str(path), "autopilot": autopilot, "kind": "plan"}) + "\n")
        self.proc.stdin.flush()
        return json.loads(self.proc.stdout.readline())

    def close(self) -> None:
        self.proc.kill()
        self.proc.wait(timeout=10)


def bar_plane() -> dict:
    from mavplan.formats.qgc_plan import read_plan
    from mavplan.scenario.files import load_scenario

    path = MISSIONS / "city_plane.yaml"
    scenario = load_scenario(path)
    v = scenario.vehicle
    radius = v.speed ** 2 / (9.80665 * math.tan(math.radians(v.max_bank_deg)))
    rows, importer = [], Importer()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            for planner in PLANNERS:
                out = Path(tmp) / planner
                run = _plan(path, planner, out)
                for r in run["doc"]["results"]:
                    q = r["query"]
                    plan_file = out / f"{planner}_q{q}.plan"
                    row = {"planner": planner, "query": q, "found": r["found"], "mission": plan_file.exists()}
                    if plan_file.exists():
                        doc = json.loads(plan_file.read_text())
                        mission = read_plan(plan_file)
                        items = mission.planned_items()
                        cmds = [it.command for it in items]
                        row["vehicleType"] = doc["mission"]["vehicleType"]
                        land_start = cmds.index(M.MAV_CMD_DO_LAND_START) if M.MAV_CMD_DO_LAND_START in cmds else -1
                        approach = items[-2]
                        touch = items[-1]
                        dist = float(np.hypot(*(local(scenario, approach.x, approach.y)[0]
                                                - local(scenario, touch.x, touch.y)[0])))
                        row["landing_sequence"] = (land_start >= 0 and cmds[-1] == M.MAV_CMD_NAV_LAND
                                                   and cmds.count(M.MAV_CMD_DO_LAND_START) == 1
                                                   and all(c == M.MAV_CMD_NAV_WAYPOINT for c in cmds[land_start + 1:-1])
                                                   and len(cmds) - land_start - 2 >= 1)
                        row["approach_slope_deg"] = math.degrees(math.atan2(approach.z - touch.z, dist))
                        row["takeoff_pitch_deg"] = items[0].param1 if cmds[0] == M.MAV_CMD_NAV_TAKEOFF else None
                        # the flown track: the start, then every position item after the take-off
                        start = np.asarray(r["start"], float)
                        flown = [start, local(scenario, items[0].x, items[0].y)[0]] + \
                            [local(scenario, it.x, it.y)[0] for it in items[1:]
                             if it.command in (M.MAV_CMD_NAV_WAYPOINT, M.MAV_CMD_NAV_LAND)]
                        row["flyable_radius_m"] = flyable_radius(np.asarray(flown))
                        got = importer.load(plan_file, v.autopilot)
                        ours = mission.mission
                        row["mavsdk_reads"] = "error" not in got and len(got["mission_items"]) == len(ours) and all(
                            g[2] == o.command and abs(g[9] / 1e7 - o.x) < 2e-7 if o.frame != M.MAV_FRAME_MISSION else
                            g[2] == o.command for g, o in zip(got["mission_items"], ours))
                    rows.append(row)
    finally:
        importer.close()
    ok_rows = [r for r in rows if r.get("mission")]
    passed = (len(rows) == 3 * len(scenario.queries) and len(ok_rows) == len(rows)
              and all(r["vehicleType"] == 1 and r["landing_sequence"] and r["mavsdk_reads"]
                      and r["flyable_radius_m"] >= radius * (1 - 1e-6) and r["approach_slope_deg"] <= 5.1
                      for r in ok_rows))
    return {"bar": "plane", "turn_radius_m": radius, "paths": rows, "missions": len(ok_rows),
            "paths_total": len(rows), "pass": passed}


# --------------------------------------------------------------------------- bar 2: heights


def bar_heights() -> dict:
    import yaml

    from mavplan.formats.qgc_plan import read_plan
    from mavplan.mission.fence_items import fence_shapes
    from mavplan.scenario.files import load_scenario

    path = MISSIONS / "town.yaml"
    scenario = load_scenario(path)
    alt, clearance = scenario.vehicle.altitude, scenario.vehicle.vertical_clearance
    tall = {i for i, ob in enumerate(scenario.obstacles) if ob.height + clearance > alt}
    doc = yaml.safe_load(path.read_text())
    flat_doc = dict(doc, obstacles=[{k: v for k, v in ob.items() if k != "height_m"} for ob in doc["obstacles"]],
                    name="town_flat")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        flat = Path(tmp) / "town_flat.yaml"
        flat.write_text(yaml.safe_dump(flat_doc))
        for planner in PLANNERS:
            with_h = _plan(path, planner, Path(tmp) / planner)
            without = _plan(flat, planner, Path(tmp) / f"{planner}_flat")
            for r, f in zip(with_h["doc"]["results"], without["doc"]["results"]):
                row = {"planner": planner, "query": r["query"], "blocking": sorted(r.get("blocking", [])),
                       "length_m": r["smoothed_length_m"], "all_blocking_length_m": f["smoothed_length_m"]}
                plan_file = Path(tmp) / planner / f"{planner}_q{r['query']}.plan"
                shapes = fence_shapes(read_plan(plan_file).fence) if plan_file.exists() else []
                exclusions = [s for s in shapes if not s.inclusion]
                # which buildings the exclusion polygons are: each holds one building's centroid
                held = set()
                for s in exclusions:
                    ring = local(scenario, [p[0] for p in s.points], [p[1] for p in s.points])
                    import shapely

                    poly = shapely.Polygon(ring)
                    held |= {i for i, ob in enumerate(scenario.obstacles)
                             if poly.buffer(0.05).contains(shapely.Polygon(ob.points))}
                row["fenced"] = sorted(held)
                row["fence_exclusions"] = len(exclusions)
                rows.append(row)
    passed = bool(rows) and all(set(r["blocking"]) == tall and set(r["fenced"]) == tall
                                and r["fence_exclusions"] == len(tall) and r["length_m"] is not None
                                and r["length_m"] < r["all_blocking_length_m"] - 1e-6 for r in rows)
    return {"bar": "heights", "buildings": len(scenario.obstacles), "taller": len(tall), "altitude_m": alt,
            "paths": rows, "pass": passed}


# --------------------------------------------------------------------------- bar 3: html


def bar_html() -> dict:
    sys.path.insert(0, str(ROOT / "tests"))
    from browser_support import find_chromium, load, read_dom
    from PIL import Image

    chromium = find_chromium()
    if chromium is None:
        return {"bar": "html", "skipped": "no Chromium found (Debian: apt-get install chromium)", "pass": None}
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "paper"
        run = _plan(ROOT / "missions" / "paper.yaml", "all", out, ("--formats", "html,plan"))
        html = out / "plan.html"
        shot = Path(tmp) / "shot.png"
        t0 = time.perf_counter()
        page = read_dom(load(chromium, html, shot))
        seconds = time.perf_counter() - t0
        px = np.asarray(Image.open(shot).convert("RGB")).reshape(-1, 3).astype(int)
        obstacle_px = int(np.sum(np.all(np.abs(px - (139, 26, 26)) < 12, axis=1)))
        path_px = sum(int(np.sum(np.all(np.abs(px - _rgb(c)) < 16, axis=1))) for c in page.path_colours)
        results = run["doc"]["results"]
        plans = {(r["planner"], r["query"]): read_plan_seqs(out / f"{r['planner']}_q{r['query']}.plan")
                 for r in results if r["found"]}
        expected = {(r["planner"], r["query"]): len(r["smoothed"]) for r in results if r["found"]}
        got = {k: len(v) for k, v in page.paths.items()}
        # the numbers on the waypoints are the missions' NAV_WAYPOINT sequence numbers (after
        # which a mission may fly the path back before its RTL)
        seqs_match = all([s for s in page.paths[k] if s >= 0] == plans[k][:len(page.paths[k])]
                         for k in plans if k in page.paths)
        size = html.stat().st_size
    planners = sorted({p for p, _ in page.paths})
    passed = (page.ready and sorted(set(page.queries)) == [0, 1, 2, 3, 4] and got == expected and len(got) == 15
              and seqs_match and obstacle_px > 1000 and path_px > 1000 and run["returncode"] == 0)
    return {"bar": "html", "chromium": chromium, "html_bytes": size, "queries_in_dom": len(set(page.queries)),
            "planners_in_dom": planners, "paths_in_dom": len(got), "waypoints_match": got == expected,
            "seqs_match": seqs_match, "obstacle_pixels": obstacle_px, "path_pixels": path_px,
            "layers": page.toggles, "seconds": seconds, "pass": passed}


def read_plan_seqs(path: Path) -> list[int]:
    """Mission seq numbers of a .plan's NAV_WAYPOINTs (ArduPilot: home is seq 0)."""
    from mavplan.formats.qgc_plan import read_plan

    mission = read_plan(path)
    return [it.seq for it in mission.mission if it.command == M.MAV_CMD_NAV_WAYPOINT
            and not (mission.has_home_item and it.seq == 0)]


def _rgb(colour: str) -> np.ndarray:
    c = colour.lstrip("#")
    return np.array([int(c[k:k + 2], 16) for k in (0, 2, 4)])


BARS = {"plane": bar_plane, "heights": bar_heights, "html": bar_html}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bars", default=",".join(BARS), help="comma separated from " + ", ".join(BARS))
    ap.add_argument("--json", default=None, metavar="FILE", help="write the measurements as JSON ('-': stdout)")
    args = ap.parse_args(argv)
    out, failed = [], False
    for name in args.bars.split(","):
        res = BARS[name.strip()]()
        out.append(res)
        verdict = "SKIP" if res["pass"] is None else ("PASS" if res["pass"] else "FAIL")
        failed |= res["pass"] is False
        print(f"{name}: {verdict} {_summary(res)}", file=sys.stderr)
    if args.json:
        text = json.dumps(out, indent=1, default=float)
        (sys.stdout.write(text + "\n") if args.json == "-" else Path(args.json).write_text(text + "\n"))
    return 1 if failed else 0


def _summary(res: dict) -> str:
    if res["bar"] == "plane":
        ok = [r for r in res["paths"] if r.get("mission")]
        tight = min((r["flyable_radius_m"] for r in ok), default=math.nan)
        steep = max((r["approach_slope_deg"] for r in ok), default=math.nan)
        lines = [f"{res['missions']} of {res['paths_total']} paths have a mission; vehicleType "
                 f"{sorted({r['vehicleType'] for r in ok})}; landing sequence in "
                 f"{sum(r['landing_sequence'] for r in ok)}; tightest turn {tight:.2f} m against the "
                 f"{res['turn_radius_m']:.2f} m radius; steepest approach {steep:.2f} deg; MAVSDK reads "
                 f"{sum(r['mavsdk_reads'] for r in ok)}"]
        lines += [f"  {r['planner']} query {r['query']}: no mission" for r in res["paths"] if not r.get("mission")]
        return "\n".join(lines)
    if res["bar"] == "heights":
        lines = [f"{res['taller']} of {res['buildings']} buildings block at {res['altitude_m']:g} m"]
        for r in res["paths"]:
            lines.append(f"  {r['planner']:>10} q{r['query']}: {len(r['blocking'])} block, {r['fence_exclusions']} "
                         f"fenced, {r['length_m']:.1f} m against {r['all_blocking_length_m']:.1f} m all blocking")
        return "\n".join(lines)
    if res.get("skipped"):
        return res["skipped"]
    return (f"{res['queries_in_dom']} queries and {res['paths_in_dom']} paths ({', '.join(res['planners_in_dom'])}) "
            f"in the DOM, waypoints match: {res['waypoints_match']}, seq numbers match the .plan: {res['seqs_match']}; "
            f"screenshot: {res['obstacle_pixels']} obstacle and {res['path_pixels']} path pixels; "
            f"{res['html_bytes'] / 1024:.0f} KB; layers {', '.join(res['layers'])}; Chromium {res['seconds']:.1f} s")


if __name__ == "__main__":
    sys.exit(main())
