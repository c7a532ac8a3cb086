"""The survey bars on a field, read from the .plan that `mavplan survey` writes, independently of
mavplan (tests/survey_check.py: the .plan as JSON, pyproj's own frame, the scenario's YAML, a
sampled coverage):

- the camera-on legs, each widened by half the spacing, cover at least 98 % of the polygon less
  the obstacles grown by the wingspan;
- no leg of the whole mission (take-off, every waypoint, the RTL leg home) comes within the
  wingspan of a raw obstacle;
- the mission is at most 1.25 x (free area / spacing) long (the waypoints' path from take-off
  to its last waypoint, and with the RTL leg home, both given).

    python benchmarks/check_survey.py                                  # the L-shaped field
    python benchmarks/check_survey.py FIELD.yaml --survey 0 --json out.json
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from survey_check import Field, print_bars, raster_coverage, read_plan  # noqa: E402

FIELD = ROOT / "benchmarks" / "data" / "survey_maps" / "l-field.yaml"
COVERAGE_BAR = 0.98
LENGTH_BAR = 1.25


def check(field_path: Path, survey: int, out: Path, planner: str = "visibility") -> dict:
    proc = subprocess.run([sys.executable, "-m", "mavplan", "survey", str(field_path), "--survey", str(survey),
                           "--out", str(out), "--planner", planner], capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"mavplan survey failed: {proc.stderr.strip()}")
    field = Field.read(field_path, survey)
    legs = read_plan(out / f"survey{survey}.plan", field.origin)
    target = field.target()
    fraction, samples = raster_coverage(target, legs.camera_legs, field.spacing / 2, step=0.5)
    rtl = bool(len(legs.points) > 1 and abs(legs.points[-1] - legs.points[0]).max() < 1e-6)
    waypoints_m = float(sum(((legs.points[1:] - legs.points[:-1]) ** 2).sum(axis=1) ** 0.5)) if not rtl else \
        float(sum(((legs.points[1:-1] - legs.points[:-2]) ** 2).sum(axis=1) ** 0.5))
    bound = target.area / field.spacing
    mavplan = json.loads((out / "result.json").read_text())["surveys"][0]
    doc = {"field": str(field_path.relative_to(ROOT) if field_path.is_relative_to(ROOT) else field_path),
           "survey": survey, "planner": planner, "polygon_m2": round(field.polygon.area, 1),
           "free_m2": round(target.area, 1), "spacing_m": field.spacing, "wingspan_m": field.wingspan,
           "lanes": int(len(legs.camera_legs)), "plan_items": legs.items,
           "coverage": round(fraction, 5), "samples": samples, "coverage_mavplan": mavplan["coverage"],
           "min_clearance_m": round(field.clearance(legs.points), 4),
           "length_m": round(waypoints_m, 1), "length_with_rtl_m": round(legs.length_m, 1),
           "free_area_over_spacing_m": round(bound, 1), "length_ratio": round(waypoints_m / bound, 4),
           "length_with_rtl_ratio": round(legs.length_m / bound, 4), "angle_deg": mavplan["angle_deg"],
           "cells": mavplan["cells"], "flight_time_s": mavplan["flight_time_s"]}
    doc["bars"] = {"coverage >= 98 %": bool(doc["coverage"] >= COVERAGE_BAR),
                   "every leg keeps the wingspan": bool(doc["min_clearance_m"] >= field.wingspan),
                   "length <= 1.25 x free area / spacing": bool(doc["length_ratio"] <= LENGTH_BAR)}
    return doc


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("field", nargs="?", default=str(FIELD))
    ap.add_argument("--survey", type=int, default=0)
    ap.add_argument("--planner", default="visibility")
    ap.add_argument("--out", default=None, help="keep mavplan's output in DIR")
    ap.add_argument("--json", default=None, help="write the figures as JSON to FILE ('-': stdout)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        doc = check(Path(args.field).resolve(), args.survey, Path(args.out or tmp), args.planner)
    print(f"{doc['field']} survey {doc['survey']}: {doc['lanes']} lanes at {doc['angle_deg']:.0f} degrees in "
          f"{doc['cells']} cells, {doc['plan_items']} .plan items")
    print(f"  coverage (sampled every 0.5 m, {doc['samples']:,} points): {100 * doc['coverage']:.2f} % "
          f"(mavplan says {100 * doc['coverage_mavplan']:.2f} %)")
    print(f"  least clearance of any leg from a raw obstacle: {doc['min_clearance_m']:.3f} m (wingspan "
          f"{doc['wingspan_m']:g} m)")
    print(f"  length {doc['length_m']:.0f} m = {doc['length_ratio']:.3f} x free area / spacing "
          f"({doc['free_area_over_spacing_m']:.0f} m); with the RTL leg home {doc['length_with_rtl_m']:.0f} m = "
          f"{doc['length_with_rtl_ratio']:.3f} x")
    return print_bars(doc, args.json)


if __name__ == "__main__":
    sys.exit(main())
