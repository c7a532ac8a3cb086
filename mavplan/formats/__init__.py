"""Mission files: QGroundControl .plan, Mission Planner .waypoints, GeoJSON and KML.

Writers turn a :class:`~mavplan.mission.Mission` into text (nothing touches the disk until
every requested file has been rendered, so an error never leaves some files written and
others not); readers (.plan and .waypoints) turn files from mavplan or other tools back into
a Mission, with one-line errors naming the file and the line or JSON path.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

from mavplan.errors import InputFileError

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np

    from mavplan.mission import Mission
    from mavplan.scenario import Scenario

FORMATS = ("plan", "waypoints", "geojson", "kml", "fence", "rally")
# fence and rally: QGC WPL 110 files of the fence and rally lists, which .waypoints cannot hold
SUFFIXES = {"plan": ".plan", "waypoints": ".waypoints", "geojson": ".geojson", "kml": ".kml",
            "fence": ".fence.txt", "rally": ".rally.txt"}
CIRCLE_SEGMENTS = 72


class FormatError(InputFileError):
    """A mission file that cannot be read (or a format that does not exist): exit code 2."""


def check_format(name: str) -> str:
    if name not in FORMATS:
        raise FormatError("", "format", f"unknown format {name!r} (choose from {', '.join(FORMATS)})")
    return name


def format_for_path(path: str | Path) -> str | None:
    """The format a file name's suffix implies (``.plan`` -> plan), or None."""
    name = Path(path).name.lower()
    for fmt, suf in sorted(SUFFIXES.items(), key=lambda kv: -len(kv[1])):  # ".fence.txt" before ".txt"
        if name.endswith(suf):
            return fmt
    return None


def render(fmt: str, mission: "Mission", scenario: "Scenario | None" = None,
           path_xy: np.ndarray | None = None) -> str:
    """The text of one file. The scenario and path only add map layers (GeoJSON, KML)."""
    check_format(fmt)
    if fmt == "plan":
        from mavplan.formats.qgc_plan import dumps_plan

        return dumps_plan(mission)
    if fmt == "waypoints":
        from mavplan.formats.waypoints import dumps_waypoints

        return dumps_waypoints(mission)
    if fmt in ("fence", "rally"):
        from mavplan.formats.waypoints import dumps_fence, dumps_rally

        return dumps_fence(mission) if fmt == "fence" else dumps_rally(mission)
    if fmt == "geojson":
        from mavplan.formats.geojson import dumps_geojson

        return dumps_geojson(mission, scenario, path_xy)
    from mavplan.formats.kml import dumps_kml

    return dumps_kml(mission, scenario, path_xy)


def geodesic_circle(lat: float, lon: float, radius: float, segments: int = CIRCLE_SEGMENTS) -> list[tuple[float, float]]:
    """A closed (lat, lon) ring approximating a circle on the WGS-84 ellipsoid (for map layers)."""
    import numpy as np

    from mavplan.frame import GEOD

    az = np.linspace(0.0, 360.0, segments, endpoint=False)
    lons, lats, _ = GEOD.fwd(np.full(segments, lon), np.full(segments, lat), az, np.full(segments, radius))
    ring = [(float(a), float(b)) for a, b in zip(lats, lons)]
    return ring + ring[:1]


def finite_or_none(value: float) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


__all__ = ["FORMATS", "SUFFIXES", "FormatError", "check_format", "format_for_path", "render", "geodesic_circle"]
