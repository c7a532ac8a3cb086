"""Roadmap planners with their default settings on hard maps: do they find every path, and how
close to the optimum do their smoothed paths come?

    python benchmarks/bench_roadmaps.py                  # bars, about a minute
    python benchmarks/bench_roadmaps.py --seeds 5 --json roadmaps.json
    python benchmarks/bench_roadmaps.py --planner voronoi --param voronoi.sites=random   # other settings

Maps: the built-in scenarios (paper, city, maze) and the generated hard-map family of
mavplan.scenario.hardmaps (narrow passages, U-shaped traps, spirals, dense fields; seeds 0-2 of each).
Each planner runs with its defaults (a scenario's own `planners:` section is ignored; --param
sets others), seeds 0..--seeds-1, every query. The optimum is the visibility planner's length.

Bars, per planner: every query that has a path is found (none is missed), and the worst
smoothed length / optimum over all maps, queries and seeds is at most 1.02. Timings (median
build, median and worst query + smoothing) are printed too. And no-path answers as a user
gets them (`mavplan plan --json`): a walled-in goal exits 3 with no_path_reason "unreachable"
for every planner; a passage that the paper's Voronoi with 20 sites misses exits 3 with
"planner". Exit status 1 if a bar fails.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
WORST_BAR = 1.02
BUILTIN = ["paper.yaml", "city.yaml", "maze.yaml"]


def maps(hard_seeds: int):
    from mavplan.scenario.hardmaps import HARD_KINDS, hard_scenario
    from mavplan.scenario.files import load_scenario

    for name in BUILTIN:
        yield name, load_scenario(str(REPO / "missions" / name))
    for kind in HARD_KINDS:
        for seed in range(hard_seeds):
            yield f"{kind}-s{seed}", hard_scenario(kind, seed)


def parse_params(items: list[str]) -> dict[str, dict[str, str]]:
    out: dict[str, dict[str, str]] = {}
    for item in items:
        key, _, value = item.partition("=")
        planner, _, name = key.partition(".")
        out.setdefault(planner, {})[name] = value
    return out


def measure(planners: list[str], seeds: int, hard_seeds: int, params: dict) -> dict:
    from mavplan.planning.pipeline import run_planner
    from mavplan.world.free_space import World

    rows = []
    for name, scenario in maps(hard_seeds):
        scenario = dataclasses.replace(scenario, planners={})  # defaults, not the file's own settings
        world = World.from_scenario(scenario)
        optimum = [r.length_m if r.found else None for r in run_planner(scenario, world, "visibility").results]
        for planner in planners:
            for seed in range(seeds):
                run = run_planner(scenario, world, planner, seed=seed, params=params.get(planner))
                for r in run.results:
                    best = optimum[r.query]
                    rows.append({"map": name, "planner": planner, "seed": seed, "query": r.query,
                                 "has_path": best is not None, "found": r.found,
                                 "ratio": r.smoothed_length_m / best if r.found and best else None,
                                 "build_s": r.build_s, "query_s": r.query_s + r.smooth_s,
                                 "reason": r.no_path_reason})
    return summarise(rows, planners)


def summarise(rows: list[dict], planners: list[str]) -> dict:
    out = {"rows": rows, "planners": {}}
    for planner in planners:
        mine = [r for r in rows if r["planner"] == planner]
        missed = [r for r in mine if r["has_path"] and not r["found"]]
        ratios = [r["ratio"] for r in mine if r["ratio"] is not None]
        worst = max((r for r in mine if r["ratio"] is not None), key=lambda r: r["ratio"], default=None)
        by_map: dict[str, float] = {}
        for r in mine:
            if r["ratio"] is not None:
                by_map[r["map"]] = max(by_map.get(r["map"], 0.0), r["ratio"])
        out["planners"][planner] = {
            "queries": len(mine), "missed": len(missed),
            "missed_where": sorted({f"{r['map']} q{r['query']} seed {r['seed']}" for r in missed}),
            "median_ratio": statistics.median(ratios) if ratios else None,
            "worst_ratio": worst["ratio"] if worst else None,
            "worst_where": f"{worst['map']} q{worst['query']} seed {worst['seed']}" if worst else None,
            "worst_by_map": by_map,
            "build_median_ms": 1e3 * statistics.median(r["build_s"] for r in mine),
            "query_median_ms": 1e3 * statistics.median(r["query_s"] for r in mine),
            "query_worst_ms": 1e3 * max(r["query_s"] for r in mine),
        }
    return out


def box(x0: float, y0: float, x1: float, y1: float) -> dict:
    return {"polygon": [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]}


def no_path_answers(tmp: Path) -> dict:
    """`mavplan plan --planner all` on a walled-in goal, and a passage the paper's 20-site
    Voronoi misses: exit codes and results[].no_path_reason, as a user sees them."""
    import subprocess

    import yaml

    origin = {"lat": -35.363262, "lon": 149.165237, "alt": 584.0}
    walled = [box(60, 60, 80, 62), box(60, 78, 80, 80), box(60, 60, 62, 80), box(78, 60, 80, 80)]
    cases = {"walled-in goal": (walled, [{"start": [10, 10], "goal": [70, 70]}], ["--planner", "all"]),
             "missed passage": ([box(48, -5, 52, 46.5), box(48, 53.5, 52, 105)],
                                [{"start": [10, 20], "goal": [90, 80]}],
                                ["--planner", "voronoi", "--param", "voronoi.preset=paper", "--param",
                                 "voronoi.points=20"])}
    out = {}
    for name, (obstacles, queries, args) in cases.items():
        doc = {"name": name.replace(" ", "-"), "origin": origin, "area": [[0, 0], [100, 0], [100, 100], [0, 100]],
               "vehicle": {"wingspan": 2.0}, "obstacles": obstacles, "queries": queries}
        path = tmp / f"{doc['name']}.yaml"
        path.write_text(yaml.safe_dump(doc))
        proc = subprocess.run([sys.executable, "-m", "mavplan", "plan", str(path), *args, "--out", str(tmp / doc["name"]),
                               "--json", "--no-figures"], capture_output=True, text=True)
        results = json.loads(proc.stdout)["results"] if proc.stdout.strip() else []
        out[name] = {"exit": proc.returncode,
                     "reasons": {r["planner"]: r.get("no_path_reason") for r in results}}
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--planner", action="append", default=None, help="planner to measure (default: prm and voronoi)")
    ap.add_argument("--seeds", type=int, default=3, help="planner seeds per map (default 3)")
    ap.add_argument("--hard-seeds", type=int, default=3, help="maps of each hard kind (default 3)")
    ap.add_argument("--param", action="append", default=[], metavar="PLANNER.KEY=VALUE")
    ap.add_argument("--json", default=None, metavar="FILE", help="write the measurements as JSON ('-' for stdout)")
    args = ap.parse_args()
    planners = args.planner or ["prm", "voronoi"]
    result = measure(planners, args.seeds, args.hard_seeds, parse_params(args.param))
    bars = {}
    for planner, p in result["planners"].items():
        print(f"{planner}: {p['queries']} query runs, missed {p['missed']}"
              + (f" ({', '.join(p['missed_where'][:6])}{' ...' if len(p['missed_where']) > 6 else ''})"
                 if p["missed"] else ""))
        print(f"  smoothed/optimum median {p['median_ratio']:.4f}, worst {p['worst_ratio']:.4f} ({p['worst_where']})")
        print("  worst per map: " + ", ".join(f"{m} {v:.3f}" for m, v in p["worst_by_map"].items()))
        print(f"  build median {p['build_median_ms']:.1f} ms; query + smoothing median {p['query_median_ms']:.1f} ms, "
              f"worst {p['query_worst_ms']:.1f} ms")
        bars[f"{planner}: every query with a path found"] = p["missed"] == 0
        bars[f"{planner}: worst smoothed/optimum <= {WORST_BAR}"] = p["worst_ratio"] is not None and \
            p["worst_ratio"] <= WORST_BAR
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        answers = no_path_answers(Path(tmp))
    result["no_path"] = answers
    for name, a in answers.items():
        print(f"{name}: exit {a['exit']}, no_path_reason " + ", ".join(f"{k} {v}" for k, v in a["reasons"].items()))
    walled, missed = answers["walled-in goal"], answers["missed passage"]
    bars["walled-in goal: exit 3, unreachable for every planner"] = walled["exit"] == 3 and \
        len(walled["reasons"]) >= 3 and set(walled["reasons"].values()) == {"unreachable"}
    bars["missed passage: exit 3, planner"] = missed["exit"] == 3 and missed["reasons"] == {"voronoi": "planner"}
    for bar, ok in bars.items():
        print(f"{'PASS' if ok else 'FAIL'}  {bar}")
    if args.json:
        doc = json.dumps({**result, "bars": bars}, indent=1)
        sys.stdout.write(doc + "\n") if args.json == "-" else Path(args.json).write_text(doc + "\n")
    return 0 if all(bars.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
