"""The bench's figures, checked through their matplotlib objects (not pixels): every planner named
in a query's legend with how often it found a path, legends beside the map, failed runs marked in
Figs. 22-23, integer simulation numbers, paper reference lines only for planners that ran, and
enough labelled ticks on the log axes, all without a single warning."""

from __future__ import annotations

import warnings

import matplotlib.pyplot as plt
import pytest

from mavplan.bench import ScenarioSource, run_bench, run_grid
from mavplan.bench.figures import length_figure, log_tick_values, query_figure, time_figure, write_figures
from mavplan.bench.growth import growth_figure, growth_rows

PNG = b"\x89PNG\r\n\x1a\n"
# q0's goal is inside a closed box: no planner can reach it; q1 is easy.
WALLED = """\
name: walled
origin: {lat: 0, lon: 0}
area: [[0,0],[100,0],[100,100],[0,100]]
vehicle: {wingspan: 1.0}
obstacles:
  - polygon: [[60,60],[90,60],[90,62],[60,62]]
  - polygon: [[60,88],[90,88],[90,90],[60,90]]
  - polygon: [[60,60],[62,60],[62,90],[60,90]]
  - polygon: [[88,60],[90,60],[90,90],[88,90]]
queries:
  - {start: [10, 10], goal: [75, 75]}
  - {start: [10, 10], goal: [40, 80]}
"""


@pytest.fixture(scope="module")
def walled(tmp_path_factory):
    path = tmp_path_factory.mktemp("figures") / "walled.yaml"
    path.write_text(WALLED)
    return run_bench(ScenarioSource(str(path)), ["prm", "voronoi"], runs=1, memory=False)


@pytest.fixture
def figure():
    """Collects the figures a test builds and closes them afterwards."""
    made = []

    def keep(fig):
        made.append(fig)
        fig.tight_layout()  # as mavplan.figures.map.save does
        fig.canvas.draw()  # lay out ticks and legends as they would be saved
        return fig

    yield keep
    for fig in made:
        plt.close(fig)


def legend_texts(ax) -> list[str]:
    legend = ax.get_legend()
    return [t.get_text() for t in legend.get_texts()] if legend else []


def x_marks(ax) -> list[tuple[float, float]]:
    """The points drawn with an 'x' marker and no line."""
    return [(x, y) for line in ax.get_lines() if line.get_marker() == "x" and line.get_linestyle() == "None"
            for x, y in zip(line.get_xdata(), line.get_ydata())]


def test_unsolvable_query_writes_figures_without_warnings(walled, tmp_path, capsys):
    assert not any(r.found for r in walled.records if r.query == 0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        names = write_figures(walled, tmp_path)
    assert names == ["fig22_time.png", "fig23_length.png", "query_0.png", "query_1.png"]
    for name in names:
        assert (tmp_path / name).read_bytes()[:8] == PNG
    assert capsys.readouterr().err == ""


def test_query_legend_names_every_planner_with_its_successes(walled, figure):
    texts = legend_texts(figure(query_figure(walled, 0)).axes[0])
    assert "prm: 0/1 run found a path" in texts and "voronoi: 0/1 run found a path" in texts
    assert any("no path exists" in t for t in texts)  # the optimum says so too
    texts = legend_texts(figure(query_figure(walled, 1)).axes[0])
    assert any(t.startswith("prm: 1/1 run found a path\nmedian ") for t in texts)
    assert any(t.startswith("optimum ") and t.endswith(" m") for t in texts)


def test_query_legend_is_beside_the_map(walled, figure):
    fig = figure(query_figure(walled, 1))
    ax = fig.axes[0]
    legend, frame = ax.get_legend().get_window_extent(), ax.get_window_extent()
    assert legend.x0 >= frame.x1  # right of the axes: it hides neither the map nor the start and goal
    assert legend.x1 <= fig.bbox.x1 + 1  # and still inside the figure


def visible_ticks(axis) -> list[tuple[float, str]]:
    """(position, label) of the major ticks inside the axis's view."""
    lo, hi = sorted(axis.get_view_interval())
    return [(tick.get_loc(), tick.label1.get_text()) for tick in axis.get_major_ticks()
            if lo - 1e-9 <= tick.get_loc() <= hi + 1e-9]


def test_fig22_numbers_simulations_with_integers(walled, figure):
    fig = figure(time_figure(walled))
    assert visible_ticks(fig.axes[1].xaxis) == [(1, "1"), (2, "2")]  # 2 queries x 1 run: no 0.5, 1.5, ...
    assert fig.axes[1].get_xlim() == (0.5, 2.5)


def test_fig22_marks_runs_without_a_path(walled, figure):
    fig = figure(time_figure(walled))
    failed = sorted(r.build_s for r in walled.records if not r.found)
    assert len(failed) == 2
    assert sorted(y for _x, y in x_marks(fig.axes[0])) == pytest.approx(failed)  # at the run's own time
    assert all(x < 1.5 for x, _y in x_marks(fig.axes[0]))  # simulation 1 is q0
    assert "no path" in legend_texts(fig.axes[0])


def test_fig23_marks_runs_without_a_path(walled, figure):
    fig = figure(length_figure(walled))
    for ax in fig.axes:
        marks = x_marks(ax)
        assert len(marks) == 2 and all(x < 1.5 for x, _y in marks)
        assert "no path" in legend_texts(ax)
    assert "optimum (visibility graph)" in legend_texts(fig.axes[0])  # labelled although q0 has none


def test_planners_without_any_path(tmp_path, figure):
    path = tmp_path / "boxed.yaml"
    path.write_text(WALLED.rsplit("  - {start: [10, 10], goal: [40, 80]}", 1)[0])  # q0 only
    b = run_bench(ScenarioSource(str(path)), ["prm", "voronoi"], runs=2, memory=False)
    assert not any(r.found for r in b.records)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fig22, fig23, q0 = (figure(f(b)) for f in (time_figure, length_figure, lambda b: query_figure(b, 0)))
    for ax in fig22.axes:  # every run an 'x', none a circle
        assert len(x_marks(ax)) == 4
        assert not any(line.get_marker() == "o" for line in ax.get_lines())
    assert all(len(x_marks(ax)) == 4 for ax in fig23.axes)
    assert "no run found a path" in [t.get_text() for t in fig23.axes[0].texts]
    assert {"prm: 0/2 runs found a path", "voronoi: 0/2 runs found a path"} <= set(legend_texts(q0.axes[0]))


@pytest.mark.parametrize("planners, lines", [(["prm"], {"PRM": 24.0}), (["voronoi"], {"Voronoi": 30.0}),
                                             (["visibility"], {})])
def test_paper_reference_lines_only_for_planners_that_ran(planners, lines, figure):
    b = run_bench(ScenarioSource(), planners, runs=1, memory=False)
    fig = figure(time_figure(b))
    drawn = {line.get_label(): line.get_ydata()[0] for line in fig.axes[0].get_lines()
             if line.get_label().startswith("paper:")}
    assert sorted(drawn.values()) == sorted(lines.values())
    for label in drawn:
        assert any(name in label for name in lines)
    assert ("no path" in legend_texts(fig.axes[0])) is False  # every run found its path


@pytest.mark.parametrize("lo, hi", [(0.0018, 0.015), (180, 1300), (0.19, 1.6), (0.0149, 0.0169), (5, 50),
                                    (1e-4, 1e8), (88, 410)])
def test_log_ticks_are_plentiful_but_not_crowded(lo, hi):
    ticks = [t for t in log_tick_values(lo, hi) if lo <= t <= hi]
    assert 3 <= len(ticks) <= 9, ticks
    assert all(float(f"{t:.3g}") == t for t in ticks)  # round values, short labels
    assert all(b / a >= 1.2 for a, b in zip(ticks, ticks[1:]) if a > 0) or hi / lo < 1.5  # never 90 next to 100


def test_growth_log_axes_carry_several_labels(figure):
    g = run_grid(["prm", "voronoi"], nodes=[100, 300], points=[80, 240], obstacles=[2, 6], area_m=60.0, queries=1,
                 runs=1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fig = figure(growth_figure(g, growth_rows(g)))
    for ax in fig.axes:
        xlabels, ylabels = ([label for _x, label in visible_ticks(axis) if label] for axis in (ax.xaxis, ax.yaxis))
        assert len(xlabels) >= 2 and len(ylabels) >= 3, (ax.get_xlabel(), ax.get_ylabel(), xlabels, ylabels)
        assert not any("$" in t for t in xlabels + ylabels)  # plain numbers, no 10^x mathtext
    assert fig._suptitle.get_text().startswith("growth: 60 m square, 1 query, median of 1 run")


def test_growth_without_memory_draws_no_memory_axes(figure):
    g = run_grid(["prm"], nodes=[100, 300], points=[80, 240], obstacles=[2, 6], area_m=60.0, queries=1, runs=1,
                 memory=False)
    fig = figure(growth_figure(g, growth_rows(g)))
    memory_axes = [ax for ax in fig.axes if not ax.axison]
    assert len(memory_axes) == 2
    assert all("not measured" in " ".join(t.get_text() for t in ax.texts) for ax in memory_axes)
