"""Speed and quality bars of the planners issue, measured on the paper scenario, in-process.

    python benchmarks/bench_planners.py [--runs 10] [--json FILE|-]

Each timing is the median of ``--runs`` runs (after one warm-up run) on one World, so the
world's one-off set-up (free-space polygon, lazily built distance field) is measured on its
own and not charged to the first planner. Builds, queries and smoothing go through
mavplan.planning.pipeline.run_planner (what `mavplan plan` runs, including smoothing every alternative
route a planner offers) and use the pipeline's own build_s, query_s and smooth_s. Bars:

  prm build (1500 nodes + expansion)        <= 30 ms
  voronoi build (1000 points)               <= 15 ms
  visibility build + all five queries       <= 20 ms
  query + smoothing, per query, per planner <= 5 ms  (median of the runs; worst query counts)
  prm smoothed / optimum, 10 seeds x 5 q    median <= 1.005, worst <= 1.02
  voronoi smoothed / optimum, 10 seeds x 5  median <= 1.01,  worst <= 1.03
  no path (goal walled in): query           <= 5 ms, build within the planner's build bar

Exit status 0 when every bar passes, 1 otherwise.
"""

from __future__ import annotations

import argparse
import gc
import json
import statistics
import sys
import time

import numpy as np

from mavplan.planning.pipeline import build_rng, query_rng, run_planner
from mavplan.planners import get_planner
from mavplan.scenario.files import load_scenario, parse_scenario
from mavplan.world.free_space import World

OPTIMUM = [111.892, 67.868, 100.181, 93.218, 91.458]  # planner anchors, exact optimum per query
BUILD_BAR_MS = {"prm": 30.0, "voronoi": 15.0}
PARAMS = {"prm": {"nodes": 1500}, "voronoi": {"points": 1000}, "visibility": {}}
QUERY_BAR_MS = 5.0
VISIBILITY_ALL_BAR_MS = 20.0
QUALITY_BARS = {"prm": (1.005, 1.02), "voronoi": (1.01, 1.03)}


def ms(seconds: float) -> float:
    return 1e3 * seconds


def timed(fn):
    gc.collect()
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def build(world, name, seed=0, params=None):
    planner = get_planner(name).from_dict(world, PARAMS[name] if params is None else params)
    dt, _ = timed(lambda: planner.build(build_rng(seed, name)))
    return dt, planner


def bench(runs: int) -> dict:
    s = load_scenario()
    report: dict = {"scenario": s.name, "runs": runs, "bars": []}

    def bar(label, value, limit, unit, extra=""):
        report["bars"].append({"bar": label, "value": value, "limit": limit, "unit": unit,
                               "pass": bool(value <= limit), "note": extra})

    # --- the world, built fresh each run (not part of any planner's build)
    worlds = []
    for _ in range(runs + 1):
        dt_free, w = timed(lambda: World.from_scenario(s))
        # (looked up on the class: hasattr on the instance would build the lazy field untimed)
        dt_field, _ = timed(lambda: w.distance_field) if hasattr(type(w), "distance_field") else (0.0, None)
        worlds.append((dt_free, dt_field))
    report["world_ms"] = ms(statistics.median(x[0] for x in worlds[1:]))
    report["distance_field_ms"] = ms(statistics.median(x[1] for x in worlds[1:]))
    world = World.from_scenario(s)

    # --- the pipeline (run_planner: build, then each query and its smoothing, as `mavplan plan`
    # does it), timed by the pipeline itself; one warm-up run, then seeds 0 .. runs-1
    builds, per_query, split = {}, {}, {}
    for name in ("prm", "voronoi", "visibility"):
        builds[name] = []
        per_query[name] = {i: [] for i in range(len(s.queries))}
        split[name] = {i: ([], []) for i in range(len(s.queries))}
        for k, seed in enumerate([0, *range(runs)]):
            gc.collect()
            run = run_planner(s, world, name, seed=seed)
            if k == 0:
                continue
            builds[name].append(run.build_s)
            for r in run.results:
                assert r.found, f"{name} found no path for query {r.query}"
                per_query[name][r.query].append(r.query_s + r.smooth_s)
                split[name][r.query][0].append(r.query_s)
                split[name][r.query][1].append(r.smooth_s)
    report["build_ms"] = {k: {"median": ms(statistics.median(v)), "worst": ms(max(v))} for k, v in builds.items()}
    for name, limit in BUILD_BAR_MS.items():
        n = PARAMS[name].get("nodes") or PARAMS[name].get("points")
        bar(f"{name} build ({n})", report["build_ms"][name]["median"], limit, "ms")

    # --- the first build on a brand-new world (what one `mavplan plan` run pays)
    cold = []
    for seed in range(runs):
        fresh = World.from_scenario(s)
        cold.append(build(fresh, "prm", seed)[0])
    report["prm_build_on_new_world_ms"] = ms(statistics.median(cold))

    # --- visibility: build + all five (raw) queries
    def vis_all():
        planner = get_planner("visibility").from_dict(world, PARAMS["visibility"])
        planner.build(build_rng(0, "visibility"))
        for i, q in enumerate(s.queries):
            planner.query(np.asarray(q.start, float), np.asarray(q.goal, float), query_rng(0, "visibility", i))
    vis = [timed(vis_all)[0] for _ in range(runs + 1)][1:]
    report["visibility_all_ms"] = ms(statistics.median(vis))
    bar("visibility build + 5 queries", report["visibility_all_ms"], VISIBILITY_ALL_BAR_MS, "ms")

    # --- query + smoothing, per query
    report["query_smooth_ms"] = {}
    for name in ("prm", "voronoi", "visibility"):
        medians = [statistics.median(v) for v in per_query[name].values()]
        every = [x for v in per_query[name].values() for x in v]
        report["query_smooth_ms"][name] = {
            "median": ms(statistics.median(every)), "worst_query_median": ms(max(medians)),
            "worst_single": ms(max(every)),
            "per_query": [{"query": i, "query_ms": ms(statistics.median(a)), "smooth_ms": ms(statistics.median(b))}
                          for i, (a, b) in split[name].items()]}
        bar(f"{name} query + smoothing (worst query)", ms(max(medians)), QUERY_BAR_MS, "ms",
            f"median {ms(statistics.median(every)):.2f} ms, slowest single run {ms(max(every)):.2f} ms")

    # --- path quality: smoothed / optimum, 10 seeds x 5 queries, as the pipeline returns them
    report["quality"] = {}
    for name, (med_bar, worst_bar) in QUALITY_BARS.items():
        raw, smoothed, worst_at = [], [], None
        for seed in range(10):
            for r in run_planner(s, world, name, seed=seed).results:
                raw.append(r.length_m / OPTIMUM[r.query])
                smoothed.append(r.smoothed_length_m / OPTIMUM[r.query])
                if smoothed[-1] == max(smoothed):
                    worst_at = (seed, r.query)
        report["quality"][name] = {"raw_median": statistics.median(raw), "raw_worst": max(raw),
                                   "median": statistics.median(smoothed), "worst": max(smoothed),
                                   "worst_at": {"seed": worst_at[0], "query": worst_at[1]}}
        bar(f"{name} smoothed/optimum median", statistics.median(smoothed), med_bar, "x")
        bar(f"{name} smoothed/optimum worst", max(smoothed), worst_bar, "x",
            f"seed {worst_at[0]}, query {worst_at[1]}")

    # --- no path: the goal walled in, every planner
    walled = walled_in(s)
    wworld = World.from_scenario(walled)
    report["no_path"] = {}
    for name in ("prm", "voronoi", "visibility"):
        b_times, q_times, reasons = [], [], set()
        for seed in range(runs + 1):
            bt, planner = build(wworld, name, seed)
            q = walled.queries[0]
            qt, out = timed(lambda: planner.query(np.asarray(q.start, float), np.asarray(q.goal, float),
                                                  query_rng(seed, name, 0)))
            assert not out.found
            reasons.add(out.reason)
            if seed:
                b_times.append(bt)
                q_times.append(qt)
        report["no_path"][name] = {"build_median_ms": ms(statistics.median(b_times)),
                                   "query_median_ms": ms(statistics.median(q_times)),
                                   "query_worst_ms": ms(max(q_times)), "reasons": sorted(reasons)}
        bar(f"{name} no-path query", ms(statistics.median(q_times)), QUERY_BAR_MS, "ms",
            f"worst {ms(max(q_times)):.2f} ms: {'; '.join(sorted(reasons))}")
        if name in BUILD_BAR_MS:
            bar(f"{name} build, walled-in map", ms(statistics.median(b_times)), BUILD_BAR_MS[name], "ms")
        else:
            bar(f"{name} build + no-path query, walled-in map", ms(statistics.median(b_times) + statistics.median(q_times)),
                VISIBILITY_ALL_BAR_MS, "ms")
    return report


def walled_in(s):
    """The paper scenario with one more query whose goal sits in a closed box of walls."""
    doc = {"name": "paper-walled", "origin": {"lat": s.origin.lat, "lon": s.origin.lon, "alt": s.origin.alt},
           "area": s.area.tolist(), "vehicle": {"wingspan": s.vehicle.wingspan},
           "obstacles": [{"circle": {"center": list(o.center), "radius": o.radius}} if hasattr(o, "radius")
                         else {"polygon": o.points.tolist()} for o in s.obstacles]}
    x0, y0, x1, y1, t = 84.0, 2.0, 98.0, 16.0, 1.5  # below P2, right of query 2's start
    doc["obstacles"] += [{"polygon": [[a, b], [c, b], [c, d], [a, d]]} for a, b, c, d in
                         ((x0, y0, x1, y0 + t), (x0, y1 - t, x1, y1), (x0, y0, x0 + t, y1), (x1 - t, y0, x1, y1))]
    doc["queries"] = [{"start": [10, 90], "goal": [91, 9]}]
    return parse_scenario(doc)


def _length(path) -> float:
    path = np.asarray(path, float)
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


def print_report(r: dict) -> None:
    print(f"paper scenario, median of {r['runs']} runs (after one warm-up)")
    print(f"world: free space {r['world_ms']:.1f} ms, distance field {r['distance_field_ms']:.1f} ms "
          f"(built once per world, on first use)")
    for name, v in r["build_ms"].items():
        print(f"build {name:<10} median {v['median']:7.2f} ms   worst {v['worst']:7.2f} ms")
    print(f"prm build on a brand-new world (pays the distance field): {r['prm_build_on_new_world_ms']:.1f} ms")
    for name, v in r["query_smooth_ms"].items():
        print(f"query+smooth {name:<10} median {v['median']:5.2f} ms   worst query {v['worst_query_median']:5.2f} ms"
              f"   slowest run {v['worst_single']:5.2f} ms")
        print("    per query (query + smooth, ms): " + "  ".join(
            f"q{x['query']} {x['query_ms']:.2f}+{x['smooth_ms']:.2f}" for x in v["per_query"]))
    for name, v in r["quality"].items():
        print(f"quality {name:<8} raw median {v['raw_median']:.4f} worst {v['raw_worst']:.4f}   "
              f"smoothed median {v['median']:.4f} worst {v['worst']:.4f} (seed {v['worst_at']['seed']}, "
              f"query {v['worst_at']['query']})")
    for name, v in r["no_path"].items():
        print(f"no path {name:<10} build {v['build_median_ms']:6.2f} ms  query median {v['query_median_ms']:5.2f} ms"
              f" worst {v['query_worst_ms']:5.2f} ms  ({'; '.join(v['reasons'])})")
    print()
    width = max(len(b["bar"]) for b in r["bars"])
    print(f"{'bar':<{width}}  {'value':>9}  {'limit':>9}  result")
    for b in r["bars"]:
        fmt = ".2f" if b["unit"] == "ms" else ".4f"
        print(f"{b['bar']:<{width}}  {b['value']:>7{fmt}}{b['unit']:>2}  {b['limit']:>7{fmt}}{b['unit']:>2}  "
              f"{'PASS' if b['pass'] else 'FAIL'}  {b['note']}")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=10, help="timed runs per measurement (default 10)")
    p.add_argument("--json", metavar="FILE", help="also write the measurements as JSON ('-' for stdout)")
    args = p.parse_args(argv)
    report = bench(args.runs)
    if args.json == "-":
        json.dump(report, sys.stdout, indent=1)
        print()
    else:
        print_report(report)
        if args.json:
            with open(args.json, "w") as fh:
                json.dump(report, fh, indent=1)
    return 0 if all(b["pass"] for b in report["bars"]) else 1


if __name__ == "__main__":
    raise SystemExit(main())
