"""The --grid sweep: build time and memory against roadmap size and obstacle count on generated
scenarios, and what it writes (growth.csv, growth.md, growth.png)."""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

from mavplan import atomic
from mavplan.bench.executors import Execution, Progress, run_specs
from mavplan.bench.figures import _planner_colours, _plain_log_ticks
from mavplan.bench.formatting import _csv_value, _fi, _fm, _fs, _table
from mavplan.bench.outputs import staged_outputs
from mavplan.bench.paper import resolve_planners
from mavplan.bench.report import metadata
from mavplan.bench.runs import BenchError, RunRecord, RunSpec, ScenarioSource
from mavplan.bench.stats import _median, spread
from mavplan.planning.smoothing.smooth import SmoothOptions

# The parameter that sets a planner's roadmap size, for the growth grid.
SIZE_PARAMS = {"prm": "nodes", "voronoi": "points", "ompl:PRM": "milestones", "ompl:PRMstar": "milestones"}
# The grid measures roadmap growth: paths are shortcut but not tautened, because tautening
# costs grow with the obstacle corners near a path, not with the roadmap.
GRID_SMOOTHING = SmoothOptions(tauten=False)


# ------------------------------------------------------------------------------ the growth grid


@dataclass
class Growth:
    planners: list[str]
    sizes: dict[str, list[int]]  # planner -> roadmap sizes swept
    obstacles: list[int]
    area_m: float
    queries: int
    runs: int
    seed: int
    records: list[RunRecord]
    execution: Execution
    memory: bool


def grid_specs(planners: Sequence[str], sizes: dict[str, list[int]], obstacles: Sequence[int], area_m: float,
               queries: int, runs: int, seed: int, memory: bool = True) -> list[RunSpec]:
    """obstacle counts x planners x roadmap sizes x runs, on one generated scenario per obstacle count."""
    specs = []
    for n in obstacles:
        source = ScenarioSource(generate=(int(n), float(area_m), int(queries), int(seed)))
        for r in range(runs):
            for name in planners:
                key = SIZE_PARAMS.get(name)
                for value in (sizes.get(name) or [None]) if key else [None]:
                    params = ((key, int(value)),) if key and value is not None else ()
                    specs.append(RunSpec(source, name, seed + r, None, params, GRID_SMOOTHING, memory))
    return specs


def run_grid(planners: Sequence[str], nodes: Sequence[int], points: Sequence[int], obstacles: Sequence[int],
             area_m: float = 1000.0, queries: int = 5, runs: int = 3, seed: int = 0, workers: int = 1,
             executor: str = "process", scheduler: str | None = None, memory: bool = True,
             progress: bool | None = None) -> Growth:
    """Build time and memory against roadmap size and obstacle count."""
    planners = resolve_planners(planners)
    for label, values in (("--grid-nodes", nodes), ("--grid-points", points), ("--grid-obstacles", obstacles)):
        if not values or any(v < (0 if label == "--grid-obstacles" else 2) for v in values):
            raise BenchError(f"{label}: expected a comma-separated list of positive integers")
    if runs < 1 or queries < 1 or not area_m > 0:
        raise BenchError("--grid needs --runs >= 1, --queries >= 1 and --size > 0")
    sizes = {name: list(points if SIZE_PARAMS.get(name) == "points" else nodes) for name in planners
             if name in SIZE_PARAMS}
    specs = grid_specs(planners, sizes, obstacles, area_m, queries, runs, seed, memory)
    bar = Progress(len(specs), "grid", enabled=progress)
    records, execution = run_specs(specs, workers, executor, scheduler, bar)
    return Growth(list(planners), sizes, [int(n) for n in obstacles], float(area_m), queries, runs, seed, records,
                  execution, memory)


def growth_rows(g: Growth) -> list[dict[str, Any]]:
    """One row per (obstacles, planner, roadmap size): medians over runs (and queries)."""
    groups: dict[tuple, list[RunRecord]] = {}
    for r in g.records:
        key = SIZE_PARAMS.get(r.planner)
        groups.setdefault((r.obstacles, r.planner, key, r.params.get(key) if key else None), []).append(r)
    rows = []
    for (obstacles, planner, key, value), rs in groups.items():
        per_run = {r.seed: r for r in rs}.values()  # build time and memory are per run, not per query
        build = spread(r.build_s for r in per_run)
        mem = spread(r.peak_mem_mib for r in per_run)
        rows.append({
            "obstacles": obstacles, "planner": planner, "size_param": key, "size": value,
            "roadmap_nodes": _median(r.roadmap_nodes for r in per_run),
            "roadmap_edges": _median(r.roadmap_edges for r in per_run),
            "runs": len(per_run), "queries": len(rs), "success_rate": sum(r.success for r in rs) / len(rs),
            "build_s_median": build and build["median"], "build_s_min": build and build["min"],
            "build_s_max": build and build["max"], "query_s_median": _median(r.query_s for r in rs),
            "smooth_s_median": _median(r.smooth_s for r in rs if r.found),
            "peak_mem_mib_median": mem and mem["median"],
            "smoothed_length_median": _median(r.smoothed_length_m for r in rs if r.found),
            "world_build_s": _median(r.world_build_s for r in rs),
        })
    rows.sort(key=lambda x: (x["planner"], x["obstacles"], x["size"] or 0))
    return rows


GROWTH_FIELDS = ("obstacles", "planner", "size_param", "size", "roadmap_nodes", "roadmap_edges", "runs", "queries",
                 "success_rate", "build_s_median", "build_s_min", "build_s_max", "query_s_median",
                 "smooth_s_median", "peak_mem_mib_median", "smoothed_length_median", "world_build_s")


GROWTH_FILES = ("growth.png", "growth.csv", "growth.md")


def write_growth(g: Growth, out_dir: Path, figures: bool = True) -> list[Path]:
    out_dir = Path(out_dir)
    rows = growth_rows(g)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(GROWTH_FIELDS), lineterminator="\n")
    w.writeheader()
    for row in rows:
        w.writerow({k: _csv_value(row[k]) for k in GROWTH_FIELDS})
    names = (["growth.png"] if figures else []) + ["growth.csv", "growth.md"]
    with staged_outputs(out_dir, GROWTH_FILES) as stage:
        if figures:
            growth_figure(g, rows, stage / "growth.png")
        atomic.write_text(stage / "growth.csv", buf.getvalue())
        atomic.write_text(stage / "growth.md", growth_markdown(g, rows, figures))
    return [out_dir / n for n in names]


def growth_figure(g: Growth, rows: Sequence[dict[str, Any]], target: Path | None = None):
    """Build time and peak memory against roadmap size (one line per planner and obstacle count)
    and against obstacle count (one line per planner and roadmap size). Returns the Figure, and
    writes it (closing it) when given a target."""
    import mavplan.figures.map  # noqa: F401  (selects matplotlib's Agg backend before pyplot loads)
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullFormatter

    from mavplan.bench.figures import _plural
    from mavplan.figures.map import save

    colours = _planner_colours(g.planners)
    fig, axes = plt.subplots(2, 2, figsize=(13, 8), dpi=110)
    markers = "osD^v<>p"
    sized = [r for r in rows if r["size"] is not None]
    for col, (metric, label) in enumerate((("build_s_median", "roadmap build [s]"),
                                           ("peak_mem_mib_median", "peak memory [MiB]"))):
        ax = axes[0, col]
        for name in g.planners:
            for i, n in enumerate(g.obstacles):
                pts = sorted((r["roadmap_nodes"] or r["size"], r[metric]) for r in sized
                             if r["planner"] == name and r["obstacles"] == n and r[metric] is not None)
                if pts:
                    ax.plot(*zip(*pts), marker=markers[i % len(markers)], color=colours[name], lw=1,
                            label=f"{name}, {n} obstacles")
        ax.set_xlabel("roadmap nodes (built)")
        ax = axes[1, col]
        for name in g.planners:
            values = sorted({r["size"] for r in rows if r["planner"] == name}, key=lambda v: v or 0)
            for i, v in enumerate(values):
                pts = sorted((r["obstacles"], r[metric]) for r in rows
                             if r["planner"] == name and r["size"] == v and r[metric] is not None)
                if pts:
                    ax.plot(*zip(*pts), marker=markers[i % len(markers)], color=colours[name], lw=1,
                            label=f"{name}" + (f", {SIZE_PARAMS[name]} = {v}" if v is not None else ""))
        ax.set_xlabel("obstacles")
        for ax in axes[:, col]:
            ax.set_ylabel(label)
            ax.set_xscale("symlog" if any(r["obstacles"] == 0 for r in rows) and ax is axes[1, col] else "log")
            ax.set_yscale("log")
            _plain_log_ticks(ax, "xy" if ax.get_xscale() == "log" else "y")
            ax.grid(True, which="both", alpha=0.25)
        counts = sorted(set(g.obstacles))
        if axes[1, col].get_xscale() == "symlog" and len(counts) <= 8:  # 0 obstacles: label the counts swept
            axes[1, col].xaxis.set_major_locator(FixedLocator(counts))
            axes[1, col].xaxis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
            axes[1, col].xaxis.set_minor_formatter(NullFormatter())
    if not any(r["peak_mem_mib_median"] is not None for r in rows):  # --no-memory: say so, draw no axes
        for ax in axes[:, 1]:
            ax.cla()
            ax.set_axis_off()
            ax.text(0.5, 0.5, "peak memory not measured (--no-memory)", ha="center", va="center",
                    transform=ax.transAxes, fontsize=9, color="0.4")
    for row in axes:  # both columns of a row draw the same lines: one legend, outside the data
        handles, labels = row[0].get_legend_handles_labels()
        if handles:
            row[1].legend(handles, labels, fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), framealpha=0.9)
    fig.suptitle(f"growth: {g.area_m:g} m square, {_plural(g.queries, 'query')}, median of {_plural(g.runs, 'run')}"
                 " per cell", fontsize=10)
    if target is not None:
        save(fig, target)
    return fig


def growth_markdown(g: Growth, rows: Sequence[dict[str, Any]], figure: bool) -> str:
    meta = metadata(g.execution, g.memory)
    lines = ["# mavplan bench --grid: growth", "",
             f"Random scenarios from mavplan.scenario.generate: a {g.area_m:g} m square, {g.queries} queries, seed {g.seed}, "
             f"obstacle counts {', '.join(map(str, g.obstacles))}; {g.runs} run(s) per cell (seeds "
             f"{g.seed}..{g.seed + g.runs - 1}). Paths are shortcut but not tautened (the grid measures the roadmap).",
             f"Executor {meta['executor']} with {meta['workers']} worker(s); wall time {meta['wall_s']:.1f} s; "
             f"{meta['machine']['cpus']} CPUs, {meta['machine']['platform']}. Memory: {meta['memory']}.", ""]
    body = [[str(r["obstacles"]), r["planner"], f"{r['size_param']} = {r['size']}" if r["size_param"] else "–",
             _fi(r["roadmap_nodes"]), _fi(r["roadmap_edges"]), _fs(r["build_s_median"]),
             f"{_fs(r['build_s_min'])}–{_fs(r['build_s_max'])}", _fs(r["query_s_median"]),
             _fm(r["peak_mem_mib_median"]), f"{100 * r['success_rate']:.0f} %", _fs(r["world_build_s"])]
            for r in rows]
    lines += _table(["obstacles", "planner", "size", "nodes", "edges", "build [s]", "build min–max",
                     "query [s]", "peak mem [MiB]", "success", "world build [s]"], body)
    if figure:
        lines += ["", "![growth](growth.png)"]
    return "\n".join(lines) + "\n"
