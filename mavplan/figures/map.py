"""Figures in the style of the paper: the map, raw and inflated obstacles, roadmaps and paths.

Drawn on matplotlib's Agg canvas without pyplot (which costs a quarter of a second to import),
and every layer of many shapes is one artist: obstacles one compound path per layer, outlines
and roadmap edges one LineCollection each, so 500 obstacles draw as fast as 5.

Made to be read by someone who did not plan them: local metres on the bottom and left axes,
longitude and latitude on the top and right ones; every layer in the legend, which sits right
of the map so that it covers nothing; obstacles the vehicle flies over drawn apart from those
that block; waypoints numbered with their mission sequence numbers; 20 query colours that stay
apart (and none shared with the rally points).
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
from mavplan.scenario.model import Scenario
from mavplan.world.free_space import World

matplotlib.use("Agg")  # for figures made with pyplot (the bench's): no display needed

# 20 colours that stay apart from each other and from the map's own (Sasha Trubetskoy's list of
# distinct colours, without its greys, white, black and the two closest to the obstacle reds).
QUERY_COLOURS = ("#4363d8", "#f58231", "#3cb44b", "#911eb4", "#e6194b", "#42d4f4", "#f032e6", "#469990",
                 "#9a6324", "#000075", "#bfef45", "#808000", "#dcbeff", "#ffe119", "#aaffc3", "#fabed4",
                 "#ffd8b1", "#a9a9a9", "#800000", "#fffac8")
RAW_COLOUR = "#8b1a1a"  # obstacles that block
GROWN_COLOUR = "#f4b6b6"  # grown by the wingspan
OVERFLOWN_COLOUR = "#c9b99b"  # low enough to fly over
RALLY_STYLE = {"marker": "^", "s": 70, "c": "white", "edgecolors": "black", "linewidths": 1.2}
LEGEND = {"loc": "upper left", "bbox_to_anchor": (1.17, 1.0), "borderaxespad": 0.0, "fontsize": 7,
          "framealpha": 0.95}


def query_colour(i: int) -> str:
    return QUERY_COLOURS[i % len(QUERY_COLOURS)]


LEGEND_WIDTH_IN = 3.4  # room right of the map for the latitude axis and the legend


def new_axes(title: str, size: float = 6.5, aspect: float = 1.0):
    """Axes for a map ``aspect`` times as wide as high, with room right of it for the legend."""
    fig = Figure(figsize=(_map_width(size, aspect) + LEGEND_WIDTH_IN, size), dpi=110)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.set_title(title, fontsize=10)
    ax.set_aspect("equal")
    ax.set_xlabel("x east [m]")
    ax.set_ylabel("y north [m]")
    return fig, ax


def add_latlon_axes(ax, scenario: Scenario) -> None:
    """Longitude on the top axis and latitude on the right one, through the map's centre (the
    local frame's axes are not quite meridians and parallels away from the origin)."""
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    xs = np.linspace(x0 - (x1 - x0), x1 + (x1 - x0), 64)
    ys = np.linspace(y0 - (y1 - y0), y1 + (y1 - y0), 64)
    cy, cx = 0.5 * (y0 + y1), 0.5 * (x0 + x1)
    _, lons = scenario.frame.to_geodetic(np.c_[xs, np.full_like(xs, cy)])
    lats, _ = scenario.frame.to_geodetic(np.c_[np.full_like(ys, cx), ys])
    lons, lats = np.atleast_1d(lons), np.atleast_1d(lats)
    top = ax.secondary_xaxis("top", functions=(lambda x: np.interp(x, xs, lons), lambda v: np.interp(v, lons, xs)))
    right = ax.secondary_yaxis("right", functions=(lambda y: np.interp(y, ys, lats),
                                                   lambda v: np.interp(v, lats, ys)))
    for axis, label in ((top, "longitude [deg]"), (right, "latitude [deg]")):
        axis.set_xlabel(label, fontsize=8) if axis is top else axis.set_ylabel(label, fontsize=8)
        axis.tick_params(labelsize=7)
    from matplotlib.ticker import FormatStrFormatter, MaxNLocator

    top.xaxis.set_major_locator(MaxNLocator(4))
    right.yaxis.set_major_locator(MaxNLocator(5))
    top.xaxis.set_major_formatter(FormatStrFormatter("%.4f"))
    right.yaxis.set_major_formatter(FormatStrFormatter("%.4f"))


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
    style = {"facecolors": kw.pop("color", "grey"), "edgecolors": kw.pop("edgecolors", "none"),
             "linewidths": kw.pop("linewidths", 0)}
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


def draw_world(ax, world: World, altitude: float | None = None, clearance: float | None = None,
               grown_label: str | None = None) -> list:
    """Area, free-space boundary, inflated obstacles (light) and raw obstacles (dark), and the
    obstacles flown over at ``altitude`` (pale, hatched); returns their legend entries
    (``grown_label``: what the obstacles were grown by, where that is more than the wingspan)."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    _outline(ax, world.area, color="black", lw=1.2)
    _fill(ax, world.inflated, color=GROWN_COLOUR, zorder=1)
    _fill(ax, [ob.polygon() for ob in world.obstacles], color=RAW_COLOUR, zorder=2)
    handles = [Line2D([], [], color="black", lw=1.2, label="area"),
               Patch(color=RAW_COLOUR, label="obstacles that block"),
               Patch(color=GROWN_COLOUR, label=grown_label or f"grown by the wingspan ({world.inflation:g} m)")]
    if world.overflown:
        _fill(ax, [ob.polygon() for ob in world.overflown], color=OVERFLOWN_COLOUR, zorder=1, hatch="////",
              edgecolors="#8a7a5c", linewidths=0.4)
        at = f" at {altitude:g} m" if altitude is not None else ""
        gap = f" (tops {clearance:g} m or more below)" if clearance is not None else ""
        handles.append(Patch(facecolor=OVERFLOWN_COLOUR, edgecolor="#8a7a5c", hatch="////",
                             label=f"flown over{at}{gap}"))
    _outline(ax, world.free, color="#b03030", lw=0.5, ls=":", zorder=2)
    handles.append(Line2D([], [], color="#b03030", lw=0.5, ls=":", label="free-space boundary"))
    set_map_limits(ax, world)
    return handles


def draw_queries(ax, queries: Sequence, labels: bool = True, only: Iterable[int] | None = None) -> list:
    """Starts (circles, S0..) and goals (stars, F0..) in their query's colour; returns the
    legend entries for the two markers."""
    chosen = set(range(len(queries))) if only is None else set(only)
    for i, q in enumerate(queries):
        if i not in chosen:
            continue
        c = query_colour(i)
        ax.plot(*q.start, marker="o", color=c, ms=7, mec="black", zorder=7)
        ax.plot(*q.goal, marker="*", color=c, ms=11, mec="black", zorder=7)
    if labels:
        beside = offset_points(ax, *END_LABEL_OFFSET_PT)
        for name, xy in end_labels(queries, chosen):
            ax.text(*xy, name, transform=beside, fontsize=END_LABEL_FONTSIZE, zorder=8)
    return query_handles()


END_LABEL_OFFSET_PT = (4, 4)  # a start's or goal's label, up and right of its marker
END_LABEL_FONTSIZE = 8


def end_labels(queries: Sequence, chosen: Iterable[int] | None = None) -> list[tuple[str, tuple]]:
    """(label, point) of each chosen query's start (S0, S1, ...) and goal (F0, ...)."""
    keep = set(range(len(queries))) if chosen is None else set(chosen)
    return [(name, xy) for i, q in enumerate(queries) if i in keep
            for name, xy in ((f"S{i}", q.start), (f"F{i}", q.goal))]


def query_handles() -> list:
    """The legend entries of draw_queries' markers."""
    from matplotlib.lines import Line2D

    return [Line2D([], [], marker="o", color="grey", mec="black", lw=0, ms=7, label="start Sn (query colour)"),
            Line2D([], [], marker="*", color="grey", mec="black", lw=0, ms=11, label="goal Fn")]


# Where a waypoint number may go, in points from its waypoint (its text's left or right end,
# its baseline), nearest first: below right, where a lone one goes; the other three corners;
# left and right; a row further out below and above. Rows are a box's height apart.
NUMBER_PLACES = ((3, -8, "left"), (3, 4, "left"), (-3, -8, "right"), (-3, 4, "right"),
                 (7, -2, "left"), (-7, -2, "right"), (3, -18, "left"), (-3, -18, "right"),
                 (3, 14, "left"), (-3, 14, "right"))


def draw_waypoints(ax, path: np.ndarray, seqs: Sequence[int] | None, colour: str, spacing: float,
                   taken: list | None = None) -> None:
    """The path's waypoints as dots, each numbered with its mission sequence number (points the
    mission does not fly to, such as a plane's climb-out, get none). Numbers closer than
    ``spacing`` (m) to the last one drawn are left out, so that arcs stay readable.

    ``taken``: boxes (display x0, y0, x1, y1) already labelled, such as other queries' numbers
    where paths meet. Each number goes in the first of NUMBER_PLACES round its point that
    overlaps none of them, and its box is added; where none is clear, a start's or goal's
    number goes below right all the same, and another waypoint's is left out."""
    path = np.asarray(path, float)
    ax.scatter(path[:, 0], path[:, 1], s=9, c=colour, edgecolors="black", linewidths=0.4, zorder=6)
    if seqs is None:
        return
    last = None
    places = [offset_points(ax, dx, dy) for dx, dy, _ in NUMBER_PLACES]
    box = {"boxstyle": "round,pad=0.12", "fc": "white", "ec": colour, "lw": 0.6, "alpha": 0.85}
    renderer = ax.figure.canvas.get_renderer()
    pad = 2.5  # px: the box's padding and edge round the text, and a gap
    for k, (xy, seq) in enumerate(zip(path, seqs)):
        if seq < 0:
            continue
        ends = k == 0 or k == len(path) - 1
        if last is not None and not ends and np.hypot(*(xy - last)) < spacing:
            continue
        text = ax.text(*xy, str(int(seq)), transform=places[0], fontsize=6, color="black", zorder=8, bbox=box)
        if taken is not None:
            boxes = np.asarray(taken, float).reshape(-1, 4)
            for place, (_, _, align) in zip(places, NUMBER_PLACES):
                text.set_transform(place)
                text.set_horizontalalignment(align)
                x0, y0, x1, y1 = text.get_window_extent(renderer).padded(pad).extents
                if not np.any((boxes[:, 0] < x1) & (x0 < boxes[:, 2]) & (boxes[:, 1] < y1) & (y0 < boxes[:, 3])):
                    break
            else:  # nowhere clear
                if not ends:
                    text.remove()
                    continue
                text.set_transform(places[0])
                text.set_horizontalalignment("left")
                x0, y0, x1, y1 = text.get_window_extent(renderer).padded(pad).extents
            taken.append((x0, y0, x1, y1))
        last = xy


def query_label_boxes(ax, queries: Sequence) -> list:
    """Display boxes (x0, y0, x1, y1) of the start and goal labels draw_queries puts beside each
    query's ends, for draw_waypoints to keep clear of."""
    from matplotlib.text import Text

    renderer = ax.figure.canvas.get_renderer()
    beside = offset_points(ax, *END_LABEL_OFFSET_PT)
    return [tuple(Text(*xy, name, fontsize=END_LABEL_FONTSIZE, transform=beside, figure=ax.figure)
                  .get_window_extent(renderer).extents) for name, xy in end_labels(queries)]


def offset_points(ax, dx: float, dy: float):
    """Data coordinates moved by (dx, dy) points: a label beside its point. (Text in it draws in
    two thirds of an annotation's time, which matters for a figure's many waypoint numbers.)"""
    from matplotlib.transforms import offset_copy

    return offset_copy(ax.transData, fig=ax.figure, x=dx, y=dy, units="points")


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


def map_axes(title: str, world: World, scenario: Scenario | None = None):
    """Axes for a map of the world, laid out before anything heavy is drawn: tight_layout draws
    the whole figure to measure its labels, and would draw every obstacle twice. With the
    scenario, longitude and latitude on the top and right axes."""
    xmin, ymin, xmax, ymax = world.area.bounds
    aspect = (xmax - xmin) / max(ymax - ymin, 1e-9)
    size = 6.5
    fig, ax = new_axes(title, size, aspect)
    set_map_limits(ax, world)
    if scenario is not None:
        add_latlon_axes(ax, scenario)
    width = _map_width(size, aspect) + LEGEND_WIDTH_IN
    fig.tight_layout(rect=(0.0, 0.0, 1.0 - (LEGEND_WIDTH_IN - 0.6) / width, 1.0))  # the legend goes right of it
    return fig, ax


def _map_width(size: float, aspect: float) -> float:
    """Inches for the map and its left axis: as wide as its shape needs, within reason."""
    return min(max(size * aspect, 0.6 * size), 1.8 * size) + 0.8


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
    with atomic_path(target) as tmp:
        if fmt == "png":
            _save_png(fig, tmp)
        else:
            fig.savefig(tmp, format=fmt)
    if "matplotlib.pyplot" in sys.modules:  # figures made with pyplot (the bench's) are closed there
        sys.modules["matplotlib.pyplot"].close(fig)


def _save_png(fig, target) -> None:
    fig.canvas.draw()
    png_of_canvas(fig.canvas, target)


def png_of_canvas(canvas, target) -> None:
    """A PNG of 256 colours of what the canvas holds: a map has few, and a dense roadmap then
    stays well under 300 KB (in 24-bit colour its antialiased edges take three times that).
    The fast octree picks them in a fifth of median cut's time, with no difference to see; zlib
    level 3 writes the 150-obstacle map's in 8 ms, level 6 in 19 ms for a file 7 % smaller."""
    from PIL import Image

    image = Image.frombuffer("RGBA", canvas.get_width_height(), canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
    # The canvas is opaque: quantised as it is, without a copy to RGB first (4 ms sooner), and
    # the palette's alpha dropped (it would only add a chunk saying every colour is opaque).
    indexed = image.quantize(256, method=Image.Quantize.FASTOCTREE)
    indexed.putpalette(indexed.getpalette("RGB"), "RGB")
    indexed.save(target, format="png", optimize=False, compress_level=3)


def draw_rally(ax, scenario: Scenario) -> list:
    """Rally points: white triangles, a colour no query has; returns their legend entry."""
    if not scenario.rally:
        return []
    rally = np.asarray(scenario.rally, float)
    ax.scatter(rally[:, 0], rally[:, 1], zorder=7, **RALLY_STYLE)
    return rally_handles(scenario)


def rally_handles(scenario: Scenario) -> list:
    """draw_rally's legend entry (none without rally points)."""
    from matplotlib.lines import Line2D

    if not scenario.rally:
        return []
    return [Line2D([], [], marker="^", color="white", mec="black", mew=1.2, lw=0, ms=8, label="rally points")]


def legend(ax, handles: list) -> None:
    """Every layer's entry, right of the map (it covers nothing), in as many columns as it needs."""
    ax.legend(handles=handles, ncols=legend_columns(handles), **LEGEND)


def legend_columns(handles: list) -> int:
    return 1 if len(handles) <= 28 else 2


LEGEND_GAP_PT = 6.0  # between the key and the paths' legend below it


def legend_below(ax, above, handles: list):
    """A second legend right of the map, its top LEGEND_GAP_PT under the legend ``above``
    (which must have been drawn, or be laid out by this canvas's renderer)."""
    from matplotlib.legend import Legend

    renderer = ax.figure.canvas.get_renderer()
    top = above.get_window_extent(renderer).y0 - LEGEND_GAP_PT * ax.figure.dpi / 72.0
    _, y = ax.transAxes.inverted().transform((0.0, top))
    style = dict(LEGEND, bbox_to_anchor=(LEGEND["bbox_to_anchor"][0], float(y)))
    below = Legend(ax, handles, [h.get_label() for h in handles], ncols=legend_columns(handles), **style)
    ax.add_artist(below)
    return below


def scenario_figure(scenario: Scenario, world: World, target: str | Path) -> None:
    fig, ax = map_axes(f"{scenario.name}: area, obstacles (inflated by {world.inflation:g} m) and queries", world,
                       scenario)
    handles = draw_world(ax, world, scenario.vehicle.altitude, scenario.vehicle.vertical_clearance)
    handles += draw_queries(ax, scenario.queries)
    handles += draw_rally(ax, scenario)
    legend(ax, handles)
    save(fig, target, layout=False)
