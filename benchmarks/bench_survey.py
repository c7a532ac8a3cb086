"""The survey speed bar: `mavplan survey` on a 1 km2 polygon with 50 obstacles in under 5 s.

A generated map (mavplan.scenario.generate, seed 0: 50 circles and convex polygons covering
about 6 % of a 1.1 km square) with a survey polygon of exactly 1 km2 (a 1000 m square with a
notch cut out of one side and a tab added to another: concave), lanes 25 m apart, take-off at a corner.
Each run is the whole command in a fresh process (`python -m mavplan survey`, figures and every
mission file included), timed from the outside; the runs' median, spread and the survey's own
figures are printed.

    python benchmarks/bench_survey.py            # 5 runs
    python benchmarks/bench_survey.py --runs 10 --json -
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import shapely
import yaml

from mavplan.scenario.generate import generate_document

BAR_S = 5.0
SPACING_M = 25.0
MAX_ITEMS = 5000  # 1 km2 at 25 m is 40 km of lanes: more items than an autopilot's default


def scenario_document(seed: int = 0) -> dict:
    doc = generate_document(50, 1100.0, n_queries=1, seed=seed, coverage=0.06)
    # 1000 m x 1000 m less a 200 m x 100 m notch, plus a 100 m x 200 m tab: 1 000 000 m2
    ring = [[50, 50], [1050, 50], [1050, 1050], [650, 1050], [650, 950], [450, 950], [450, 1050], [50, 1050]]
    extra = [[50, 400], [50, 600], [-50, 600], [-50, 400]]
    poly = shapely.union_all([shapely.Polygon(ring), shapely.Polygon(extra)])
    area = 1100.0 - 0.0
    doc["area"] = [[-80, -30], [area + 30, -30], [area + 30, area + 30], [-80, area + 30]]
    doc["surveys"] = [{"name": "square-km", "polygon": [list(map(float, p)) for p in poly.exterior.coords[:-1]],
                       "spacing": SPACING_M, "start": [20.0, 20.0]}]
    doc["obstacles"] = [ob for ob in doc["obstacles"] if _inside(ob, doc["area"])]
    return doc


def _inside(ob: dict, area) -> bool:
    box = shapely.Polygon(area)
    shape = shapely.Point(ob["circle"]["center"]).buffer(ob["circle"]["radius"]) if "circle" in ob \
        else shapely.Polygon(ob["polygon"])
    return bool(box.contains(shape.buffer(5.0)))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--json", default=None, help="write the measurements as JSON to FILE ('-': stdout)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "km2.yaml"
        doc = scenario_document()
        path.write_text(yaml.safe_dump(doc))
        area = shapely.Polygon(doc["surveys"][0]["polygon"]).area
        times, result = [], None
        for _ in range(args.runs):
            t0 = time.perf_counter()
            proc = subprocess.run([sys.executable, "-m", "mavplan", "survey", str(path), "--out", f"{tmp}/out",
                                   "--max-items", str(MAX_ITEMS)], capture_output=True, text=True)
            times.append(time.perf_counter() - t0)
            if proc.returncode != 0:
                print(proc.stderr, file=sys.stderr)
                return 1
            result = json.loads((Path(tmp) / "out" / "result.json").read_text())["surveys"][0]
    summary = {"polygon_m2": round(area), "obstacles": len(doc["obstacles"]), "spacing_m": SPACING_M,
               "runs_s": [round(t, 3) for t in times], "median_s": round(statistics.median(times), 3),
               "min_s": round(min(times), 3), "max_s": round(max(times), 3),
               "survey": {k: result[k] for k in ("lanes", "cells", "length_m", "coverage", "items", "min_clearance_m",
                                                 "length_bound_ratio", "timings_s")}}
    ok = summary["max_s"] < BAR_S
    print(f"mavplan survey, 1 km2 polygon ({summary['polygon_m2']:,} m2), {summary['obstacles']} obstacles, lanes "
          f"{SPACING_M:g} m apart: median {summary['median_s']:.2f} s, {summary['min_s']:.2f} - {summary['max_s']:.2f} s "
          f"over {args.runs} runs -> {'PASS' if ok else 'FAIL'} (bar: under {BAR_S:g} s)")
    s = summary["survey"]
    print(f"  {s['lanes']} lanes in {s['cells']} cells, {s['length_m']:.0f} m ({s['length_bound_ratio']:.3f} x free area / "
          f"spacing), coverage {100 * s['coverage']:.2f} %, {s['items']} items, clearance {s['min_clearance_m']:.2f} m; "
          f"inside the command: {s['timings_s']}")
    if args.json:
        text = json.dumps(summary, indent=1)
        (sys.stdout.write(text + "\n") if args.json == "-" else Path(args.json).write_text(text + "\n"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
