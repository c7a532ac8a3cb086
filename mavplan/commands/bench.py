"""`mavplan bench`: every planner on every query, many seeds; the paper's Table 1 and Figs. 22-23
beside ours, ratios to the optimum, OMPL side by side, growth grids, parallel runs."""

from __future__ import annotations

import argparse
from pathlib import Path

from typing import TYPE_CHECKING

from mavplan.commands.common import info, safe_name
from mavplan.commands.flags import add_scenario_argument
from mavplan.commands.common import parse_overrides

if TYPE_CHECKING:  # pragma: no cover
    from mavplan.bench import ScenarioSource

PAPER_PLANNERS = ("prm", "voronoi")
EXECUTORS = ("process", "dask")  # as mavplan.bench.EXECUTORS (the tests check they agree)
GRID_NODES = "1000,10000,50000"
GRID_OBSTACLES = "50,500,5000"


def register(sub) -> None:
    p = sub.add_parser("bench", help="benchmark the planners: paper table, figures, optimum ratios, growth",
                       description="Run every planner on every query --runs times with different seeds and write "
                                   "bench.json, bench.csv, report.md (the paper's Table 1 layout beside ours) and "
                                   "figures like the paper's Figs. 22-23 into --out. With --grid, sweep roadmap size "
                                   "and obstacle count on generated scenarios instead.")
    add_scenario_argument(p)
    p.add_argument("--planners", default=None,
                   help="comma-separated planners (default: prm,voronoi, then every other registered one, "
                        "visibility among them; with --grid: prm,voronoi); ompl:PRM, ompl:RRTConnect, ... when the "
                        "ompl package is installed")
    p.add_argument("--runs", type=int, default=None, help="seeds per planner and query (default: 10; --grid: 3)")
    p.add_argument("--seed", type=int, default=0, help="first seed; runs use seed..seed+runs-1 (default: 0)")
    p.add_argument("--workers", type=int, default=1, help="parallel worker processes (default: 1)")
    p.add_argument("--executor", default="process", choices=EXECUTORS,
                   help="process: a local process pool; dask: a Dask cluster (default: process)")
    p.add_argument("--scheduler", default=None, metavar="ADDR",
                   help="Dask scheduler address (with --executor dask; default: start a local cluster)")
    p.add_argument("--out", default=None,
                   help="output directory (default: out/<scenario>/bench/; --grid: out/grid/bench/)")
    p.add_argument("--param", action="append", default=[], metavar="PLANNER.KEY=VALUE",
                   help="override a planner parameter, e.g. prm.nodes=3000 or ompl:PRM.milestones=1500 (repeatable)")
    p.add_argument("--generate", type=int, default=None, metavar="N_OBSTACLES",
                   help="bench a random scenario with this many obstacles instead of a file")
    p.add_argument("--size", type=float, default=None, metavar="METRES",
                   help="side of the generated square area, m (default: 100; --grid: 1000)")
    p.add_argument("--queries", type=int, default=None, metavar="Q",
                   help="queries of a generated scenario (default: 5)")
    p.add_argument("--grid", action="store_true",
                   help="sweep roadmap size and obstacle count; write growth.csv, growth.md and growth.png")
    p.add_argument("--grid-nodes", default=None, metavar="LIST",
                   help=f"PRM nodes (and OMPL PRM milestones) to sweep (default: {GRID_NODES})")
    p.add_argument("--grid-points", default=None, metavar="LIST",
                   help="Voronoi points to sweep (default: the --grid-nodes values)")
    p.add_argument("--grid-obstacles", default=None, metavar="LIST",
                   help=f"obstacle counts to sweep (default: {GRID_OBSTACLES})")
    p.add_argument("--no-memory", action="store_true", help="skip the untimed tracemalloc repeat of each run")
    p.add_argument("--no-figures", action="store_true", help="do not draw figures")
    p.set_defaults(func=run)


def int_list(text: str, flag: str) -> list[int]:
    from mavplan.bench import BenchError

    try:
        values = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise BenchError(f"{flag}: expected comma-separated integers, got {text!r}") from None
    if not values:
        raise BenchError(f"{flag}: expected comma-separated integers, got {text!r}")
    return list(dict.fromkeys(values))  # a value given twice is swept once


def default_planners() -> list[str]:
    """The paper's two planners first, then every other registered one (the optimum among them)."""
    from mavplan.planners import available

    names = available()
    return [p for p in PAPER_PLANNERS if p in names] + [p for p in names if p not in PAPER_PLANNERS]


def planner_list(text: str | None, default: list[str]) -> list[str]:
    return default if text is None else [p.strip() for p in text.split(",") if p.strip()]


def run(args: argparse.Namespace) -> int:
    from mavplan.bench import BenchError
    from mavplan.bench.outputs import check_out_dir

    if args.runs is not None and args.runs < 1:
        raise BenchError(f"--runs: must be at least 1, got {args.runs}")
    if args.seed < 0:
        raise BenchError(f"--seed: must be a whole number >= 0, got {args.seed}")
    if args.queries is not None and args.generate is None and not args.grid:
        raise BenchError("--queries: only with --generate or --grid")
    for flag, value in (("--grid-nodes", args.grid_nodes), ("--grid-points", args.grid_points),
                        ("--grid-obstacles", args.grid_obstacles)):
        if value is not None and not args.grid:
            raise BenchError(f"{flag}: only with --grid")
    if args.out:
        check_out_dir(Path(args.out))
    if args.workers < 1:
        raise BenchError(f"--workers: must be at least 1, got {args.workers}")
    if args.scheduler and args.executor != "dask":
        raise BenchError("--scheduler: only with --executor dask")
    if args.grid:
        return _grid(args)
    return _bench(args)


def _source(args: argparse.Namespace) -> ScenarioSource:
    from mavplan.bench import BenchError, ScenarioSource

    if args.generate is None:
        if args.size is not None:
            raise BenchError("--size: only with --generate or --grid")
        return ScenarioSource(path=args.scenario)
    if args.scenario:
        raise BenchError("give a scenario file or --generate, not both")
    size = 100.0 if args.size is None else args.size
    if args.generate < 0:
        raise BenchError(f"--generate: the number of obstacles must be >= 0, got {args.generate}")
    queries = 5 if args.queries is None else args.queries
    check_generated(size, queries)
    return ScenarioSource(generate=(args.generate, size, queries, args.seed))


def check_generated(size: float, queries: int) -> None:
    from mavplan.bench import BenchError
    from mavplan.scenario.generate import size_range

    low, high = size_range()
    if not low <= size <= high:  # also nan and inf
        raise BenchError(f"--size: the generated area's side must be {low:g} to {high:,.0f} m, got {size:g}")
    if queries < 1:
        raise BenchError(f"--queries: must be at least 1, got {queries}")


def _bench(args: argparse.Namespace) -> int:
    from mavplan.bench import by_planner, run_bench, write_bench

    b = run_bench(_source(args), planner_list(args.planners, default_planners()), args.runs or 10, args.seed,
                  parse_overrides(args.param), args.workers, args.executor, args.scheduler,
                  memory=not args.no_memory)
    out_dir = Path(args.out) if args.out else Path("out") / safe_name(b.scenario.name) / "bench"
    written = write_bench(b, out_dir, figures=not args.no_figures)
    for o in b.optimum:
        print(f"optimum q{o.query}: {o.length_m:.3f} m" if o.length_m is not None else
              f"optimum q{o.query}: no collision-free path exists (the visibility graph finds none)")
    for p in by_planner(b.records):
        ratio = p["smoothed_ratio"]
        print(f"{p['planner']:>16}: {p['success']}/{p['runs']} ok, build median {p['build_s']['median'] * 1e3:.2f} ms, "
              f"smoothed/optimum median {ratio['median']:.5f} (worst {ratio['max']:.5f})" if ratio else
              f"{p['planner']:>16}: {p['success']}/{p['runs']} ok")
    print(f"{len(b.records)} runs with {b.execution.workers} worker(s) ({b.execution.executor}) in "
          f"{b.execution.wall_s:.2f} s; wrote {len(written)} files to {out_dir}/")
    unsolvable = [o.query for o in b.optimum if o.length_m is None]
    if unsolvable:
        info(f"warning: {len(unsolvable)} of {len(b.optimum)} queries have no path at all "
             f"(q{', q'.join(map(str, unsolvable))}): no planner can succeed there")
    return 0


def _grid(args: argparse.Namespace) -> int:
    from mavplan.bench import BenchError, run_grid, write_growth

    if args.scenario or args.generate is not None:
        raise BenchError("--grid generates its own scenarios: give neither a scenario file nor --generate")
    if args.param:
        raise BenchError("--param: not with --grid (the grid sets the roadmap sizes itself)")
    nodes = int_list(args.grid_nodes or GRID_NODES, "--grid-nodes")
    points = int_list(args.grid_points, "--grid-points") if args.grid_points else nodes
    obstacles = int_list(args.grid_obstacles or GRID_OBSTACLES, "--grid-obstacles")
    size = 1000.0 if args.size is None else args.size
    queries = 5 if args.queries is None else args.queries
    check_generated(size, queries)
    g = run_grid(planner_list(args.planners, ["prm", "voronoi"]), nodes, points, obstacles,
                 size, queries, args.runs or 3, args.seed, args.workers,
                 args.executor, args.scheduler, memory=not args.no_memory)
    out_dir = Path(args.out) if args.out else Path("out") / "grid" / "bench"
    written = write_growth(g, out_dir, figures=not args.no_figures)
    builds = len({(r.obstacles, r.planner, str(r.params), r.seed) for r in g.records})
    print(f"{len(g.records)} query results from {builds} builds with {g.execution.workers} worker(s) in "
          f"{g.execution.wall_s:.1f} s; wrote {len(written)} files to {out_dir}/")
    return 0
