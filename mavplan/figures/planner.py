"""A planner's figure, the paper's Figs. 7-9 / 11-13 in one: the map, the roadmap, raw
(dashed) and smoothed paths, and the smoothed paths' waypoints numbered with their mission
sequence numbers, drawn in steps while the planner runs (mavplan.figures.process)."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from mavplan.atomic import atomic_path
from mavplan.figures.map import (LEGEND, draw_edges, draw_nodes, draw_path, draw_queries, draw_rally, draw_waypoints, draw_world, figure_format, legend_below, legend_columns, map_axes, png_of_canvas, query_colour, query_handles, query_label_boxes, rally_handles, save)
from mavplan.scenario.model import Scenario
from mavplan.world.free_space import World


MAX_NODES_SHOWN = 20000  # beyond this, a roadmap's nodes are not drawn (its edges say enough)


def roadmap_handles(nodes: int | None) -> list:
    """The key's entries for a roadmap of ``nodes`` nodes (None: no roadmap)."""
    from matplotlib.lines import Line2D

    if nodes is None:
        return []
    handles = [Line2D([], [], color="#7f9fbf", lw=0.8, label="roadmap edges")]
    if nodes <= MAX_NODES_SHOWN:
        handles.append(Line2D([], [], color="#30507f", lw=0, marker="o", ms=2, label="roadmap nodes"))
    return handles


class PlannerFigure:
    """A planner figure in steps, each drawn on the image the steps before it rendered, so that
    all but the last can be done while the planner runs: the map (axes, obstacles, their legend
    entries) before it has run, its roadmap as soon as it is built, each query's paths as soon as
    they are smoothed, and last what goes on top of every path (waypoints and their numbers,
    start and goal markers), the paths' legend and the title. The image is the one a rendering
    of the finished figure gives (tests/test_figures.py).

    Its legend is two: the key (every layer, the roadmap, the line styles and markers) and the
    paths' (each query's length) below it. They sit right of the map and cover nothing, so when
    each is drawn does not change the image. The key may be drawn before the roadmap comes, on
    the guess that it has nodes to show (``add_key(guess=True)``): a wrong guess is taken back
    by restoring what was under it, and the right key drawn."""

    def __init__(self, scenario: Scenario, world: World, name: str):
        self.scenario, self.world, self.name = scenario, world, name
        # the title's words are laid out now, its numbers (the roadmap's size) come with the run
        self.fig, self.ax = map_axes(f"{scenario.name}: {name}, 00000 nodes, 000000 edges", world, scenario)
        self.ax.title.set_alpha(0.0)  # placed by the first rendering (it measures it), drawn by the last
        self.handles = draw_world(self.ax, world, scenario.vehicle.altitude, scenario.vehicle.vertical_clearance)
        self.fig.canvas.draw()
        self._before = set(self.ax.get_children())
        self._deferred: list = []  # added, to be drawn in the last step (on top of every path)
        self._roadmap: tuple[int, int] | None = None  # (nodes, edges) of the roadmap drawn
        self._key = None  # the key legend, once drawn
        self._key_nodes: int | None = None  # the roadmap size the key was made for (None: no roadmap)
        self._under_key = None  # what the key covers, while it is a guess
        xmin, ymin, xmax, ymax = world.area.bounds
        self._spacing = 0.035 * max(xmax - xmin, ymax - ymin)  # m between waypoint numbers
        self.drawn: set[int] = set()  # queries whose paths are drawn
        self._labelled: list | None = None  # display boxes of the labels laid out so far

    @property
    def key_pending(self) -> bool:
        """Whether the key is still to be drawn (work for a moment with nothing else to do)."""
        return self._key is None

    def add_key(self, guess: bool = False) -> None:
        """The key legend: for the roadmap drawn, or (``guess``) for one with nodes to show
        before it comes; without either, it waits for ``finish``."""
        if self._key is not None or (self._roadmap is None and not guess):
            return
        if self._roadmap is None:
            self._draw_key(0, guess=True)
        else:
            self._draw_key(self._roadmap[0])

    def add_roadmap(self, roadmap) -> None:
        """Draw a roadmap (a :class:`mavplan.figures.process.FigureRoadmap`) on the rendered map as
        soon as the planner has built it, while it answers its queries: on a large map its edges
        are most of what a figure adds."""
        if self._roadmap is not None or roadmap is None or not len(roadmap.edges):
            return
        if self.drawn:
            raise ValueError("paths were drawn before the roadmap, which would cover them")
        draw_edges(self.ax, roadmap.nodes[roadmap.edges[:, 0]], roadmap.nodes[roadmap.edges[:, 1]])
        if len(roadmap.nodes) <= MAX_NODES_SHOWN:
            draw_nodes(self.ax, roadmap.nodes)
        self._draw(self._added())
        self._roadmap = (len(roadmap.nodes), len(roadmap.edges))
        self._settle_key()

    def add_path(self, result, seqs: Sequence[int] | None = None) -> None:
        """One query's raw and smoothed paths (a :class:`mavplan.figures.process.FigureResult`),
        drawn now, and its waypoints, numbered with their mission sequence numbers ``seqs``,
        laid out now and drawn last, over every path."""
        if result.query in self.drawn:
            return
        if result.found:
            colour = query_colour(result.query)
            draw_path(self.ax, result.path, color=colour, lw=1.0, ls="--", alpha=0.8)
            draw_path(self.ax, result.smoothed, color=colour, lw=2.0)
            self._draw(self._added())
            if self._labelled is None:
                self._labelled = query_label_boxes(self.ax, self.scenario.queries)
            # laid out now, clear of the numbers before them (matplotlib keeps the layout), and
            # drawn in the last step
            draw_waypoints(self.ax, result.smoothed, seqs, colour, self._spacing, self._labelled)
            self._deferred += self._added()
        self.drawn.add(result.query)

    def _settle_key(self) -> None:
        """Take back a key drawn on a guess that the roadmap (or its absence) proved wrong."""
        if self._key is None or self._under_key is None:
            return
        nodes = self._roadmap[0] if self._roadmap is not None else None
        if [h.get_label() for h in roadmap_handles(nodes)] != [h.get_label() for h in roadmap_handles(self._key_nodes)]:
            self.fig.canvas.restore_region(self._under_key)
            self._key.remove()
            self._key = None
        self._under_key = None

    def _draw_key(self, nodes: int | None, guess: bool = False) -> None:
        """Make the key for a roadmap of ``nodes`` nodes (None: none) and draw it; for a
        ``guess``, keep what it covers first, so that it can be taken back."""
        self._make_key(nodes)
        if guess:
            renderer = self.fig.canvas.get_renderer()
            self._under_key = self.fig.canvas.copy_from_bbox(self._key.get_window_extent(renderer).padded(2.0))
        self._draw([self._key])

    def _make_key(self, nodes: int | None) -> None:
        from matplotlib.lines import Line2D

        styles = [Line2D([], [], color="grey", lw=1.0, ls="--", label="raw path"),
                  Line2D([], [], color="grey", lw=2.0, label="smoothed path"),
                  Line2D([], [], color="grey", lw=0, marker="o", ms=4, mec="black",
                         label="waypoint, mission seq number")]
        key = [*self.handles, *roadmap_handles(nodes), *styles, *query_handles(), *rally_handles(self.scenario)]
        self.ax.legend(handles=key, ncols=legend_columns(key), **LEGEND)
        self._key, self._key_nodes = self.ax.get_legend(), nodes
        self._before.add(self._key)

    def _added(self) -> list:
        """The artists added to the axes since the last call, in the axes' drawing order."""
        added = [a for a in self.ax.get_children() if a not in self._before and a.get_visible()]
        self._before.update(added)
        return added

    def _draw(self, artists: list) -> None:
        """Draw ``artists`` on the image the canvas holds (what the steps so far rendered, and
        nothing else), in the order a rendering of the whole figure would: by zorder, then as
        the axes list them."""
        order = {id(a): i for i, a in enumerate(self.ax.get_children())}
        for artist in sorted(artists, key=lambda a: (a.get_zorder(), order.get(id(a), len(order)))):
            self.ax.draw_artist(artist)

    def finish(self, run, target: str | Path, waypoint_seqs: dict[int, Sequence[int]] | None = None) -> None:
        """Add what is left of ``run`` (a :class:`mavplan.figures.process.FigureRun`: what the
        figure shows of a planner run): its roadmap and the paths not drawn yet, then the
        waypoints, markers, legends and title; and write the figure to ``target``."""
        from matplotlib.lines import Line2D

        scenario, ax = self.scenario, self.ax
        roadmap, size = run.roadmap, run.roadmap_size
        if self._roadmap is not None and self._roadmap != size:
            raise ValueError(f"the roadmap drawn ahead ({self._roadmap[0]} nodes, {self._roadmap[1]} edges) is "
                             f"not the run's ({size})")
        if self._roadmap is None and roadmap is not None and len(roadmap.edges):
            self.add_roadmap(roadmap)
        self._settle_key()
        if self._key is None:  # for the roadmap drawn, or for none
            self._draw_key(self._roadmap[0] if self._roadmap is not None else None)
        for r in run.results:
            self.add_path(r, (waypoint_seqs or {}).get(r.query))
        paths = []
        for r in run.results:
            colour = query_colour(r.query)
            at = f" at {r.altitude_m:g} m" if r.other_height and r.altitude_m is not None else ""
            if r.found:
                paths.append(Line2D([], [], color=colour, lw=2.0,
                                    label=f"q{r.query}{at}: {r.smoothed_length_m:.1f} m (raw {r.length_m:.1f} m)"))
            else:  # a failed query is shown by its ends and named in the legend
                paths.append(Line2D([], [], color=colour, lw=0, marker="x", label=f"q{r.query}: no path found"))
        draw_queries(ax, scenario.queries, only=[r.query for r in run.results])
        draw_rally(ax, scenario)
        if paths:
            legend_below(ax, self._key, paths)
        stats = f", {size[0]} nodes, {size[1]} edges" if size is not None else ""
        ax.title.set_text(f"{scenario.name}: {self.name}{stats}")  # where the first rendering put it
        ax.title.set_alpha(None)
        if figure_format(target) != "png":
            save(self.fig, target, layout=False)
            return
        self._draw(self._deferred + self._added())
        self._deferred = []
        ax.draw_artist(ax.title)
        with atomic_path(target) as tmp:
            png_of_canvas(self.fig.canvas, tmp)
