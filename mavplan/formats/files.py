"""From a smoothed path to mission files, as `mavplan plan` and `mavplan export` write them.

Every requested file is built and rendered in memory first and only then written, each
atomically: a limit that is exceeded or a path that cannot be converted leaves no file
behind, not even the ones that came before it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from mavplan.atomic import write_text
from mavplan.formats.base import DEFAULT_FORMATS, SUFFIXES
from mavplan.formats.render import render
from mavplan.mission.builder import build_mission
from mavplan.mission.model import Mission
from mavplan.mission.options import MissionOptions
from mavplan.scenario.model import Scenario
from mavplan.world.free_space import World


def render_mission_files(scenario: Scenario, world: World | None, smoothed_xy: np.ndarray,
                         formats: Sequence[str] | None, options: MissionOptions | None,
                         query: int | None = None) -> dict[str, str]:
    """Format name -> file text, for every requested format (nothing is written).

    ``formats`` None means the default set, ``options`` None the default mission options;
    ``query`` gives the mission its settings (altitude, speed, end: mavplan.scenario.legs).
    """
    mission = build_mission(scenario, smoothed_xy, options or MissionOptions(), world=world, query=query)
    return render_built(mission, scenario, smoothed_xy, formats)


def render_built(mission: Mission, scenario: Scenario, path_xy: np.ndarray,
                 formats: Sequence[str] | None) -> dict[str, str]:
    """Format name -> file text of a mission already built (a fleet member's, with its holds)."""
    chosen = dict.fromkeys(DEFAULT_FORMATS if formats is None else formats)
    empty = {"fence": not mission.fence, "rally": not mission.rally}
    return {fmt: render(fmt, mission, scenario, np.asarray(path_xy, float)) for fmt in chosen
            if not empty.get(fmt, False)}


def write_mission_files(scenario: Scenario, world: World | None, smoothed_xy: np.ndarray, stem: Path,
                        formats: Sequence[str] | None, options: MissionOptions | None,
                        query: int | None = None) -> list[Path]:
    """Write stem.plan / .waypoints / .geojson / .kml / .fence.txt / .rally.txt (those in
    ``formats``; fence and rally files only when there is a fence or are rally points); returns
    the paths."""
    return write_texts(render_mission_files(scenario, world, smoothed_xy, formats, options, query), stem)


def write_texts(texts: dict[str, str], stem: Path) -> list[Path]:
    """Each format's text written to ``stem`` + its suffix; returns the paths."""
    stem = Path(stem)
    written = []
    for fmt, text in texts.items():
        target = stem.with_name(stem.name + SUFFIXES[fmt])
        write_text(target, text)
        written.append(target)
    return written


__all__ = ["render_mission_files", "write_mission_files", "render_built", "write_texts"]
