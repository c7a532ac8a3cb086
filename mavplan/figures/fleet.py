"""The fleet figure: every vehicle's route in its own colour, where it holds (and for how long),
the gates where it waits for another to clear a shared stretch, and its take-off and end; or,
after a flight, every vehicle's flown track with the closest two came to each other."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from mavplan.figures.map import draw_world, legend, map_axes, query_colour, save


@dataclass
class FleetLine:
    """One vehicle on the figure: its path (local metres), the holds on it (x, y, seconds) and
    the gates it waits at (x, y)."""

    name: str
    path: np.ndarray
    holds: Sequence[tuple[float, float, float]] = ()
    gates: Sequence[tuple[float, float]] = ()
    label: str = ""
    dashed: bool = False


@dataclass
class Closest:
    distance: float
    where: tuple[tuple[float, float], tuple[float, float]]
    label: str = ""


def fleet_figure(title: str, scenario, world, lines: Sequence[FleetLine], target: str | Path,
                 closest: Closest | None = None, planned: Sequence[FleetLine] = ()) -> None:
    """Draw the fleet into ``target`` (the format its suffix names)."""
    from matplotlib.lines import Line2D

    fig, ax = map_axes(title, world, scenario)
    handles = draw_world(ax, world)
    for k, line in enumerate(planned):
        p = np.asarray(line.path, float)
        ax.plot(p[:, 0], p[:, 1], "--", color=query_colour(k), lw=0.9, alpha=0.7, zorder=3)
    for k, line in enumerate(lines):
        colour = query_colour(k)
        p = np.asarray(line.path, float)
        ax.plot(p[:, 0], p[:, 1], "--" if line.dashed else "-", color=colour, lw=2.0, alpha=0.85, zorder=4)
        ax.plot(p[:1, 0], p[:1, 1], "o", color=colour, ms=6, zorder=5)
        ax.plot(p[-1:, 0], p[-1:, 1], "s", color=colour, ms=6, zorder=5)
        handles.append(Line2D([], [], color=colour, lw=2.0, label=line.label or line.name))
        for x, y, seconds in line.holds:
            ax.plot([x], [y], marker="H", color=colour, mec="black", ms=9, zorder=6)
            ax.annotate(f"{seconds:g} s", (x, y), xytext=(5, 5), textcoords="offset points", fontsize=7, zorder=7)
        for x, y in line.gates:
            ax.plot([x], [y], marker="|", color="black", ms=9, mew=2, zorder=6)
    handles += [Line2D([], [], color="grey", lw=0, marker="o", ms=6, label="take-off"),
                Line2D([], [], color="grey", lw=0, marker="s", ms=6, label="end"),
                Line2D([], [], color="grey", lw=0, marker="H", mec="black", ms=9, label="hold (seconds)"),
                Line2D([], [], color="black", lw=0, marker="|", ms=9, mew=2, label="gate: waits for a stretch")]
    if planned:
        handles.append(Line2D([], [], color="grey", lw=0.9, ls="--", label="planned"))
    if closest is not None:
        (x0, y0), (x1, y1) = closest.where
        ax.plot([x0, x1], [y0, y1], "k-", lw=1.0, zorder=7)
        ax.plot([x0, x1], [y0, y1], "kx", ms=8, zorder=7)
        handles.append(Line2D([], [], color="black", lw=1.0, marker="x", ms=8,
                              label=closest.label or f"closest {closest.distance:.2f} m"))
    legend(ax, handles)
    save(fig, target, layout=False)


__all__ = ["FleetLine", "Closest", "fleet_figure"]
