"""Figures in the style of the paper: the map, raw and inflated obstacles, roadmaps and paths.

Uses matplotlib's Agg backend, so figures render without a display.
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterable, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import shapely  # noqa: E402
from matplotlib.backend_bases import FigureCanvasBase  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

from mavplan.atomic import atomic_path  # noqa: E402
from mavplan.errors import MavplanError  # noqa: E402
from mavplan.scenario import Scenario  # noqa: E402
from mavplan.world import World  # noqa: E402

QUERY_COLOURS = plt.get_cmap("tab10").colors


def new_axes(title: str, size: float = 6.5):
    fig, ax = plt.subplots(figsize=(size, size), dpi=120)
    ax.set_title(title, fontsize=10)
    ax.set_aspect("equal")
    ax.set_xlabel("x east [m]")
    ax.set_ylabel("y north [m]")
    return fig, ax


def _fill(ax, geom, **kw) -> None:
    for poly in shapely.get_parts(geom):
        if poly.geom_type != "Polygon" or poly.is_empty:
            continue
        x, y = poly.exterior.xy
        ax.fill(x, y, **kw)


def _outline(ax, geom, **kw) -> None:
    for poly in shapely.get_parts(geom):
        if poly.geom_type != "Polygon" or poly.is_empty:
            continue
        for ring in [poly.exterior, *poly.interiors]:
            x, y = ring.xy
            ax.plot(x, y, **kw)


def draw_world(ax, world: World) -> None:
    """Area, free-space boundary, inflated obstacles (light) and raw obstacles (dark)."""
    _outline(ax, world.area, color="black", lw=1.2)
    for inflated in world.inflated:
        _fill(ax, inflated, color="#f4b6b6", lw=0, zorder=1)
    for ob in world.obstacles:
        _fill(ax, ob.polygon(), color="#8b1a1a", lw=0, zorder=2)
    _outline(ax, world.free, color="#b03030", lw=0.5, ls=":", zorder=2)
    xmin, ymin, xmax, ymax = world.area.bounds
    pad = 0.03 * max(xmax - xmin, ymax - ymin)
    ax.set_xlim(xmin - pad, xmax + pad)
    ax.set_ylim(ymin - pad, ymax + pad)


def draw_queries(ax, queries: Sequence, labels: bool = True, only: Iterable[int] | None = None) -> None:
    chosen = set(range(len(queries))) if only is None else set(only)
    for i, q in enumerate(queries):
        if i not in chosen:
            continue
        c = QUERY_COLOURS[i % len(QUERY_COLOURS)]
        ax.plot(*q.start, marker="o", color=c, ms=7, mec="black", zorder=6)
        ax.plot(*q.goal, marker="*", color=c, ms=11, mec="black", zorder=6)
        if labels:
            ax.annotate(f"S{i}", q.start, xytext=(4, 4), textcoords="offset points", fontsize=8)
            ax.annotate(f"F{i}", q.goal, xytext=(4, 4), textcoords="offset points", fontsize=8)


def draw_edges(ax, a: np.ndarray, b: np.ndarray, **kw) -> None:
    """Roadmap or Voronoi edges as one LineCollection (fast for tens of thousands of edges)."""
    if len(a) == 0:
        return
    style = {"colors": "#7f9fbf", "linewidths": 0.3, "alpha": 0.6, "zorder": 3}
    style.update(kw)
    ax.add_collection(LineCollection(np.stack([a, b], axis=1), **style))


def draw_nodes(ax, xy: np.ndarray, **kw) -> None:
    style = {"s": 1.5, "c": "#30507f", "zorder": 3, "linewidths": 0}
    style.update(kw)
    ax.scatter(xy[:, 0], xy[:, 1], **style)


def draw_path(ax, path: np.ndarray, label: str | None = None, **kw) -> None:
    path = np.asarray(path, float)
    style = {"color": "#1f77b4", "lw": 1.6, "zorder": 5}
    style.update(kw)
    ax.plot(path[:, 0], path[:, 1], label=label, **style)


def figure_format(target: str | Path) -> str:
    """The image format a figure file name asks for (its suffix; PNG without one)."""
    suffix = Path(target).suffix.lower().lstrip(".")
    if not suffix:
        return "png"
    supported = FigureCanvasBase.get_supported_filetypes()
    if suffix not in supported:
        raise MavplanError(f"{target}: unsupported figure format {suffix!r} "
                           f"(use one of {', '.join('.' + s for s in sorted(supported))})")
    return suffix


def save(fig, target: str | Path) -> None:
    """Write the figure atomically in the format its suffix names, and close it."""
    fmt = figure_format(target)
    fig.tight_layout()
    with atomic_path(target) as tmp:
        fig.savefig(tmp, format=fmt)
    plt.close(fig)


def draw_rally(ax, scenario: Scenario) -> None:
    if scenario.rally:
        rally = np.asarray(scenario.rally, float)
        ax.scatter(rally[:, 0], rally[:, 1], marker="^", s=60, c="#2ca02c", edgecolors="black", zorder=6,
                   label="rally points")


def scenario_figure(scenario: Scenario, world: World, target: str | Path) -> None:
    fig, ax = new_axes(f"{scenario.name}: area, obstacles (inflated by {world.inflation:g} m) and queries")
    draw_world(ax, world)
    draw_queries(ax, scenario.queries)
    draw_rally(ax, scenario)
    if scenario.rally:
        ax.legend(loc="upper right", fontsize=7, framealpha=0.85)
    save(fig, target)


def planner_figure(scenario: Scenario, world: World, run, target: str | Path) -> None:
    """The paper's Figs. 7-9 / 11-13 in one: map, roadmap, raw (dashed) and smoothed paths."""
    name = run.results[0].planner if run.results else "planner"
    roadmap = run.roadmap
    stats = f", {len(roadmap.nodes)} nodes, {len(roadmap.edges)} edges" if roadmap is not None else ""
    fig, ax = new_axes(f"{scenario.name}: {name}{stats}")
    draw_world(ax, world)
    if roadmap is not None and len(roadmap.edges):
        draw_edges(ax, roadmap.nodes[roadmap.edges[:, 0]], roadmap.nodes[roadmap.edges[:, 1]])
        if len(roadmap.nodes) <= 20000:
            draw_nodes(ax, roadmap.nodes)
    for r in run.results:
        colour = QUERY_COLOURS[r.query % len(QUERY_COLOURS)]
        if r.found:
            draw_path(ax, r.path, color=colour, lw=1.0, ls="--", alpha=0.8)
            draw_path(ax, r.smoothed, color=colour, lw=2.0,
                      label=f"q{r.query}: {r.smoothed_length_m:.1f} m (raw {r.length_m:.1f} m)")
        else:  # a failed query is shown by its ends and named in the legend
            ax.plot([], [], color=colour, lw=0, marker="x", label=f"q{r.query}: no path found")
    draw_queries(ax, scenario.queries, only=[r.query for r in run.results])
    draw_rally(ax, scenario)
    if run.results or scenario.rally:
        ax.legend(loc="upper right", fontsize=7, framealpha=0.85)
    save(fig, target)
