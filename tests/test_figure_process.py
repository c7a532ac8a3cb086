"""Planner figures drawn in a forked process while planning: the same image as drawn here, and a
failure there is an error here, never a missing file reported as success."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import mavplan.figures.process as figure_process
from mavplan.errors import MavplanError
from mavplan.figures.process import Figures
from mavplan.world.worlds import Worlds
from mavplan.planning.queries import plan_queries
from mavplan.figures.process import planner_figure
from mavplan.scenario.files import load_scenario
from mavplan.world.free_space import World

from figure_helpers import figure_legends

MISSIONS = Path(__file__).resolve().parent.parent / "missions"
forking = pytest.mark.skipif(not figure_process._can_fork(), reason="needs fork and a second core")


@pytest.fixture(scope="module")
def city():
    scenario = load_scenario(MISSIONS / "city.yaml")
    world = World.from_scenario(scenario)
    return scenario, world, plan_queries(scenario, Worlds(scenario, world), "prm", range(len(scenario.queries)))


def _pixels(path: Path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGB"))


def _same_as_drawn_at_once(drawn: Path, scenario, world, shown) -> bool:
    """Whether a figure drawn in steps is the one drawn from ``shown`` (a FigureRun) in one go."""
    from mavplan.figures.planner import PlannerFigure

    at_once = drawn.with_name(f"{drawn.stem}-at-once.png")
    PlannerFigure(scenario, world, "prm").finish(shown, at_once)
    return np.array_equal(_pixels(drawn), _pixels(at_once))


@forking
def test_a_figure_drawn_in_the_child_is_the_one_drawn_here(city, tmp_path):
    scenario, world, run = city
    seqs = {r.query: list(range(len(r.smoothed))) for r in run.results}
    with Figures(scenario, world, ["prm"]) as figures:
        child = figures._proc
        assert child is not None and child.pid != os.getpid()
        figures.draw(run, tmp_path / "child.png", seqs)
        figures.finish()
    assert child.exitcode == 0  # told after its last figure that nothing more comes, it ended by itself
    planner_figure(scenario, world, run, tmp_path / "here.png", seqs)
    assert np.array_equal(_pixels(tmp_path / "child.png"), _pixels(tmp_path / "here.png"))


@forking
def test_what_the_child_inherits_is_left_to_it_by_the_collector_until_the_figures_are_done(city, tmp_path):
    import gc

    scenario, world, run = city
    assert gc.get_freeze_count() == 0
    with Figures(scenario, world, ["prm"]) as figures:
        assert gc.get_freeze_count() > 0  # frozen for the fork (gc.freeze)
        figures.draw(run, tmp_path / "child.png")
        figures.finish()
    assert gc.get_freeze_count() == 0  # and collected as before afterwards
    gc.freeze()  # a program that freezes objects of its own keeps them frozen
    try:
        mine = gc.get_freeze_count()
        with Figures(scenario, world, ["prm"]) as figures:
            figures.draw(run, tmp_path / "child.png")
            figures.finish()
        assert gc.get_freeze_count() > mine // 2  # not thawed (a few may have been freed meanwhile)
    finally:
        gc.unfreeze()


@forking
@pytest.mark.parametrize("paths_ahead", [False, True], ids=["roadmap-ahead", "roadmap-and-paths-ahead"])
def test_what_is_sent_ahead_gives_the_figure_drawn_here(city, tmp_path, paths_ahead):
    """plan sends the roadmap as soon as it is built and each query's result as soon as it is
    smoothed, then the run (without the roadmap) after the queries."""
    scenario, world, run = city
    seqs = {r.query: list(range(len(r.smoothed))) for r in run.results}
    with Figures(scenario, world, ["prm"]) as figures:
        figures.roadmap("prm", run.roadmap)
        for r in run.results if paths_ahead else ():
            figures.path("prm", r, seqs[r.query])
        figures.draw(run, tmp_path / "child.png", seqs)
        figures.finish()
    planner_figure(scenario, world, run, tmp_path / "here.png", seqs)
    assert np.array_equal(_pixels(tmp_path / "child.png"), _pixels(tmp_path / "here.png"))


@forking
def test_the_child_starts_before_the_world_is_known_and_is_not_waited_for_when_no_figure_is_asked():
    """plan starts it first of all (it imports matplotlib meanwhile); when the run fails before
    asking for a figure, the child is stopped at once, not left to finish its imports."""
    with Figures(enabled=True) as figures:
        child = figures._proc
        assert child is not None and child.is_alive()
    assert figures._proc is None and not child.is_alive() and child.exitcode is not None


def test_paths_drawn_before_their_roadmap_are_refused(city, tmp_path):
    from mavplan.figures.process import figure_run
    from mavplan.figures.planner import PlannerFigure

    scenario, world, run = city
    shown = figure_run(run, world)
    figure = PlannerFigure(scenario, world, "prm")
    figure.add_path(shown.results[0])
    with pytest.raises(ValueError, match="before the roadmap"):
        figure.finish(shown, tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()


def test_plan_gives_each_result_in_query_order_as_soon_as_it_is_done(city):
    import dataclasses

    town = load_scenario(MISSIONS / "town.yaml")
    queries = list(town.queries)
    queries[0] = dataclasses.replace(queries[0], alt=60.0)  # a world of its own: planned after the others
    town = dataclasses.replace(town, queries=tuple(queries))
    world = World.from_scenario(town)
    told, roadmaps = [], []
    run = plan_queries(town, Worlds(town, world), "prm", range(len(town.queries)), on_roadmap=roadmaps.append,
                       on_result=told.append)
    assert [r.query for r in told] == list(range(len(town.queries)))
    assert all(a is b for a, b in zip(told, run.results))  # the final results, not a step before them
    assert len(roadmaps) == 1


@pytest.mark.parametrize("why", ["no roadmap", "too many nodes to show"])
def test_a_key_drawn_on_a_wrong_guess_is_taken_back(city, tmp_path, monkeypatch, why):
    """The child draws the key before the roadmap comes, guessing that it has nodes to show;
    when the run proves it wrong, the image is the one drawn with the right key at once."""
    import mavplan.figures.planner as planner_module
    from mavplan.figures.planner import PlannerFigure
    from mavplan.figures.process import FigureRun, figure_run

    scenario, world, run = city
    shown = figure_run(run, world)
    if why == "no roadmap":
        shown = FigureRun(shown.results, None)
    else:
        monkeypatch.setattr(planner_module, "MAX_NODES_SHOWN", len(shown.roadmap.nodes) - 1)
    guessed = PlannerFigure(scenario, world, "prm")
    guessed.add_key(guess=True)
    labels = [t.get_text() for t in guessed.ax.get_legend().get_texts()]
    assert "roadmap nodes" in labels
    guessed.finish(shown, tmp_path / "guessed.png")
    assert "roadmap nodes" not in [t.get_text() for lg in figure_legends(guessed.ax) for t in lg.get_texts()]
    assert _same_as_drawn_at_once(tmp_path / "guessed.png", scenario, world, shown)


def test_a_key_guessed_right_stays(city, tmp_path):
    from mavplan.figures.process import figure_run
    from mavplan.figures.planner import PlannerFigure

    scenario, world, run = city
    shown = figure_run(run, world)
    guessed = PlannerFigure(scenario, world, "prm")
    guessed.add_key(guess=True)
    key = guessed.ax.get_legend()
    guessed.add_roadmap(shown.roadmap)
    guessed.finish(shown.without_roadmap(), tmp_path / "guessed.png")
    assert guessed.ax.get_legend() is key
    assert _same_as_drawn_at_once(tmp_path / "guessed.png", scenario, world, shown)


def test_a_roadmap_drawn_ahead_leaves_the_pixels_of_one_drawn_with_the_paths(city, tmp_path):
    from mavplan.figures.process import figure_run
    from mavplan.figures.planner import PlannerFigure

    scenario, world, run = city
    shown = figure_run(run, world)
    ahead = PlannerFigure(scenario, world, "prm")
    ahead.add_roadmap(shown.roadmap)
    ahead.finish(shown.without_roadmap(), tmp_path / "ahead.png")
    assert _same_as_drawn_at_once(tmp_path / "ahead.png", scenario, world, shown)


def test_a_roadmap_drawn_ahead_that_is_not_the_runs_is_refused(city, tmp_path):
    from mavplan.figures.process import FigureRoadmap, figure_run
    from mavplan.figures.planner import PlannerFigure

    scenario, world, run = city
    shown = figure_run(run, world)
    figure = PlannerFigure(scenario, world, "prm")
    figure.add_roadmap(FigureRoadmap(shown.roadmap.nodes, shown.roadmap.edges[:-1]))
    with pytest.raises(ValueError, match="not the run's"):
        figure.finish(shown.without_roadmap(), tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()


def test_plan_sends_the_roadmap_of_the_vehicles_own_altitude_once_it_is_built(city):
    scenario, world, _ = city
    sent = []
    run = plan_queries(scenario, Worlds(scenario, world), "prm", range(len(scenario.queries)),
                       on_roadmap=sent.append)
    assert len(sent) == 1
    assert np.array_equal(sent[0].nodes, run.roadmap.nodes) and np.array_equal(sent[0].edges, run.roadmap.edges)


def test_with_queries_at_other_heights_the_roadmap_sent_is_the_one_the_figure_shows():
    import dataclasses

    town = load_scenario(MISSIONS / "town.yaml")
    queries = list(town.queries)
    queries[0] = dataclasses.replace(queries[0], alt=60.0)  # over every building: a world of its own
    town = dataclasses.replace(town, queries=tuple(queries))
    world = World.from_scenario(town)
    sent = []
    run = plan_queries(town, Worlds(town, world), "prm", range(len(town.queries)), on_roadmap=sent.append)
    assert len(sent) == 1
    assert np.array_equal(sent[0].nodes, run.roadmap.nodes) and np.array_equal(sent[0].edges, run.roadmap.edges)


@forking
def test_a_query_at_its_own_height_is_labelled_so_in_the_child_too(tmp_path, monkeypatch):
    import dataclasses

    import mavplan.figures.planner as planner_module

    town = load_scenario(MISSIONS / "town.yaml")
    queries = list(town.queries)
    queries[1] = dataclasses.replace(queries[1], alt=60.0)  # over every building
    town = dataclasses.replace(town, queries=tuple(queries))
    world = World.from_scenario(town)
    run = plan_queries(town, Worlds(town, world), "prm", range(len(town.queries)))
    light = figure_process.figure_run(run, world)
    assert [r.other_height for r in light.results] == [q == 1 for q in range(len(town.queries))]
    with Figures(town, world, ["prm"]) as figures:
        figures.draw(run, tmp_path / "child.png")
        figures.finish()
    drawn = []
    real = planner_module.png_of_canvas
    monkeypatch.setattr(planner_module, "png_of_canvas",
                        lambda canvas, target: drawn.append(canvas) or real(canvas, target))
    planner_figure(town, world, run, tmp_path / "here.png")
    labels = [t.get_text() for lg in figure_legends(drawn[0].figure.axes[0]) for t in lg.get_texts()]
    assert [label for label in labels if " at 60 m:" in label] and labels[0] == "area"
    assert np.array_equal(_pixels(tmp_path / "child.png"), _pixels(tmp_path / "here.png"))


@forking
def test_a_failure_in_the_child_is_raised_here(city, tmp_path, monkeypatch):
    scenario, world, run = city

    def refuse(self, run, target, seqs=None):
        raise MavplanError(f"{target}: no room")

    monkeypatch.setattr("mavplan.figures.planner.PlannerFigure.finish", refuse)  # the child inherits it
    with Figures(scenario, world, ["prm"]) as figures:
        figures.draw(run, tmp_path / "x.png")
        with pytest.raises(MavplanError, match="x.png: no room"):
            figures.finish()
    assert not (tmp_path / "x.png").exists()


@forking
def test_a_child_that_dies_is_an_error_not_a_missing_figure(city, tmp_path, monkeypatch):
    scenario, world, run = city
    monkeypatch.setattr("mavplan.figures.planner.PlannerFigure.finish", lambda *a, **k: os._exit(3))
    with Figures(scenario, world, ["prm"]) as figures:
        figures.draw(run, tmp_path / "x.png")
        with pytest.raises(MavplanError, match="was not drawn"):
            figures.finish()


def test_on_one_core_the_figure_is_drawn_here(city, tmp_path, monkeypatch):
    scenario, world, run = city
    monkeypatch.setattr(figure_process.os, "cpu_count", lambda: 1)
    with Figures(scenario, world, ["prm"]) as figures:
        assert figures._proc is None
        figures.draw(run, tmp_path / "x.png")
        figures.finish()
    assert (tmp_path / "x.png").stat().st_size > 0


def test_no_figures_asked_for_starts_no_process(city):
    scenario, world, _ = city
    with Figures(scenario, world, []) as figures:
        assert figures._proc is None
        figures.finish()


def test_plan_with_every_planner_writes_every_figure(tmp_path):
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "mavplan", "plan", str(MISSIONS / "paper.yaml"), "--planner", "all",
                           "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    for name in ("prm", "voronoi", "visibility"):
        image = Image.open(out / f"{name}.png")
        colours = {tuple(c) for c in np.asarray(image.convert("RGB")).reshape(-1, 3)[::97].tolist()}
        assert image.size[0] > 500 and len(colours) > 5  # a map, not a blank image


@forking
def test_a_child_gone_before_the_job_is_sent_is_an_error(city, tmp_path):
    scenario, world, run = city
    with Figures(scenario, world, ["prm"]) as figures:
        figures._proc.kill()
        figures._proc.join()
        with pytest.raises(MavplanError, match="was not drawn"):
            figures.draw(run, tmp_path / "x.png")
            figures.draw(run, tmp_path / "y.png")  # a pipe may take one job before it tells
            figures.finish()
