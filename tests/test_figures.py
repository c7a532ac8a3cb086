"""Figures a person can read: small files, distinct query colours, every layer in the legend,
and the legend off the map."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from matplotlib.colors import to_rgb

from mavplan.scenario.generate import generate_scenario
from mavplan.world.worlds import Worlds
from mavplan.planning.queries import plan_queries
from mavplan.figures.map import (GROWN_COLOUR, OVERFLOWN_COLOUR, QUERY_COLOURS, RAW_COLOUR, RALLY_STYLE, map_axes,
                                 scenario_figure)
from mavplan.figures.process import planner_figure
from mavplan.scenario.files import load_scenario
from mavplan.world.free_space import World

from figure_helpers import figure_legends

MISSIONS = Path(__file__).resolve().parent.parent / "missions"
LIMIT = 300 * 1024


def _lab(colour: str) -> np.ndarray:
    """CIE L*a*b* of an sRGB colour (D65)."""
    rgb = np.asarray(to_rgb(colour), float)
    lin = np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
    xyz = np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]]) @ lin
    xyz /= np.array([0.95047, 1.0, 1.08883])
    f = np.where(xyz > 0.008856, np.cbrt(xyz), 7.787 * xyz + 16 / 116)
    return np.array([116 * f[1] - 16, 500 * (f[0] - f[1]), 200 * (f[1] - f[2])])


def test_twenty_query_colours_stay_apart_and_from_the_map_and_rally_colours():
    assert len(QUERY_COLOURS) == 20 and len(set(QUERY_COLOURS)) == 20
    labs = [_lab(c) for c in QUERY_COLOURS]
    gaps = [float(np.linalg.norm(a - b)) for a, b in itertools.combinations(labs, 2)]
    assert min(gaps) > 12  # delta E 1976: clearly different side by side
    for reserved in (RAW_COLOUR, GROWN_COLOUR, OVERFLOWN_COLOUR, RALLY_STYLE["c"]):
        assert min(float(np.linalg.norm(_lab(reserved) - lab)) for lab in labs) > 8, reserved


@pytest.mark.parametrize("name", ["city.yaml", "maze.yaml", "generated-2km"])
def test_figures_stay_small_and_the_legend_stays_off_the_map(name, tmp_path):
    if name == "generated-2km":
        scenario = generate_scenario(300, 2000.0, 5, seed=3, shapes="rectangles")
    else:
        scenario = load_scenario(MISSIONS / name)
    world = World.from_scenario(scenario)
    run = plan_queries(scenario, Worlds(scenario, world), "prm", range(len(scenario.queries)))
    target = tmp_path / "prm.png"
    planner_figure(scenario, world, run, target)
    assert 0 < target.stat().st_size < LIMIT
    scenario_figure(scenario, world, tmp_path / "map.png")
    assert 0 < (tmp_path / "map.png").stat().st_size < LIMIT


def test_the_legend_names_every_layer_and_covers_nothing(tmp_path, monkeypatch):
    import mavplan.figures.planner as planner_module

    city = load_scenario(MISSIONS / "city.yaml")
    world = World.from_scenario(city)
    run = plan_queries(city, Worlds(city, world), "prm", range(5))
    seen = {}

    def keep(canvas, target):
        seen["fig"] = canvas.figure

    monkeypatch.setattr(planner_module, "png_of_canvas", keep)
    planner_figure(city, world, run, tmp_path / "x.png", {r.query: list(range(len(r.smoothed))) for r in run.results})
    fig = seen["fig"]
    ax = fig.axes[0]
    legends = figure_legends(ax)
    assert len(legends) == 2  # the key, and the paths' below it
    labels = [t.get_text() for lg in legends for t in lg.get_texts()]
    for needed in ("area", "obstacles that block", "grown by the wingspan", "flown over", "free-space boundary",
                   "roadmap edges", "roadmap nodes", "raw path", "smoothed path", "waypoint", "start", "goal",
                   "rally points"):
        assert any(needed in label for label in labels), needed
    assert sum(label.startswith("q") for label in labels) == 5
    fig.canvas.draw()
    key, paths = (lg.get_window_extent() for lg in legends)
    map_box = ax.get_window_extent()
    for legend_box in (key, paths):
        assert legend_box.x0 > map_box.x1  # right of the map: no goal or path under it
        assert legend_box.x1 <= fig.bbox.x1 + 1  # and inside the figure
    assert paths.y1 < key.y0 and key.y0 - paths.y1 < 20  # just below the key, not over it
    assert paths.y0 >= fig.bbox.y0  # and within the figure
    # waypoints numbered, and longitude / latitude on the other two axes
    numbers = [t.get_text() for t in ax.texts if t.get_text().isdigit()]
    assert len(numbers) > 10
    labels_2 = {a.get_xlabel() for a in fig.axes} | {a.get_ylabel() for a in fig.axes} | \
        {c.get_xlabel() for c in ax.child_axes} | {c.get_ylabel() for c in ax.child_axes}
    assert "longitude [deg]" in labels_2 and "latitude [deg]" in labels_2


def test_latitude_axis_reads_the_frame():
    city = load_scenario(MISSIONS / "city.yaml")
    world = World.from_scenario(city)
    fig, ax = map_axes("t", world, city)
    right = [c for c in ax.child_axes if c.get_ylabel() == "latitude [deg]"][0]
    y = 100.0
    lat, _ = city.frame.to_geodetic(np.array([np.mean(ax.get_xlim()), y]))
    forward = right._functions[0]
    assert float(forward(np.array([y]))[0]) == pytest.approx(float(lat), abs=1e-7)


def test_the_map_rendered_first_and_the_run_drawn_on_it_is_the_whole_figure_rendered_at_once(tmp_path):
    """PlannerFigure renders the map before the planner runs, and then draws only what the run
    adds: the image must be the one a rendering of the finished figure gives."""
    from PIL import Image

    from mavplan.figures.process import figure_run
    from mavplan.figures.planner import PlannerFigure

    city = load_scenario(MISSIONS / "city.yaml")
    world = World.from_scenario(city)
    run = plan_queries(city, Worlds(city, world), "prm", range(5))
    figure = PlannerFigure(city, world, "prm")
    figure.finish(figure_run(run, world), tmp_path / "two-steps.png",
                  {r.query: list(range(len(r.smoothed))) for r in run.results})
    two_steps = np.asarray(figure.fig.canvas.buffer_rgba()).copy()
    figure.fig.canvas.draw()
    whole = np.asarray(figure.fig.canvas.buffer_rgba())
    differ = np.any(two_steps != whole, axis=2)
    assert differ.sum() == 0, f"{differ.sum()} pixels differ"
    title = figure.ax.title.get_window_extent()
    renderer = figure.fig.canvas.get_renderer()
    top_axis = [c for c in figure.ax.child_axes if c.get_xlabel() == "longitude [deg]"][0]
    assert title.y0 >= top_axis.get_tightbbox(renderer).y1 - 1  # above the longitudes, not over them
    assert Image.open(tmp_path / "two-steps.png").size == figure.fig.canvas.get_width_height()


def test_waypoint_numbers_where_paths_meet_keep_clear_of_each_other_and_of_the_end_labels(tmp_path, monkeypatch):
    """On the paper map three queries' waypoints meet at F1: their numbers go round the point,
    not on top of each other (nor on the S/F labels); only middle waypoints' may be left out."""
    import mavplan.figures.planner as planner_module

    paper = load_scenario(None)
    world = World.from_scenario(paper)
    run = plan_queries(paper, Worlds(paper, world), "prm", range(5))
    seen = {}
    monkeypatch.setattr(planner_module, "png_of_canvas", lambda canvas, target: seen.update(fig=canvas.figure))
    seqs = {r.query: list(range(3, 3 + len(r.smoothed))) for r in run.results}
    planner_figure(paper, world, run, tmp_path / "x.png", seqs)
    fig = seen["fig"]
    ax = fig.axes[0]
    renderer = fig.canvas.get_renderer()
    numbers = [t for t in ax.texts if t.get_text().isdigit()]
    ends = [t for t in ax.texts if t.get_text()[:1] in "SF" and t.get_text()[1:].isdigit()]
    assert len(ends) == 10 and len(numbers) > 20
    boxes = [t.get_bbox_patch().get_window_extent(renderer) for t in numbers]
    for (i, a), (j, b) in itertools.combinations(enumerate(boxes), 2):
        assert not a.overlaps(b), f"numbers {numbers[i].get_text()} and {numbers[j].get_text()} overlap"
    for t, box in zip(numbers, boxes):
        for label in ends:
            assert not box.overlaps(label.get_window_extent(renderer)), f"{t.get_text()} on {label.get_text()}"
    # the map does make them move: some number is not where a lone one goes (below right)
    moved = [t for t in numbers
             if t.get_horizontalalignment() != "left"
             or t.get_window_extent(renderer).y1 > ax.transData.transform(t.get_position())[1]]
    assert moved
    for r in run.results:  # every start's and goal's number is there
        for k in (0, len(r.smoothed) - 1):
            assert str(seqs[r.query][k]) in {t.get_text() for t in numbers}
