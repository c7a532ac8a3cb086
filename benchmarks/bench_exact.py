"""The exact planner on a large map and on the paper map; its lengths against stored values.

    python benchmarks/bench_exact.py                 # bars, about 30 s
    python benchmarks/bench_exact.py --runs 9 --json exact.json
    python benchmarks/bench_exact.py --reference     # recompute the stored lengths (all-pairs, ~3 min)

Bars:
* `mavplan bench --generate 500 --size 2000` (seed 0): preparation (World set-up, its indexes,
  and the planner's build) <= 2 s, every query <= 50 ms, peak RSS <= 1 GiB. Each run is a fresh
  process (what `mavplan plan` pays); medians over --runs.
* lengths: every query of the built-in scenarios and of generated maps equals the stored length
  of the original all-pairs planner (`visibility` with `pairs: all`) within 1e-6 relative.
* the paper scenario: build + five queries no slower than the all-pairs planner (median of
  many runs, measured alternately in this process) and within the 20 ms bar of bench_planners.
Exit status 1 if a bar fails.
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
REFERENCE = HERE / "data" / "exact_reference.json"
BIG = (500, 2000.0, 5, 0)  # obstacles, side (m), queries, seed: `mavplan bench --generate 500 --size 2000`
GENERATED = [BIG, (150, 1000.0, 5, 0), (60, 400.0, 5, 0), (60, 400.0, 5, 1), (60, 400.0, 5, 2), (300, 1500.0, 5, 3)]
BUILTIN = ["paper.yaml", "city.yaml", "maze.yaml"]
BARS = {"prepare_s": 2.0, "query_s": 0.050, "rss_mib": 1024.0, "rel_length": 1e-6, "paper_s": 0.020}


def load(name: str):
    from mavplan.scenario.generate import generate_scenario
    from mavplan.scenario.files import load_scenario
    from mavplan.world.free_space import World

    if name.startswith("generated"):
        n, size, q, seed = json.loads(name.split(":", 1)[1])
        scenario = generate_scenario(n, size, q, seed)
    else:
        scenario = load_scenario(str(REPO / "missions" / name))
    return scenario, World.from_scenario(scenario)


def map_names() -> list[str]:
    return BUILTIN + [f"generated:{json.dumps(list(g))}" for g in GENERATED]


def lengths(name: str, pairs: str) -> list[float | None]:
    from mavplan.planning.pipeline import run_planner

    scenario, world = load(name)
    run = run_planner(scenario, world, "visibility", params={"pairs": pairs})
    return [r.length_m if r.found else None for r in run.results]


def child_big() -> None:
    """One cold run on the big map, in this (fresh) process: timings, lengths and peak RSS."""
    from mavplan.planning.pipeline import run_planner

    t0 = time.perf_counter()
    scenario, world = load(f"generated:{json.dumps(list(BIG))}")
    world.prepare()
    world_s = time.perf_counter() - t0
    run = run_planner(scenario, world, "visibility")
    out = {"world_s": world_s, "build_s": run.build_s, "query_s": [r.query_s for r in run.results],
           "lengths": [r.length_m if r.found else None for r in run.results],
           "corners": int(len(world.corners.xy)), "edges": int(len(run.planner.edges)),
           "rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}
    print(json.dumps(out))


def big_map(runs: int) -> dict:
    samples = []
    for _ in range(runs):
        proc = subprocess.run([sys.executable, __file__, "--child-big"], capture_output=True, text=True, check=True)
        samples.append(json.loads(proc.stdout))
    med = statistics.median
    queries = list(zip(*(s["query_s"] for s in samples)))
    return {"runs": runs, "world_s": med(s["world_s"] for s in samples), "build_s": med(s["build_s"] for s in samples),
            "prepare_s": med(s["world_s"] + s["build_s"] for s in samples),
            "query_s": [med(q) for q in queries], "rss_mib": max(s["rss_mib"] for s in samples),
            "lengths": samples[0]["lengths"], "corners": samples[0]["corners"], "edges": samples[0]["edges"]}


def paper_speed(runs: int) -> dict:
    from mavplan.planning.pipeline import run_planner

    scenario, world = load("paper.yaml")
    _, original = load("paper.yaml")
    original.sight_lines_min_work = float("inf")  # the all-pairs planner as it was: shapely checks only
    worlds = {"bins": world, "all": original}
    times = {"bins": [], "all": []}
    for i in range(runs + 1):
        for pairs in ("bins", "all"):
            run = run_planner(scenario, worlds[pairs], "visibility", params={"pairs": pairs})
            if i:  # the first round warms up
                times[pairs].append(run.build_s + sum(r.query_s for r in run.results))
    return {"runs": runs, "bins_s": statistics.median(times["bins"]), "all_pairs_s": statistics.median(times["all"])}


def compare_lengths(reference: dict, measured: dict[str, list]) -> list[dict]:
    rows = []
    for name, ref in reference.items():
        got = measured[name]
        for q, (a, b) in enumerate(zip(got, ref)):
            rel = None if a is None or b is None else abs(a - b) / b
            rows.append({"map": name, "query": q, "length_m": a, "reference_m": b,
                         "ok": (a is None and b is None) or (rel is not None and rel <= BARS["rel_length"]), "rel": rel})
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=5, help="fresh-process runs on the big map (default 5)")
    ap.add_argument("--paper-runs", type=int, default=30, help="alternating runs on the paper map (default 30)")
    ap.add_argument("--json", default=None, metavar="FILE", help="write the measurements as JSON ('-' for stdout)")
    ap.add_argument("--reference", action="store_true", help="recompute the stored lengths with pairs: all")
    ap.add_argument("--child-big", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child_big:
        child_big()
        return 0
    if args.reference:
        ref = {}
        for name in map_names():
            t0 = time.perf_counter()
            ref[name] = lengths(name, "all")
            print(f"{name}: {ref[name]} ({time.perf_counter() - t0:.1f} s)", file=sys.stderr)
        REFERENCE.parent.mkdir(exist_ok=True)
        REFERENCE.write_text(json.dumps({"planner": "visibility with pairs: all (every corner pair)", "lengths_m": ref},
                                        indent=1) + "\n")
        print(f"wrote {REFERENCE}")
        return 0

    big = big_map(args.runs)
    measured = {name: lengths(name, "bins") for name in map_names() if not name.endswith(json.dumps(list(BIG)))}
    measured[f"generated:{json.dumps(list(BIG))}"] = big["lengths"]
    reference = json.loads(REFERENCE.read_text())["lengths_m"]
    rows = compare_lengths(reference, measured)
    paper = paper_speed(args.paper_runs)

    worst_rel = max((r["rel"] for r in rows if r["rel"] is not None), default=0.0)
    bars = {
        f"prepare <= {BARS['prepare_s']:g} s": big["prepare_s"] <= BARS["prepare_s"],
        f"every query <= {BARS['query_s'] * 1e3:g} ms": max(big["query_s"]) <= BARS["query_s"],
        f"peak RSS <= {BARS['rss_mib']:g} MiB": big["rss_mib"] <= BARS["rss_mib"],
        f"lengths equal the all-pairs planner (rel <= {BARS['rel_length']:g})": all(r["ok"] for r in rows),
        "paper: no slower than the all-pairs planner": paper["bins_s"] <= paper["all_pairs_s"] * 1.02,
        f"paper: build + 5 queries <= {BARS['paper_s'] * 1e3:g} ms": paper["bins_s"] <= BARS["paper_s"],
    }
    print(f"big map {BIG[0]} obstacles, {BIG[1]:g} m, seed {BIG[3]}: {big['corners']} corners, {big['edges']} edges")
    print(f"  world set-up {big['world_s']:.3f} s + build {big['build_s']:.3f} s = preparation {big['prepare_s']:.3f} s "
          f"(median of {big['runs']} fresh processes)")
    print("  queries " + ", ".join(f"{q * 1e3:.1f}" for q in big["query_s"]) + " ms (median per query)")
    print(f"  peak RSS {big['rss_mib']:.0f} MiB (largest of the runs)")
    print(f"lengths: {len(rows)} queries on {len(reference)} maps, worst relative difference {worst_rel:.2e}")
    print(f"paper: build + 5 queries {paper['bins_s'] * 1e3:.2f} ms, all-pairs planner {paper['all_pairs_s'] * 1e3:.2f} ms "
          f"(median of {paper['runs']})")
    for bar, ok in bars.items():
        print(f"{'PASS' if ok else 'FAIL'}  {bar}")
    if args.json:
        doc = json.dumps({"big": big, "lengths": rows, "paper": paper, "bars": bars}, indent=1)
        sys.stdout.write(doc + "\n") if args.json == "-" else Path(args.json).write_text(doc + "\n")
    return 0 if all(bars.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
