"""The survey figure: the polygon, the obstacles, the covered ground, the camera-on lanes, the
turns and transits between them, and what is left uncovered; and the figure that sets a survey
beside a QGC-style one of the same polygon (docs/surveys.md)."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from mavplan.figures.map import _fill, _outline, draw_world, legend, map_axes, polylines, save

COVERED = "#b9e4b0"
UNCOVERED = "#ffcc00"
LANE = "#1b7a2e"
TURN = "#7a7a7a"
TRANSIT = "#1f5fbf"
POLYGON = "#2a2a2a"
THROUGH = "#d40000"


def _lines(ax, paths: Sequence[np.ndarray], **kw) -> None:
    paths = [np.asarray(p, float) for p in paths if len(p) > 1]
    if not paths:
        return
    starts = np.cumsum([0] + [len(p) for p in paths[:-1]])
    polylines(ax, np.vstack(paths), starts, **kw)


def survey_figure(plan, target: str | Path, title: str | None = None) -> None:
    """Lanes (camera on), turns, transits, covered and uncovered ground, with the coverage."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    scenario, world, route = plan.scenario, plan.world, plan.route
    cov = plan.coverage
    s = plan.settings
    title = title or (f"{scenario.name}: survey {plan.survey.name}, {len(route.lanes)} lanes in {len(plan.order)} cells, "
                      f"{route.length_m:.0f} m, coverage {100 * cov.fraction:.2f} %")
    fig, ax = map_axes(title, world, scenario)
    handles = draw_world(ax, world, s.altitude, scenario.vehicle.vertical_clearance)
    _fill(ax, cov.covered, color=COVERED, zorder=1.5, alpha=0.9)
    _fill(ax, cov.uncovered, color=UNCOVERED, zorder=1.6)
    _outline(ax, plan.region.polygon, color=POLYGON, lw=1.4, ls="--", zorder=2.5)
    kinds = {"lane": [], "turn": [], "turnaround": [], "transit": [], "return": []}
    for leg in route.legs:
        kinds.setdefault(leg.kind, []).append(route.path[leg.first:leg.last + 1])
    _lines(ax, kinds["turn"] + kinds["turnaround"], color=TURN, lw=0.9, zorder=4)
    _lines(ax, kinds["transit"] + kinds["return"], color=TRANSIT, lw=1.3, ls="dashed", zorder=4)
    _lines(ax, kinds["lane"], color=LANE, lw=2.2, zorder=5)
    home = plan.home
    ax.plot([home[0]], [home[1]], marker="o", color="white", mec="black", ms=7, zorder=7)
    spacing = f"{s.spacing:g} m apart, {s.heading:.0f} degrees"
    handles += [Line2D([], [], color=POLYGON, lw=1.4, ls="--", label="survey polygon"),
                Patch(color=COVERED, label=f"covered: {100 * cov.fraction:.2f} % of the free part"),
                Patch(color=UNCOVERED, label=f"not covered: {cov.uncovered_m2:.0f} m2"),
                Line2D([], [], color=LANE, lw=2.2, label=f"lanes, camera on ({spacing})"),
                Line2D([], [], color=TURN, lw=0.9, label="turns and turnarounds, camera off"),
                Line2D([], [], color=TRANSIT, lw=1.3, ls="--", label="transits (planned), camera off"),
                Line2D([], [], color="white", mec="black", marker="o", lw=0, ms=7, label="take-off")]
    legend(ax, handles)
    save(fig, target, layout=False)


def comparison_figure(plan, qgc, target: str | Path) -> None:
    """The survey beside a QGC-style one of the same polygon (transects across the polygon,
    obstacles ignored): its legs through the obstacles drawn in red."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    scenario, world = plan.scenario, plan.world
    title = (f"{scenario.name}: mavplan {100 * plan.coverage.fraction:.1f} % covered, {plan.route.length_m:.0f} m; "
             f"QGC-style {100 * qgc.coverage:.1f} %, {qgc.length_m:.0f} m, {qgc.through_m:.0f} m through obstacles")
    fig, ax = map_axes(title, world, scenario)
    handles = draw_world(ax, world, plan.settings.altitude, scenario.vehicle.vertical_clearance)
    _outline(ax, plan.region.polygon, color=POLYGON, lw=1.4, ls="--", zorder=2.5)
    route = plan.route
    _lines(ax, [route.path[leg.first:leg.last + 1] for leg in route.legs if leg.kind == "lane"], color=LANE,
           lw=2.0, zorder=5)
    _lines(ax, [route.path[leg.first:leg.last + 1] for leg in route.legs if leg.kind != "lane"], color=TRANSIT,
           lw=1.0, ls="dashed", zorder=4)
    _lines(ax, [qgc.path], color="#9955cc", lw=1.0, zorder=4.5, alpha=0.8)
    _lines(ax, qgc.through, color=THROUGH, lw=2.6, zorder=6)
    handles += [Line2D([], [], color=POLYGON, lw=1.4, ls="--", label="survey polygon"),
                Line2D([], [], color=LANE, lw=2.0, label="mavplan: lanes"),
                Line2D([], [], color=TRANSIT, lw=1.0, ls="--", label="mavplan: turns and transits"),
                Line2D([], [], color="#9955cc", lw=1.0, label="QGC-style: transects and turns"),
                Line2D([], [], color=THROUGH, lw=2.6, label="QGC-style: inside an obstacle's wingspan"),
                Patch(color="white", label=f"mavplan {100 * plan.coverage.fraction:.2f} %, QGC-style "
                                           f"{100 * qgc.coverage:.2f} % of the free part")]
    legend(ax, handles)
    save(fig, target, layout=False)


__all__ = ["survey_figure", "comparison_figure"]
