"""The survey figure: the polygon, the obstacles, the covered ground, the camera-on lanes, the
turns and transits between them, and what is left uncovered; and the figure that sets a survey
beside a QGC-style one of the same polygon (docs/surveys.md)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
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


@dataclass(frozen=True)
class SurveyDrawing:
    """What the survey figure shows, light enough to send to the figure process."""

    scenario: object
    world: object  # area, obstacles (raw, grown, flown over), free space: as draw_world reads them
    polygon: object
    covered: object
    uncovered: object
    fraction: float
    legs: tuple[tuple[str, np.ndarray], ...]  # (kind, points) in flying order
    home: np.ndarray
    altitude: float
    spacing: float
    heading: float
    title: str
    headings: tuple[float, ...] = ()  # each part's, where parts of the polygon have headings of their own


def _headings(d: SurveyDrawing) -> str:
    """The lanes' heading, or each part's ("121 and 31")."""
    if len(d.headings) < 2:
        return f"{d.heading:.0f}"
    text = [f"{h:.0f}" for h in d.headings]
    return ", ".join(text[:-1]) + " and " + text[-1]


def survey_drawing(plan) -> SurveyDrawing:
    w = plan.world
    world = SimpleNamespace(area=w.area, inflated=w.inflated, obstacles=w.obstacles, overflown=w.overflown,
                            free=w.free, inflation=w.inflation)
    route, s, cov = plan.route, plan.settings, plan.coverage
    legs = tuple((leg.kind, route.path[leg.first:leg.last + 1]) for leg in route.legs)
    title = (f"{plan.scenario.name}: survey {plan.survey.name}, {len(route.lanes)} lanes in {len(plan.order)} cells, "
             f"{route.length_m:.0f} m, coverage {100 * cov.fraction:.2f} %")
    return SurveyDrawing(plan.scenario, world, plan.region.polygon, cov.covered, cov.uncovered, cov.fraction, legs,
                         plan.home, s.altitude, s.spacing, s.heading, title,
                         tuple(p.heading for p in getattr(plan, "parts", ())))


def survey_figure(plan, target: str | Path) -> None:
    """The figure of a planned survey (mavplan.planning.survey.SurveyPlan)."""
    draw_survey(survey_drawing(plan), target)


def draw_survey(d: SurveyDrawing, target: str | Path) -> None:
    """Lanes (camera on), turns, transits, covered and uncovered ground, with the coverage."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    scenario, world = d.scenario, d.world
    fig, ax = map_axes(d.title, world, scenario)
    handles = draw_world(ax, world, d.altitude, scenario.vehicle.vertical_clearance)
    _fill(ax, d.covered, color=COVERED, zorder=1.5, alpha=0.9)
    _fill(ax, d.uncovered, color=UNCOVERED, zorder=1.6)
    _outline(ax, d.polygon, color=POLYGON, lw=1.4, ls="--", zorder=2.5)
    kinds: dict[str, list] = {}
    for kind, pts in d.legs:
        kinds.setdefault(kind, []).append(pts)
    _lines(ax, kinds.get("turn", []) + kinds.get("turnaround", []) + kinds.get("detour", []), color=TURN, lw=0.9,
           zorder=4)
    _lines(ax, kinds.get("transit", []) + kinds.get("return", []), color=TRANSIT, lw=1.3, ls="dashed", zorder=4)
    _lines(ax, kinds.get("lane", []), color=LANE, lw=2.2, zorder=5)
    ax.plot([d.home[0]], [d.home[1]], marker="o", color="white", mec="black", ms=7, zorder=7)
    handles += [Line2D([], [], color=POLYGON, lw=1.4, ls="--", label="survey polygon"),
                Patch(color=COVERED, label=f"covered: {100 * d.fraction:.2f} % of the free part"),
                Patch(color=UNCOVERED, label=f"not covered: {d.uncovered.area:.0f} m2"),
                Line2D([], [], color=LANE, lw=2.2, label=f"lanes, camera on ({d.spacing:g} m apart, {_headings(d)} "
                                                         "degrees)"),
                Line2D([], [], color=TURN, lw=0.9, label="turns, turnarounds and detours, camera off"),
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


__all__ = ["survey_figure", "survey_drawing", "draw_survey", "SurveyDrawing", "comparison_figure"]
