"""Growth bar of the planners issue: PRM build time on large generated maps.

    python benchmarks/bench_growth.py [--json FILE|-] [--quick]

Bar: a generated 2 km x 2 km scenario with 500 obstacles and a 50,000-node PRM builds in
under 10 s. Also tabulates build time against nodes (1k, 10k, 50k; 500 obstacles) and against
obstacles (50, 500, 5000; 10k nodes). Every build is timed once on a World built beforehand
(the World's own set-up, including its lazily built distance field, is timed separately);
the 50k build is followed by the scenario's five queries as a sanity check.
``--quick`` skips the 50k-node and 5000-obstacle builds. Exit status 0 when the bar passes.
"""

from __future__ import annotations

import argparse
import gc
import json
import sys
import time

import numpy as np

from mavplan.scenario.generate import generate_scenario
from mavplan.planners.graph import path_length
from mavplan.planning.pipeline import build_rng, query_rng
from mavplan.planners import get_planner
from mavplan.world.free_space import World

SIZE = 2000.0
BAR_S = 10.0


def timed(fn):
    gc.collect()
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def world_for(n_obstacles: int):
    scenario = generate_scenario(n_obstacles, SIZE, n_queries=5, seed=0)
    t_world, world = timed(lambda: World.from_scenario(scenario))
    t_field, _ = timed(lambda: world.distance_field) if hasattr(type(world), "distance_field") else (0.0, None)
    return scenario, world, t_world, t_field


def prm_build(world, nodes: int):
    planner = get_planner("prm").from_dict(world, {"nodes": nodes})
    dt, _ = timed(lambda: planner.build(build_rng(0, "prm")))
    rm = planner.roadmap
    return dt, planner, {"nodes": len(rm.nodes), "edges": len(rm.edges), "components": int(planner.n_components),
                         "max_edge_m": float(planner.max_edge)}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--json", metavar="FILE", help="also write the measurements as JSON ('-' for stdout)")
    p.add_argument("--quick", action="store_true", help="skip the largest builds (no bar verdict)")
    args = p.parse_args(argv)
    quiet = args.json == "-"

    def say(text=""):
        if not quiet:
            print(text, flush=True)

    report: dict = {"size_m": SIZE, "worlds": [], "by_nodes": [], "by_obstacles": []}
    worlds = {}
    for n_obs in ((50, 500) if args.quick else (50, 500, 5000)):
        scenario, world, t_world, t_field = world_for(n_obs)
        worlds[n_obs] = (scenario, world)
        report["worlds"].append({"obstacles": n_obs, "world_s": t_world, "distance_field_s": t_field,
                                 "free_fraction": world.free_fraction, "corners": int(len(world.corners.xy))})
        say(f"world with {n_obs:>5} obstacles: {t_world:6.3f} s, distance field {t_field:6.3f} s, "
            f"free {100 * world.free_fraction:.1f} %")

    say()
    say("PRM build vs nodes (500 obstacles, 2 km x 2 km)")
    say(f"{'nodes':>7} {'build s':>9} {'roadmap nodes':>14} {'edges':>9} {'components':>11} {'max_edge m':>11}")
    bar_row = None
    for nodes in ((1000, 10000) if args.quick else (1000, 10000, 50000)):
        scenario, world = worlds[500]
        dt, planner, stats = prm_build(world, nodes)
        row = {"nodes_param": nodes, "build_s": dt, **stats}
        if nodes == 50000:
            found, lengths, q_times = 0, [], []
            for i, q in enumerate(scenario.queries):
                tq, out = timed(lambda: planner.query(np.asarray(q.start, float), np.asarray(q.goal, float),
                                                      query_rng(0, "prm", i)))
                q_times.append(tq)
                if out.found:
                    found += 1
                    lengths.append(path_length(out.path))
            row.update({"queries_found": found, "query_s_max": max(q_times)})
            bar_row = row
        report["by_nodes"].append(row)
        say(f"{nodes:>7} {dt:>9.3f} {stats['nodes']:>14} {stats['edges']:>9} {stats['components']:>11} "
            f"{stats['max_edge_m']:>11.1f}")

    say()
    say("PRM build vs obstacles (10,000 nodes, 2 km x 2 km)")
    say(f"{'obstacles':>9} {'build s':>9} {'edges':>9} {'components':>11}")
    for n_obs, (scenario, world) in worlds.items():
        dt, _, stats = prm_build(world, 10000)
        report["by_obstacles"].append({"obstacles": n_obs, "build_s": dt, **stats})
        say(f"{n_obs:>9} {dt:>9.3f} {stats['edges']:>9} {stats['components']:>11}")

    ok = True
    if bar_row is not None:
        ok = bar_row["build_s"] < BAR_S
        report["bar"] = {"bar": "prm 50,000 nodes, 500 obstacles, 2 km square", "value_s": bar_row["build_s"],
                         "limit_s": BAR_S, "pass": ok}
        say()
        say(f"bar: 50,000-node PRM on 500 obstacles builds in {bar_row['build_s']:.2f} s (limit {BAR_S:.0f} s): "
            f"{'PASS' if ok else 'FAIL'}; {bar_row['queries_found']}/5 queries found, slowest query "
            f"{1e3 * bar_row['query_s_max']:.1f} ms")
    if args.json == "-":
        json.dump(report, sys.stdout, indent=1)
        print()
    elif args.json:
        with open(args.json, "w") as fh:
            json.dump(report, fh, indent=1)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
