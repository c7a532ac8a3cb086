"""Command-line flags that several commands share, and the names they choose from.

It imports nothing but argparse, so that commands can declare their options without loading
numpy, shapely or pymavlink (see mavplan.cli: `mavplan --help` starts at once). The name tuples
repeat those of mavplan.mission.model and mavplan.formats, which the tests check they equal.
"""

from __future__ import annotations

import argparse

# as in mavplan.formats
FORMATS = ("plan", "waypoints", "geojson", "kml", "fence", "rally")
SUFFIXES = {"plan": ".plan", "waypoints": ".waypoints", "geojson": ".geojson", "kml": ".kml",
            "fence": ".fence.txt", "rally": ".rally.txt"}
# fence and rally files are written only when the mission has a fence or rally points
DEFAULT_FORMATS = ("plan", "waypoints", "geojson", "fence", "rally")
# as in mavplan.formats.survey: a survey's files (fence and rally only where there are some)
DEFAULT_SURVEY_FORMATS = ("plan", "waypoints", "geojson", "kml", "fence", "rally")
# as in mavplan.mission.model
ENDS = ("rtl", "land", "loiter", "none")
ALT_FRAME_NAMES = ("relative", "amsl", "terrain")
FENCE_MODES = ("raw", "none")
# as in mavplan.mission.fence_fit
DEFAULT_FENCE_MARGIN_M = 2.0  # ArduPilot's FENCE_MARGIN default
AUTO_FENCE_MARGIN = "auto"


def parse_formats(text: str, choices: tuple[str, ...] = FORMATS) -> tuple[str, ...]:
    """``plan,waypoints`` -> ("plan", "waypoints"), each one of ``choices``; argparse turns the
    error into a usage error."""
    names = tuple(dict.fromkeys(n.strip().lower() for n in text.split(",") if n.strip()))
    bad = [n for n in names if n not in choices]
    if bad or not names:
        raise argparse.ArgumentTypeError(f"unknown format {', '.join(bad) or repr(text)} "
                                         f"(choose from {', '.join(choices)}, comma separated)")
    return names


# `plan --formats` also takes html: one page (plan.html) with every planner's paths
PLAN_FORMATS = FORMATS + ("html",)


def parse_plan_formats(text: str) -> tuple[str, ...]:
    """As parse_formats, and html besides."""
    return parse_formats(text, PLAN_FORMATS)


def fence_margin(text: str) -> float | str:
    """An argparse type: ``auto`` or a distance in metres (checked against its range by MissionOptions)."""
    if text.strip().lower() == AUTO_FENCE_MARGIN:
        return AUTO_FENCE_MARGIN
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected metres or {AUTO_FENCE_MARGIN}, got {text!r}") from None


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
    g.add_argument("--alt-frame", choices=ALT_FRAME_NAMES, default="relative", dest="alt_frame",
                   help="altitude reference: relative to home, amsl (origin.alt + altitude) or above terrain "
                        "(ArduPilot only) (default: relative)")
    g.add_argument("--fence", choices=FENCE_MODES, default="raw",
                   help="geofence: raw, the area and the obstacles, fitted to the autopilot's item limits (every "
                        "shape contains its obstacles and keeps --fence-margin from the route; the farthest "
                        "obstacles are left out first), or none (default: raw)")
    g.add_argument("--fence-margin", type=fence_margin, default=AUTO_FENCE_MARGIN, metavar="M|auto",
                   dest="fence_margin",
                   help="distance every fence edge keeps from the path and the return leg, m; auto: the largest "
                        f"up to {DEFAULT_FENCE_MARGIN_M:g} m (ArduPilot's FENCE_MARGIN default) that the route "
                        "leaves, said on stderr when it is less (default: auto)")
    g.add_argument("--speed-item", action=argparse.BooleanOptionalAction, default=True, dest="speed_item",
                   help="add DO_CHANGE_SPEED with the query's speed after takeoff (default: yes; where legs of "
                        "a flight change speed, DO_CHANGE_SPEED is added there either way)")
    g.add_argument("--max-items", type=whole_number, default=None, metavar="N",
                   help="mission items the autopilot stores (default: 500)")
    g.add_argument("--max-fence-items", type=whole_number, default=None, metavar="N",
                   help="fence items the autopilot stores (default: 255 ArduPilot, 64 PX4; older ArduPilot boards: 84)")
    g.add_argument("--max-fence-vertices", type=whole_number, default=None, metavar="N", dest="max_fence_vertices",
                   help="vertices one fence polygon may have (default: 255 ArduPilot, 64 PX4)")
    g.add_argument("--max-rally-items", type=whole_number, default=None, metavar="N",
                   help="rally points the autopilot stores (default: 10 ArduPilot, 8 PX4)")
    if with_formats:
        g.add_argument("--formats", type=parse_plan_formats, default=DEFAULT_FORMATS, metavar="LIST",
                       help=f"files to write, comma separated from {', '.join(PLAN_FORMATS)}: mission files per "
                            "path, and html, one page (plan.html) with the map and every planner's paths and "
                            f"waypoints as layers, for any browser, offline (default: {','.join(DEFAULT_FORMATS)})")


def add_scenario_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", nargs="?", default=None,
                        help="scenario file (YAML or JSON); default: the built-in paper scenario")


def mission_options_from_args(args: argparse.Namespace):
    """The mission options (mavplan.mission.options.MissionOptions) the mission flags chose."""
    from mavplan.mission.options import MissionOptions

    return MissionOptions(
        end=getattr(args, "end", None),
        alt_frame=getattr(args, "alt_frame", "relative"),
        fence=getattr(args, "fence", "raw"),
        speed_item=getattr(args, "speed_item", True),
        max_items=getattr(args, "max_items", None),
        max_fence_items=getattr(args, "max_fence_items", None),
        max_polygon_vertices=getattr(args, "max_fence_vertices", None),
        max_rally_items=getattr(args, "max_rally_items", None),
        fence_margin=getattr(args, "fence_margin", AUTO_FENCE_MARGIN),
    )
