"""What every mission file format shares: the format names and suffixes, the error a file
that cannot be read raises, and the geodesic circles of the map layers."""

from __future__ import annotations

from pathlib import Path

from mavplan.errors import InputFileError

FORMATS = ("plan", "waypoints", "geojson", "kml", "fence", "rally")
# fence and rally: QGC WPL 110 files of the fence and rally lists, which .waypoints cannot hold
SUFFIXES = {"plan": ".plan", "waypoints": ".waypoints", "geojson": ".geojson", "kml": ".kml",
            "fence": ".fence.txt", "rally": ".rally.txt"}
# fence and rally files are written only when the mission has a fence or rally points
DEFAULT_FORMATS = ("plan", "waypoints", "geojson", "fence", "rally")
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


def geodesic_circle(lat: float, lon: float, radius: float, segments: int = CIRCLE_SEGMENTS) -> list[tuple[float, float]]:
    """A closed (lat, lon) ring approximating a circle on the WGS-84 ellipsoid (for map layers)."""
    import numpy as np

    from mavplan.frame import GEOD

    az = np.linspace(0.0, 360.0, segments, endpoint=False)
    lons, lats, _ = GEOD.fwd(np.full(segments, lon), np.full(segments, lat), az, np.full(segments, radius))
    ring = [(float(a), float(b)) for a, b in zip(lats, lons)]
    return ring + ring[:1]


__all__ = ["FORMATS", "SUFFIXES", "DEFAULT_FORMATS", "FormatError", "check_format", "format_for_path", "geodesic_circle"]
