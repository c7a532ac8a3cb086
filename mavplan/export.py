"""From a smoothed path to mission files: the glue `mavplan plan` and `mavplan export` share.

Every requested file is built and rendered in memory first and only then written, each
atomically: a limit that is exceeded or a path that cannot be converted leaves no file
behind, not even the ones that came before it.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Sequence

import numpy as np

from mavplan.atomic import write_text
from mavplan.fence import DEFAULT_MARGIN_M
from mavplan.formats import FORMATS, SUFFIXES, render
from mavplan.mission import ALT_FRAMES, ENDS, FENCE_MODES, MissionOptions, build_mission
from mavplan.scenario import Scenario
from mavplan.world import World

# fence and rally files are written only when the mission has a fence or rally points
DEFAULT_FORMATS = ("plan", "waypoints", "geojson", "fence", "rally")


def parse_formats(text: str) -> tuple[str, ...]:
    """``plan,waypoints`` -> ("plan", "waypoints"); argparse turns the ValueError into a usage error."""
    names = tuple(dict.fromkeys(n.strip().lower() for n in text.split(",") if n.strip()))
    bad = [n for n in names if n not in FORMATS]
    if bad or not names:
        raise argparse.ArgumentTypeError(f"unknown format {', '.join(bad) or repr(text)} "
                                         f"(choose from {', '.join(FORMATS)}, comma separated)")
    return names


def whole_number(text: str) -> int:
    """An argparse type: an integer >= 0 (item limits; seeds, as numpy takes no negative ones)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid int value: {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 0, got {value}")
    return value


def add_mission_arguments(parser: argparse.ArgumentParser, *, with_formats: bool = True) -> None:
    """The flags that shape a mission (and, for `plan`, which files to write)."""
    g = parser.add_argument_group("mission")
    g.add_argument("--end", choices=ENDS, default=None,
                   help="after the last waypoint: rtl (return to launch; when the straight line home "
                        "is blocked, a multicopter first flies the path back), land there (a plane: a landing "
                        "sequence down the end of the path), loiter there (circle it), or none; a query's own "
                        "end in the scenario wins (default: the scenario's mission.end, else rtl for a "
                        "multicopter, loiter for a plane, land for a VTOL)")
    g.add_argument("--alt-frame", choices=tuple(ALT_FRAMES), default="relative", dest="alt_frame",
                   help="altitude reference: relative to home, amsl (origin.alt + altitude) or above terrain "
                        "(ArduPilot only) (default: relative)")
    g.add_argument("--fence", choices=FENCE_MODES, default="raw",
                   help="geofence: raw, the area and the obstacles, fitted to the autopilot's item limits (every "
                        "shape contains its obstacles and keeps --fence-margin from the route; the farthest "
                        "obstacles are left out first), or none (default: raw)")
    g.add_argument("--fence-margin", type=float, default=DEFAULT_MARGIN_M, metavar="M", dest="fence_margin",
                   help="distance every fence edge keeps from the path and the return leg, m (default: "
                        f"{DEFAULT_MARGIN_M:g}, ArduPilot's FENCE_MARGIN default)")
    g.add_argument("--speed-item", action=argparse.BooleanOptionalAction, default=True, dest="speed_item",
                   help="add DO_CHANGE_SPEED with the vehicle's speed after takeoff (default: yes)")
    g.add_argument("--max-items", type=whole_number, default=None, metavar="N",
                   help="mission items the autopilot stores (default: 500)")
    g.add_argument("--max-fence-items", type=whole_number, default=None, metavar="N",
                   help="fence items the autopilot stores (default: 255 ArduPilot, 64 PX4; older ArduPilot boards: 84)")
    g.add_argument("--max-fence-vertices", type=whole_number, default=None, metavar="N", dest="max_fence_vertices",
                   help="vertices one fence polygon may have (default: 255 ArduPilot, 64 PX4)")
    g.add_argument("--max-rally-items", type=whole_number, default=None, metavar="N",
                   help="rally points the autopilot stores (default: 10 ArduPilot, 8 PX4)")
    if with_formats:
        g.add_argument("--formats", type=parse_formats, default=DEFAULT_FORMATS, metavar="LIST",
                       help=f"mission files to write, comma separated from {', '.join(FORMATS)} "
                            f"(default: {','.join(DEFAULT_FORMATS)})")


def mission_options_from_args(args: argparse.Namespace) -> MissionOptions:
    return MissionOptions(
        end=getattr(args, "end", None),
        alt_frame=getattr(args, "alt_frame", "relative"),
        fence=getattr(args, "fence", "raw"),
        speed_item=getattr(args, "speed_item", True),
        max_items=getattr(args, "max_items", None),
        max_fence_items=getattr(args, "max_fence_items", None),
        max_polygon_vertices=getattr(args, "max_fence_vertices", None),
        max_rally_items=getattr(args, "max_rally_items", None),
        fence_margin=getattr(args, "fence_margin", DEFAULT_MARGIN_M),
    )


def render_mission_files(scenario: Scenario, world: World | None, smoothed_xy: np.ndarray,
                         formats: Sequence[str] | None, options: MissionOptions | None,
                         query: int | None = None) -> dict[str, str]:
    """Format name -> file text, for every requested format (nothing is written).

    ``formats`` None means the default set, ``options`` None the default mission options;
    ``query`` gives the mission its settings (altitude, speed, end: mavplan.legs).
    """
    mission = build_mission(scenario, smoothed_xy, options or MissionOptions(), world=world, query=query)
    chosen = dict.fromkeys(DEFAULT_FORMATS if formats is None else formats)
    empty = {"fence": not mission.fence, "rally": not mission.rally}
    return {fmt: render(fmt, mission, scenario, np.asarray(smoothed_xy, float)) for fmt in chosen
            if not empty.get(fmt, False)}


def write_mission_files(scenario: Scenario, world: World | None, smoothed_xy: np.ndarray, stem: Path,
                        formats: Sequence[str] | None, options: MissionOptions | None,
                        query: int | None = None) -> list[Path]:
    """Write stem.plan / .waypoints / .geojson / .kml / .fence.txt / .rally.txt (those in
    ``formats``; fence and rally files only when there is a fence or are rally points); returns
    the paths."""
    texts = render_mission_files(scenario, world, smoothed_xy, formats, options, query)
    stem = Path(stem)
    written = []
    for fmt, text in texts.items():
        target = stem.with_name(stem.name + SUFFIXES[fmt])
        write_text(target, text)
        written.append(target)
    return written


__all__ = ["add_mission_arguments", "mission_options_from_args", "parse_formats", "render_mission_files",
           "write_mission_files", "DEFAULT_FORMATS"]
