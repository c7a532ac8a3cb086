"""mavplan's survey beside a QGC-style one (mavplan.planning.survey.qgc_style: transects across
the polygon from its first to its last edge crossing, obstacles ignored, as QGroundControl's
SurveyComplexItem lays them) on the repository's own maps: the whole area less a margin of ten
metres as the survey polygon, lanes at the spacing given below, at mavplan's lane angle for both.

Both are measured the same way: coverage of the polygon less the obstacles grown by the
wingspan by the camera-on legs widened by half the spacing; length from the first lane's entry
to the last lane's exit; and, for the QGC-style survey, the metres of its path (transects and
turns) inside an obstacle's wingspan and the transects that cross one. Planes' maps are
surveyed as multicopters here (the layout is the comparison).

    python benchmarks/compare_qgc_survey.py --table docs/surveys_qgc_table.md --figure docs/survey_vs_qgc.png
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import shapely

from mavplan.planning.survey import plan_survey
from mavplan.planning.survey.qgc_style import qgc_style
from mavplan.scenario.documents import read_document
from mavplan.scenario.files import parse_scenario

ROOT = Path(__file__).resolve().parent.parent
MARGIN_M = 10.0
MAPS = [("missions/paper.yaml", 10.0), ("missions/town.yaml", 20.0), ("missions/maze.yaml", 20.0),
        ("missions/city.yaml", 20.0), ("benchmarks/data/plane_maps/plane-field-1.yaml", 25.0),
        ("benchmarks/data/plane_maps/plane-field-2.yaml", 25.0), ("benchmarks/data/plane_maps/plane-field-3.yaml", 25.0),
        ("benchmarks/data/survey_maps/l-field.yaml", 20.0), ("benchmarks/data/survey_maps/l-field-2.yaml", 20.0)]
FIGURE_MAP = "missions/town.yaml"


def surveyed(path: Path, spacing: float):
    """The map with a survey of its area less MARGIN_M (a map that has a survey keeps its own),
    flown by a multicopter."""
    doc = read_document(path, str(path))
    doc["vehicle"] = {**doc["vehicle"], "type": "multicopter"}
    if "surveys" not in doc:
        area = parse_scenario(doc, label=str(path), base_dir=path.parent, default_name=path.stem).area_polygon
        ring = shapely.get_coordinates(area.buffer(-MARGIN_M, join_style="mitre").exterior)[:-1]
        doc["surveys"] = [{"name": "area", "polygon": [[float(x), float(y)] for x, y in ring], "spacing": spacing}]
    return parse_scenario(doc, label=str(path), base_dir=path.parent, default_name=path.stem)


def lawnmower_length(plan) -> float:
    legs = plan.route.legs
    lanes = [k for k, leg in enumerate(legs) if leg.kind == "lane"]
    first, last = legs[lanes[0]].first, legs[lanes[-1]].last
    p = plan.route.path[first:last + 1]
    return float(np.sum(np.hypot(*np.diff(p, axis=0).T)))


def compare(rel: str, spacing: float):
    scenario = surveyed(ROOT / rel, spacing)
    plan = plan_survey(scenario, 0)
    qgc = qgc_style(plan.region.polygon, plan.region.target, plan.world.blocked, plan.settings.heading,
                    plan.settings.spacing)
    row = {"map": rel, "obstacles_blocking": len(plan.world.obstacles), "polygon_m2": round(plan.region.polygon.area),
           "free_m2": round(plan.region.target.area), "spacing_m": spacing, "angle_deg": round(plan.settings.heading, 1),
           "mavplan": {"coverage": round(plan.coverage.fraction, 4), "length_m": round(lawnmower_length(plan)),
                       "lanes": len(plan.route.lanes), "cells": len(plan.order),
                       "min_clearance_m": round(plan.min_clearance_m, 3)},
           "qgc_style": {"coverage": round(qgc.coverage, 4), "length_m": round(qgc.length_m), "transects":
                         len(qgc.transects), "through_obstacles_m": round(qgc.through_m, 1),
                         "transects_through_obstacles": qgc.transects_through}}
    return row, plan, qgc


def table(rows) -> str:
    head = ("| map | blocking obstacles | free m² (polygon m²) | spacing | mavplan: coverage | length | lanes (cells) | "
            "QGC-style: coverage | length | inside an obstacle's wingspan | transects through obstacles |\n"
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n")
    lines = []
    for r in rows:
        m, q = r["mavplan"], r["qgc_style"]
        lines.append(f"| {Path(r['map']).stem} | {r['obstacles_blocking']} | {r['free_m2']:,} ({r['polygon_m2']:,}) | "
                     f"{r['spacing_m']:g} m | {100 * m['coverage']:.2f} % | {m['length_m']:,} m | {m['lanes']} "
                     f"({m['cells']}) | {100 * q['coverage']:.2f} % | {q['length_m']:,} m | "
                     f"{q['through_obstacles_m']:,.0f} m | {q['transects_through_obstacles']} of {q['transects']} |")
    return head + "\n".join(lines) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--table", default=None, help="write the markdown table to FILE")
    ap.add_argument("--figure", default=None, help=f"draw {Path(FIGURE_MAP).stem}'s comparison to FILE (.png)")
    ap.add_argument("--json", default=None, help="write the rows as JSON to FILE ('-': stdout)")
    args = ap.parse_args()
    rows = []
    for rel, spacing in MAPS:
        row, plan, qgc = compare(rel, spacing)
        rows.append(row)
        if args.figure and rel == FIGURE_MAP:
            from mavplan.figures.survey import comparison_figure

            comparison_figure(plan, qgc, args.figure)
    text = table(rows)
    print(text)
    if args.table:
        Path(args.table).write_text(text)
    if args.json:
        out = json.dumps(rows, indent=1)
        (sys.stdout.write(out + "\n") if args.json == "-" else Path(args.json).write_text(out + "\n"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
