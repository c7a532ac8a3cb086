"""What a finished bench writes: bench.json, bench.csv and report.md (the paper's Table 1 layout),
with the run's metadata (executor, machine, versions); write_bench() also draws the figures."""

from __future__ import annotations

import csv
import io
import json
import os
import platform
from datetime import datetime, timezone
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any, Iterable, Sequence

from mavplan import __version__, atomic
from mavplan.bench.executors import Execution
from mavplan.bench.figures import write_figures
from mavplan.bench.formatting import _cell, _csv_value, _fl, _fm, _fr, _fs, _table, _xy
from mavplan.bench.ompl import is_ompl
from mavplan.bench.outputs import staged_outputs
from mavplan.bench.paper import PAPER, Bench
from mavplan.bench.runs import RunRecord
from mavplan.bench.stats import by_planner, ompl_comparison, spread, summarize
from mavplan.planning.pipeline import scenario_reference

MEMORY_METHOD = ("tracemalloc peak of Python and numpy allocations during an untimed repeat of the run "
                 "with the same seed (GEOS-internal memory not counted; none for OMPL planners, whose "
                 "allocations are C++)")


# ------------------------------------------------------------------------------ metadata


def machine() -> dict[str, Any]:
    return {"platform": platform.platform(), "machine": platform.machine(), "processor": platform.processor(),
            "cpus": os.cpu_count(), "python": platform.python_version()}


def versions(extra: Iterable[str] = ()) -> dict[str, str]:
    out = {"mavplan": __version__}
    for name in ("numpy", "scipy", "shapely", "matplotlib", *extra):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            continue
    return out


def metadata(execution: Execution, memory: bool, extra: dict[str, Any] | None = None) -> dict[str, Any]:
    wanted = ["dask", "distributed"] if execution.executor == "dask" else []
    return {"created": datetime.now(timezone.utc).isoformat(timespec="seconds"), "executor": execution.executor,
            "workers": execution.workers, "scheduler": execution.scheduler, "wall_s": execution.wall_s,
            "timing": "time.perf_counter inside each run: roadmap build, query and smoothing separately",
            "memory": MEMORY_METHOD if memory else "not measured",
            "machine": machine(), "versions": versions(wanted + ["ompl"]), **(extra or {})}


def bench_document(b: Bench) -> dict[str, Any]:
    meta = metadata(b.execution, b.memory, {"runs_per_planner_and_query": b.runs, "seeds": [b.seed, b.seed + b.runs - 1],
                                            "planners": b.planners, "ompl_seeding": _ompl_note(b.planners)})
    return {"scenario": b.scenario.name, "scenario_file": _source_label(b), "metadata": meta,
            "optimum": [{"query": o.query, "start": list(b.scenario.queries[o.query].start),
                         "goal": list(b.scenario.queries[o.query].goal), "length_m": o.length_m} for o in b.optimum],
            "summary": summarize(b.records), "planners": by_planner(b.records),
            "ompl_comparison": ompl_comparison(b.records), "runs": [r.to_json() for r in b.records]}


def _ompl_note(planners: Sequence[str]) -> str | None:
    return "OMPL seeds itself once per process: ompl:* runs are labelled, not reproduced, by seed" \
        if any(is_ompl(p) for p in planners) else None


def _source_label(b: Bench) -> str:
    if b.source.generate is not None:
        n, size, q, seed = b.source.generate
        return f"<generated: {n} obstacles, {size:g} m, {q} queries, seed {seed}>"
    return scenario_reference(b.scenario)


# ------------------------------------------------------------------------------ writers

CSV_FIELDS = ("scenario", "planner", "query", "seed", "start", "goal", "found", "success", "reason", "length_m",
              "smoothed_length_m", "optimum_m", "ratio", "smoothed_ratio", "min_clearance_m", "raw_free",
              "smoothed_free", "intrusion_m", "build_s", "query_s", "smooth_s", "total_s", "peak_mem_mib",
              "roadmap_nodes", "roadmap_edges", "obstacles", "world_build_s", "worker_pid", "params")


def csv_text(records: Sequence[RunRecord], fields: Sequence[str] = CSV_FIELDS) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(fields), extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in records:
        w.writerow({k: _csv_value(v) for k, v in r.row().items()})
    return buf.getvalue()


# Every file name write_bench may produce (stale ones are removed from a reused --out).
BENCH_FILES = ("bench.csv", "report.md", "bench.json", "fig22_time.png", "fig23_length.png", "query_*.png")


def write_bench(b: Bench, out_dir: Path, figures: bool = True) -> list[Path]:
    """bench.json, bench.csv, report.md and (optionally) the figures, each written atomically."""
    out_dir = Path(out_dir)
    doc = bench_document(b)
    with staged_outputs(out_dir, BENCH_FILES) as stage:
        fig_names = write_figures(b, stage) if figures else []
        atomic.write_text(stage / "bench.csv", csv_text(b.records))
        atomic.write_text(stage / "report.md", report_markdown(b, doc, fig_names))
        atomic.write_text(stage / "bench.json", json.dumps(doc, indent=1, allow_nan=False) + "\n")
    return [out_dir / n for n in [*fig_names, "bench.csv", "report.md", "bench.json"]]


def report_markdown(b: Bench, doc: dict[str, Any], figures: Sequence[str]) -> str:
    """The Markdown report: the paper's Table 1 layout with the paper's numbers beside ours."""
    meta = doc["metadata"]
    lines = [f"# mavplan bench: {b.scenario.name}", "",
             f"Scenario {doc['scenario_file']}; planners {', '.join(b.planners)}; {b.runs} runs per planner and "
             f"query (seeds {b.seed}..{b.seed + b.runs - 1}), {len(b.records)} runs in all.",
             f"Executor {meta['executor']} with {meta['workers']} worker(s)"
             + (f" at {meta['scheduler']}" if meta["scheduler"] and meta["scheduler"] != "LocalCluster" else "")
             + f"; wall time {meta['wall_s']:.2f} s; {meta['machine']['cpus']} CPUs, {meta['machine']['platform']}, "
               f"Python {meta['machine']['python']}.",
             f"Timings are taken inside each run ({meta['timing']}), so parallel workers do not add their "
             f"start-up or scheduling to them{_contention(meta)}. Memory: {meta['memory']}.", ""]
    lines += _table1(b)
    lines += ["", "## Per query and planner", "",
              "Median (min–max) over the runs; lengths in m, times in s, memory in MiB; `/opt` is the length divided "
              "by the optimum of the same query; IQRs are in bench.json.", ""]
    rows = []
    for s in doc["summary"]:
        rows.append([f"q{s['query']}", s["planner"], f"{s['success']}/{s['runs']}", _cell(s["build_s"], _fs),
                     _cell(s["query_s"], _fs), _cell(s["smooth_s"], _fs), _cell(s["length_m"], _fl),
                     _cell(s["smoothed_length_m"], _fl), _cell(s["ratio"], _fr), _cell(s["smoothed_ratio"], _fr),
                     _fl(s["min_clearance_m"] and s["min_clearance_m"]["min"]), _cell(s["peak_mem_mib"], _fm)])
    lines += _table(["query", "planner", "success", "build", "query", "smooth", "raw length", "smoothed length",
                     "raw /opt", "smoothed /opt", "min clearance", "peak mem"], rows)
    lines += ["", "All queries together:", ""]
    rows = [[p["planner"], f"{p['success']}/{p['runs']}", _cell(p["build_s"], _fs), _cell(p["total_s"], _fs),
             _cell(p["ratio"], _fr), _cell(p["smoothed_ratio"], _fr), str(p["collisions"])] for p in doc["planners"]]
    lines += _table(["planner", "success", "build", "build+query+smooth", "raw /opt", "smoothed /opt",
                     "final paths not collision-free"], rows)
    if doc["ompl_comparison"]:
        lines += ["", "## Against OMPL", "",
                  "Same world, same queries, one run. `prm faster` is the OMPL planner's median time over mavplan "
                  "prm's (roadmap builds compared only with OMPL's roadmap planners). "
                  f"{_ompl_note(b.planners)}.", ""]
        rows = [[c["planner"], _fs(c["build_s_median"]), _fs(c["reference_build_s_median"]),
                 _speedup(c["build_s_speedup"]), _speedup(c["total_s_speedup"]), _fl(c["smoothed_length_median"]),
                 _fl(c["reference_smoothed_length_median"]), _fr(c["smoothed_ratio_median"]),
                 "yes" if c["reference_not_longer"] else "no", f"{c['found']}/{c['runs']}",
                 f"{c['collisions']} (raw {c['raw_collisions']}, deepest {c['max_intrusion_m'] * 1e3:.1f} mm)"]
                for c in doc["ompl_comparison"]]
        lines += _table(["planner", "build [s]", "prm build [s]", "prm faster (build)", "prm faster (total)",
                         "simplified length", "prm smoothed length", "simplified /opt", "prm not longer", "found",
                         "paths in collision"], rows)
    if figures:
        lines += ["", "## Figures", ""] + [f"- [{name}]({name})" for name in figures]
    lines += ["", "## Every run", ""]
    rows = [[r.planner, f"q{r.query}", str(r.seed), "yes" if r.success else ("collision" if r.found else "no path"),
             _fl(r.length_m), _fl(r.smoothed_length_m), _fr(r.smoothed_ratio), _fs(r.build_s), _fs(r.query_s),
             _fs(r.smooth_s), _fm(r.peak_mem_mib)] for r in b.records]
    lines += _table(["planner", "query", "seed", "success", "raw length", "smoothed length", "smoothed /opt",
                     "build", "query", "smooth", "peak mem"], rows)
    return "\n".join(lines) + "\n"


def _contention(meta: dict[str, Any]) -> str:
    """Parallel runs still share the machine: say so when they had to share cores."""
    workers, cpus = meta["workers"], meta["machine"]["cpus"] or 1
    if meta["scheduler"] not in (None, "LocalCluster"):  # a remote cluster: not this machine's cores
        return ""
    if workers > 1 and workers >= cpus:
        return (f"; but {workers} workers on {cpus} CPUs compete for cores and memory bandwidth, so these "
                "timings run higher than with --workers 1, which is what to use when timings are compared")
    return ""


def _speedup(x: float | None) -> str:
    return "–" if x is None else f"{x:.3g} x"


def _sims(first: int, last: int) -> str:
    return f"sim {first}" if first == last else f"sim {first}-{last}"


def _times(n: int) -> str:
    return {1: "once", 2: "twice"}.get(n, f"{n} times")


def _table1(b: Bench) -> list[str]:
    """Columns per simulation pair (one query each, as the paper's Table 1), rows per quantity."""
    queries = list(range(len(b.scenario.queries)))
    groups = {(r.planner, r.query): [] for r in b.records}
    for r in b.records:
        groups[(r.planner, r.query)].append(r)
    header = ["", *[_sims(q * b.runs + 1, (q + 1) * b.runs) for q in queries], "all"]
    rows = [["[x₀ y₀] [m]", *[_xy(b.scenario.queries[q].start) for q in queries], ""],
            ["[x_f y_f] [m]", *[_xy(b.scenario.queries[q].goal) for q in queries], ""],
            ["optimum length [m] (visibility graph)", *[_fl(b.optimum[q].length_m) for q in queries], ""],
            [f"**paper**: {PAPER['prm']['label']}, roadmap time [s]", *["" for _ in queries],
             f"≈ {PAPER['prm']['roadmap_s']:g} (average)"],
            [f"**paper**: {PAPER['voronoi']['label']}, roadmap time [s]", *["" for _ in queries],
             f"≈ {PAPER['voronoi']['roadmap_s']:g} (average)"],
            ["**paper**: path lengths", *["" for _ in queries], f"\"{PAPER['lengths']}\""]]
    for name in b.planners:
        rs_all = [r for r in b.records if r.planner == name]
        per_q = [groups.get((name, q), []) for q in queries]
        rows.append([f"{name}: roadmap time [s]", *[_cell(spread(r.build_s for r in rs), _fs) for rs in per_q],
                     _cell(spread(r.build_s for r in rs_all), _fs)])
        rows.append([f"{name}: build+query+smooth [s]", *[_cell(spread(r.total_s for r in rs), _fs) for rs in per_q],
                     _cell(spread(r.total_s for r in rs_all), _fs)])
        rows.append([f"{name}: smoothed length [m]",
                     *[_cell(spread(r.smoothed_length_m for r in rs if r.found), _fl) for rs in per_q], ""])
        rows.append([f"{name}: smoothed length / optimum",
                     *[_cell(spread(r.smoothed_ratio for r in rs if r.found), _fr) for rs in per_q],
                     _cell(spread(r.smoothed_ratio for r in rs_all if r.found), _fr)])
        rows.append([f"{name}: success", *[f"{sum(r.success for r in rs)}/{len(rs)}" for rs in per_q],
                     f"{sum(r.success for r in rs_all)}/{len(rs_all)}"])
    return (["## Table 1, laid out as in the paper", "",
             "One column per start/goal pair, as in the paper's Table 1 (the paper ran each pair twice per planner, "
             f"simulations 1-10; here each pair ran {_times(b.runs)} per planner, simulations numbered as in "
             "Figs. 22-23). Cells: median (min–max). Rows marked "
             "**paper** are the paper's own headline numbers (section 3.3 and Figs. 22-23: MATLAB, hardware not "
             "stated); it reports only averages over all simulations, so they stand in the last column.", ""]
            + _table(header, rows))
