"""Figures in the style of the paper: the map, raw and inflated obstacles, roadmaps and paths.

Drawn on matplotlib's Agg canvas without pyplot (which costs a quarter of a second to import),
and every layer of many shapes is one artist: obstacles one compound path per layer, outlines
and roadmap edges one LineCollection each, so 500 obstacles draw as fast as 5.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Iterable, Sequence

import matplotlib
import numpy as np
import shapely
from matplotlib.backend_bases import FigureCanvasBase
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PathCollection
from matplotlib.figure import Figure
from matplotlib.path import Path as MplPath

from mavplan.atomic import atomic_path
from mavplan.errors import MavplanError
from mavplan.scenario import Scenario
from mavplan.world import World

matplotlib.use("Agg")  # for figures made with pyplot (the bench's): no display needed

# matplotlib's "tab10" colours
QUERY_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
                 "#bcbd22", "#17becf")


def new_axes(title: str, size: float = 6.5):
    fig = Figure(figsize=(size, size), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.set_title(title, fontsize=10)
    ax.set_aspect("equal")
    ax.set_xlabel("x east [m]")
    ax.set_ylabel("y north [m]")
    return fig, ax


def _polygons(geoms) -> list:
    parts = shapely.get_parts(np.asarray(geoms, dtype=object).ravel())
    return [p for p in parts if p.geom_type == "Polygon" and not p.is_empty]


def _fill(ax, geoms, **kw) -> None:
    """All polygons of ``geoms`` (a geometry or a list), holes kept, as one compound path."""
    polys = [shapely.geometry.polygon.orient(p, sign=1.0) for p in _polygons(geoms)]
    if not polys:
        return
    rings = shapely.get_rings(polys)  # exteriors counter-clockwise, holes clockwise: nonzero fill
    coords, ring = shapely.get_coordinates(rings, return_index=True)
    codes = np.full(len(coords), MplPath.LINETO, np.uint8)
    first = np.r_[0, np.flatnonzero(ring[1:] != ring[:-1]) + 1]
    codes[first] = MplPath.MOVETO
    codes[np.r_[first[1:] - 1, len(coords) - 1]] = MplPath.CLOSEPOLY
    style = {"facecolors": kw.pop("color", "grey"), "edgecolors": "none", "linewidths": 0}
    style.update(kw)
    # A collection, not a patch: add_patch walks every curve segment to update the data limits.
    ax.add_collection(PathCollection([MplPath(coords, codes)], **style), autolim=False)


def polylines(ax, coords: np.ndarray, starts: np.ndarray, **kw) -> None:
    """Many polylines (``coords``, each beginning at an index in ``starts``) as one path: one
    artist however many lines, drawn in a single call."""
    if len(coords) == 0:
        return
    codes = np.full(len(coords), MplPath.LINETO, np.uint8)
    codes[starts] = MplPath.MOVETO
    style = {"facecolors": "none", "edgecolors": kw.pop("color", "black"), "linewidths": kw.pop("lw", 1.0),
             "linestyles": kw.pop("ls", "solid")}
    style.update(kw)
    ax.add_collection(PathCollection([MplPath(coords, codes)], **style), autolim=False)


def _outline(ax, geoms, **kw) -> None:
    """Every ring of ``geoms``, as one path."""
    polys = _polygons(geoms)
    if not polys:
        return
    coords, ring = shapely.get_coordinates(shapely.get_rings(polys), return_index=True)
    polylines(ax, coords, np.r_[0, np.flatnonzero(ring[1:] != ring[:-1]) + 1], **kw)


def draw_world(ax, world: World) -> None:
    """Area, free-space boundary, inflated obstacles (light) and raw obstacles (dark)."""
    _outline(ax, world.area, color="black", lw=1.2)
    _fill(ax, world.inflated, color="#f4b6b6", zorder=1)
    _fill(ax, [ob.polygon() for ob in world.obstacles], color="#8b1a1a", zorder=2)
    _outline(ax, world.free, color="#b03030", lw=0.5, ls=":", zorder=2)
    set_map_limits(ax, world)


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
    """Roadmap or Voronoi edges as one path (fast for tens of thousands of edges)."""
    if len(a) == 0:
        return
    style = {"color": "#7f9fbf", "lw": 0.3, "alpha": 0.6, "zorder": 3}
    style.update(kw)
    polylines(ax, np.stack([a, b], axis=1).reshape(-1, 2), np.arange(0, 2 * len(a), 2), **style)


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


def map_axes(title: str, world: World):
    """Axes for a map of the world, laid out before anything heavy is drawn: tight_layout draws
    the whole figure to measure its labels, and would draw every obstacle twice."""
    fig, ax = new_axes(title)
    set_map_limits(ax, world)
    fig.tight_layout()
    return fig, ax


def set_map_limits(ax, world: World) -> None:
    xmin, ymin, xmax, ymax = world.area.bounds
    pad = 0.03 * max(xmax - xmin, ymax - ymin)
    ax.set_xlim(xmin - pad, xmax + pad)
    ax.set_ylim(ymin - pad, ymax + pad)


def save(fig, target: str | Path, layout: bool = True) -> None:
    """Write the figure atomically in the format its suffix names, and close it. ``layout``:
    apply tight_layout first (figures from map_axes are laid out already)."""
    fmt = figure_format(target)
    if layout:
        fig.tight_layout()
    # PNG at zlib level 1: a third the encoding time of the default, a slightly larger file
    extra = {"pil_kwargs": {"compress_level": 1}} if fmt == "png" else {}
    with atomic_path(target) as tmp:
        fig.savefig(tmp, format=fmt, **extra)
    if "matplotlib.pyplot" in sys.modules:  # figures made with pyplot (the bench's) are closed there
        sys.modules["matplotlib.pyplot"].close(fig)


def draw_rally(ax, scenario: Scenario) -> None:
    if scenario.rally:
        rally = np.asarray(scenario.rally, float)
        ax.scatter(rally[:, 0], rally[:, 1], marker="^", s=60, c="#2ca02c", edgecolors="black", zorder=6,
                   label="rally points")


def scenario_figure(scenario: Scenario, world: World, target: str | Path) -> None:
    fig, ax = map_axes(f"{scenario.name}: area, obstacles (inflated by {world.inflation:g} m) and queries", world)
    draw_world(ax, world)
    draw_queries(ax, scenario.queries)
    draw_rally(ax, scenario)
    if scenario.rally:
        ax.legend(loc="upper right", fontsize=7, framealpha=0.85)
    save(fig, target, layout=False)


def planner_figure(scenario: Scenario, world: World, run, target: str | Path) -> None:
    """The paper's Figs. 7-9 / 11-13 in one: map, roadmap, raw (dashed) and smoothed paths."""
    name = run.results[0].planner if run.results else "planner"
    roadmap = run.roadmap
    stats = f", {len(roadmap.nodes)} nodes, {len(roadmap.edges)} edges" if roadmap is not None else ""
    fig, ax = map_axes(f"{scenario.name}: {name}{stats}", world)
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
    save(fig, target, layout=False)
