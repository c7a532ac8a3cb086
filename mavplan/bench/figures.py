"""The bench's figures, drawn with mavplan.figures.map: time and length per simulation (like the
paper's Figs. 22 and 23) and one map per query with every planner's paths.

Each figure function builds and returns its matplotlib Figure, and writes it when given a target
(the file is then written and the figure closed; the returned object can still be inspected)."""

from __future__ import annotations

import functools
import math
from pathlib import Path
from typing import Any, Sequence

import numpy as np

import mavplan.figures.map  # noqa: F401  (selects matplotlib's Agg backend before pyplot loads)
from mavplan.bench.formatting import _xy
from mavplan.bench.paper import PAPER, Bench
from mavplan.bench.runs import RunRecord
from mavplan.bench.stats import _median, _value

# The paper's reference build times, drawn only for the planners that ran.
PAPER_LINES = (("prm", "--"), ("voronoi", "-."))
NO_PATH = "no path"
# Above this many queries the per-query captions of Figs. 22-23 shrink to "q3".
FULL_CAPTIONS = 6


# ------------------------------------------------------------------------------ shared pieces


def _planner_colours(names: Sequence[str]) -> dict[str, Any]:
    import matplotlib.pyplot as plt

    cmap = plt.get_cmap("tab10").colors
    return {name: cmap[i % len(cmap)] for i, name in enumerate(names)}


def _plural(n: int, word: str) -> str:
    """'1 run', '2 runs', '3 queries'."""
    if n == 1:
        return f"{n} {word}"
    return f"{n} {word[:-1]}ies" if word.endswith("y") else f"{n} {word}s"


def write_figures(b: Bench, out_dir: Path) -> list[str]:
    """Fig. 22 (time per simulation), Fig. 23 (length per simulation), one map per query."""
    names = ["fig22_time.png", "fig23_length.png"]
    time_figure(b, out_dir / names[0])
    length_figure(b, out_dir / names[1])
    for q in range(len(b.scenario.queries)):
        name = f"query_{q}.png"
        query_figure(b, q, out_dir / name)
        names.append(name)
    return names


def _finish(fig, target: Path | None):
    if target is not None:
        from mavplan.figures.map import save

        save(fig, target)
    return fig


def _runs(b: Bench, name: str, query: int | None = None) -> list[RunRecord]:
    return sorted((r for r in b.records if r.planner == name and (query is None or r.query == query)),
                  key=lambda r: (r.query, r.seed))


def _simulation_x(b: Bench, r: RunRecord, dodge: float = 0.0) -> float:
    return r.query * b.runs + (r.seed - b.seed) + 1 + dodge


def _dodges(names: Sequence[str], width: float = 0.36) -> dict[str, float]:
    """Small x offsets per planner, so that coinciding values stay visible."""
    n = len(names)
    return {name: (i - (n - 1) / 2) * (width / max(n - 1, 1)) for i, name in enumerate(names)}


def _no_path_handle(label: str = NO_PATH):
    from matplotlib.lines import Line2D

    return Line2D([], [], color="black", marker="x", ms=6, mew=1.4, ls="none", label=label)


def _legend_right(ax, extra: Sequence = ()) -> None:
    """The axes' labelled artists (and ``extra`` proxies) in a legend outside, right of the axes."""
    handles, labels = ax.get_legend_handles_labels()
    handles, labels = handles + list(extra), labels + [h.get_label() for h in extra]
    if handles:
        ax.legend(handles, labels, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0,
                  framealpha=0.9)


# ------------------------------------------------------------------------------ log axes


def _plain_number(v: float, _pos=None) -> str:
    return f"{v:.6g}"


# mantissas of the major ticks, sparsest first (no 7 and 9 in the densest: too close to 8 and 10)
LOG_SUBS = ((1.0,), (1.0, 2.0, 5.0), (1.0, 2.0, 3.0, 5.0, 7.0), (1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0))


def log_tick_values(vmin: float, vmax: float, min_ticks: int = 4, max_ticks: int = 9) -> list[float]:
    """Major ticks for a log axis from vmin to vmax: 1, 2, 5 (or 1, 2, 3, 5, 7, or 1, 1.5, 2, 3, 4, 5, 6, 8)
    times powers of ten, the sparsest such set with at least ``min_ticks`` values in range (powers
    of ten alone need only three, and are thinned to at most ``max_ticks``); on ranges too short
    for any of them, evenly spaced round values."""
    from matplotlib.ticker import MaxNLocator

    vmin, vmax = sorted((float(vmin), float(vmax)))
    if not (vmin > 0 and math.isfinite(vmax)):
        return []
    if vmax <= vmin * (1 + 1e-9):
        return [vmin]
    lo, hi, eps = math.floor(math.log10(vmin)), math.ceil(math.log10(vmax)), 1e-9
    for subs in LOG_SUBS:
        inside = [float(f"{m * 10.0 ** e:.12g}") for e in range(lo, hi + 1) for m in subs
                  if vmin * (1 - eps) <= m * 10.0 ** e <= vmax * (1 + eps)]
        if len(inside) >= (3 if len(subs) == 1 else min_ticks):
            return inside[::math.ceil(len(inside) / max_ticks)]
    linear = MaxNLocator(nbins=min_ticks + 1, steps=[1, 2, 5, 10], min_n_ticks=3).tick_values(vmin, vmax)
    return [float(f"{v:.12g}") for v in linear if v > 0]


@functools.cache
def _plain_log_locator_class():
    from matplotlib.ticker import Locator

    class PlainLogLocator(Locator):
        """log_tick_values() over the axis's current view."""

        def __call__(self):
            return self.tick_values(*self.axis.get_view_interval())

        def tick_values(self, vmin, vmax):
            return np.asarray(log_tick_values(vmin, vmax), float)

    return PlainLogLocator


def _plain_log_ticks(ax, axes: str = "y") -> None:
    """Log axes labelled 0.01, 0.02, 0.05 ... instead of 2 x 10^-2, with enough labelled ticks on
    short ranges (see log_tick_values); minor ticks stay unlabelled."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    for which in axes:
        axis = ax.yaxis if which == "y" else ax.xaxis
        axis.set_major_locator(_plain_log_locator_class()())
        axis.set_major_formatter(FuncFormatter(_plain_number))
        axis.set_minor_locator(LogLocator(subs="auto"))
        axis.set_minor_formatter(NullFormatter())


# ------------------------------------------------------------------------------ Figs. 22 and 23


def _query_blocks(ax, b: Bench, top_labels: bool) -> None:
    from matplotlib.ticker import MaxNLocator

    full = len(b.scenario.queries) <= FULL_CAPTIONS
    for q, query in enumerate(b.scenario.queries):
        if q:
            ax.axvline(q * b.runs + 0.5, color="grey", lw=0.6, ls=":")
        if top_labels:
            caption = f"q{q}: {_xy(query.start)}→{_xy(query.goal)}" if full else f"q{q}"
            ax.text(q * b.runs + (b.runs + 1) / 2, 1.01, caption, transform=ax.get_xaxis_transform(),
                    ha="center", va="bottom", fontsize=7)
    ax.set_xlim(0.5, len(b.scenario.queries) * b.runs + 0.5)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True, steps=[1, 2, 5, 10]))  # simulations are numbered


def _mark_no_path(ax, xs: Sequence[float], colour, data_y: Sequence[float] | None = None) -> None:
    """An 'x' per run without a path: at ``data_y`` or, without one, along the bottom of the axes."""
    if not xs:
        return
    if data_y is None:
        ax.plot(xs, [0.035] * len(xs), transform=ax.get_xaxis_transform(), ls="none", marker="x", ms=6, mew=1.4,
                color=colour, zorder=5, clip_on=False)
    else:
        ax.plot(xs, data_y, ls="none", marker="x", ms=6, mew=1.4, color=colour, zorder=5)


def time_figure(b: Bench, target: Path | None = None):
    """Like the paper's Fig. 22: roadmap and total computational time per simulation and planner
    (runs without a path marked x at their time)."""
    import matplotlib.pyplot as plt

    colours, dodge = _planner_colours(b.planners), _dodges(b.planners)
    fig, axes = plt.subplots(2, 1, figsize=(13, 7), dpi=110, sharex=True)
    failed = [r for r in b.records if not r.found]
    for ax, metric, label in ((axes[0], "build_s", "roadmap build [s]"),
                              (axes[1], "total_s", "build + query + smoothing [s]")):
        for name in b.planners:
            rs = _runs(b, name)
            x, y = [_simulation_x(b, r, dodge[name]) for r in rs], [_value(r, metric) for r in rs]
            found = [i for i, r in enumerate(rs) if r.found]  # 'o' on runs with a path, 'x' on the others
            ax.plot(x, y, marker="o" if found else "None", markevery=found or None, ms=3.5, lw=0.8,
                    color=colours[name], label=name)
            lost = [i for i, r in enumerate(rs) if not r.found]
            _mark_no_path(ax, [x[i] for i in lost], colours[name], [y[i] for i in lost])
        ax.set_yscale("log")
        _plain_log_ticks(ax)
        ax.set_ylabel(label)
        ax.grid(True, which="major", axis="y", alpha=0.3)
        _query_blocks(ax, b, ax is axes[0])
    for key, ls in PAPER_LINES:
        if key in b.planners:
            axes[0].axhline(PAPER[key]["roadmap_s"], color="black", lw=0.9, ls=ls,
                            label=f"paper: {PAPER[key]['label']} ≈ {PAPER[key]['roadmap_s']:g} s (average, MATLAB)")
    _legend_right(axes[0], [_no_path_handle()] if failed else [])
    axes[0].set_title(f"scenario {b.scenario.name}: computational time per simulation and planner "
                      f"({_plural(b.runs, 'run')} per query, timed inside each run)", fontsize=10, pad=16)
    axes[1].set_xlabel("simulation (grouped by query, one seed each)")
    return _finish(fig, target)


def length_figure(b: Bench, target: Path | None = None):
    """Like the paper's Fig. 23: path length per simulation and planner, against the optimum
    (runs without a path marked x along the bottom)."""
    import matplotlib.pyplot as plt

    colours, dodge = _planner_colours(b.planners), _dodges(b.planners)
    fig, axes = plt.subplots(2, 1, figsize=(13, 7), dpi=110, sharex=True)
    failed = [r for r in b.records if not r.found]
    for name in b.planners:
        rs = _runs(b, name)
        ok = [r for r in rs if r.found]
        x = [_simulation_x(b, r, dodge[name]) for r in ok]
        axes[0].plot(x, [r.length_m for r in ok], ls="none", marker="o", ms=4, mfc="none", color=colours[name],
                     alpha=0.6, label=f"{name} raw")
        axes[0].plot(x, [r.smoothed_length_m for r in ok], ls="none", marker="o", ms=3.5, color=colours[name],
                     label=f"{name} smoothed")
        # every run, so that the line breaks where a run has no path
        axes[1].plot([_simulation_x(b, r, dodge[name]) for r in rs],
                     [100 * (r.smoothed_ratio - 1) if r.found and r.smoothed_ratio is not None else np.nan
                      for r in rs], marker="o", ms=3.5, lw=0.8, color=colours[name], label=name)
        lost = [_simulation_x(b, r, dodge[name]) for r in rs if not r.found]
        for ax in axes:
            _mark_no_path(ax, lost, colours[name])
    labelled = False
    for o in b.optimum:
        if o.length_m is not None:
            lo, hi = o.query * b.runs + 0.6, (o.query + 1) * b.runs + 0.4
            axes[0].plot([lo, hi], [o.length_m] * 2, color="black", lw=1.2,
                         label=None if labelled else "optimum (visibility graph)")
            labelled = True
    axes[1].axhline(0.0, color="black", lw=1.0)
    axes[0].set_ylabel("path length [m]")
    axes[1].set_ylabel("smoothed length above optimum [%]")
    if not any(r.found for r in b.records):  # nothing to measure: say so instead of a ±0.04 m axis
        for ax in axes:
            ax.set_ylim(0.0, 1.0)
            ax.set_yticks([])
        axes[0].text(0.5, 0.5, "no run found a path", transform=axes[0].transAxes, ha="center", va="center")
    for ax in axes:
        ax.grid(True, axis="y", alpha=0.3)
        _query_blocks(ax, b, ax is axes[0])
        _legend_right(ax, [_no_path_handle()] if failed else [])
    axes[0].set_title(f"scenario {b.scenario.name}: path length per simulation and planner (hollow: raw, "
                      "filled: smoothed, x: no path)", fontsize=10, pad=16)
    axes[1].set_xlabel("simulation (grouped by query, one seed each)")
    return _finish(fig, target)


# ------------------------------------------------------------------------------ one map per query


def _query_label(name: str, rs: Sequence[RunRecord]) -> str:
    """'prm: 2/2 runs found a path' and, below it, the median smoothed length (and any collisions)."""
    found = [r for r in rs if r.found]
    label = f"{name}: {len(found)}/{_plural(len(rs), 'run')} found a path"
    if found:
        label += f"\nmedian {_median(r.smoothed_length_m for r in found):.2f} m"
        collisions = sum(1 for r in found if not r.success)
        if collisions:
            label += f", {collisions} with a collision"
    return label


def query_figure(b: Bench, q: int, target: Path | None = None):
    """Every planner's paths (all runs) for one query over the map; the legend, right of the map,
    names every planner with how many of its runs found a path."""
    from matplotlib.lines import Line2D

    from mavplan.figures.map import draw_path, draw_queries, draw_world, new_axes

    colours = _planner_colours(b.planners)
    query = b.scenario.queries[q]
    fig, ax = new_axes(f"{b.scenario.name} q{q}: {_xy(query.start)} → {_xy(query.goal)}\n"
                       f"{_plural(b.runs, 'run')} per planner (dotted: raw, solid: smoothed)")
    fig.set_size_inches(9.0, 6.5)  # room for the legend right of the map
    draw_world(ax, b.world)
    handles = []
    for name in b.planners:
        rs = _runs(b, name, q)
        found = [r for r in rs if r.found]
        for r in found:
            draw_path(ax, r.path, color=colours[name], lw=0.6, ls=":", alpha=0.5, zorder=4)
            draw_path(ax, r.smoothed, color=colours[name], lw=1.4, alpha=0.55)
        style = {"color": colours[name], "lw": 1.4} if found else {"color": colours[name], "lw": 0, "marker": "x",
                                                                  "ms": 6, "mew": 1.4}
        handles.append(Line2D([], [], label=_query_label(name, rs), **style))
    best = b.optimum[q]
    if best.path is not None:
        draw_path(ax, best.path, color="black", lw=0.9, ls="--", zorder=6)
        handles.append(Line2D([], [], color="black", lw=0.9, ls="--", label=f"optimum {best.length_m:.2f} m"))
    else:
        handles.append(Line2D([], [], color="black", lw=0, marker="x", ms=6, mew=1.4,
                              label="optimum (visibility graph):\nno path exists"))
    draw_queries(ax, b.scenario.queries, only=[q])
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize=7,
              framealpha=0.9, labelspacing=0.8)
    return _finish(fig, target)
