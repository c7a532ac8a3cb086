"""Local metres <-> WGS-84 latitude/longitude, centred on the scenario's origin.

The local frame is an azimuthal equidistant projection (pyproj ``aeqd``) centred on the
origin: x east, y north, in metres. Distances from the origin are exact and distances
between nearby points are within a few parts per million of the WGS-84 geodesic out to
tens of kilometres, which is all a mission area needs. Altitudes pass through unchanged.

numpy and pyproj load when a frame is first used (``GEOD`` and ``WGS84`` when first read):
commands that only carry a mission file's points, never project them, start without them.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache, lru_cache
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover - typing only
    import numpy as np
    from pyproj import CRS, Transformer


@cache
def _pyproj_constants() -> dict:
    from pyproj import CRS, Geod

    return {"WGS84": CRS.from_epsg(4326), "GEOD": Geod(ellps="WGS84")}


def __getattr__(name: str):
    if name in ("WGS84", "GEOD"):
        return _pyproj_constants()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@dataclass(frozen=True)
class GeoPoint:
    """A geodetic point: degrees, and metres above mean sea level."""

    lat: float
    lon: float
    alt: float = 0.0


@lru_cache(maxsize=64)
def _local_crs(lat: float, lon: float) -> CRS:
    from pyproj import CRS

    return CRS.from_proj4(f"+proj=aeqd +lat_0={lat!r} +lon_0={lon!r} +x_0=0 +y_0=0 +datum=WGS84 +units=m +no_defs")


@lru_cache(maxsize=64)
def _transformer(lat: float, lon: float, to_local: bool) -> Transformer:
    """One direction's transformer for the frame centred on (lat, lon), made once per process
    (6 ms each; a run builds frames for the same origin again and again: the scenario, the
    mission, the flight, the figures). pyproj's transformers are safe to share between threads."""
    from pyproj import Transformer

    local, wgs84 = _local_crs(lat, lon), _pyproj_constants()["WGS84"]
    return Transformer.from_crs(wgs84, local, always_xy=True) if to_local else \
        Transformer.from_crs(local, wgs84, always_xy=True)


@dataclass(frozen=True)
class LocalFrame:
    """A local east/north frame in metres whose (0, 0) is ``origin``. Each direction's
    transformer is made when first used: a scenario in local metres and the figures need only
    the way out, to latitude and longitude."""

    origin: GeoPoint

    @property
    def _to_local(self) -> Transformer:
        return _transformer(float(self.origin.lat), float(self.origin.lon), True)

    @property
    def _to_geo(self) -> Transformer:
        return _transformer(float(self.origin.lat), float(self.origin.lon), False)

    def to_local(self, lat: np.ndarray | float, lon: np.ndarray | float) -> np.ndarray:
        """Geodetic degrees -> local metres, shape (N, 2) (or (2,) for scalars)."""
        import numpy as np

        x, y = self._to_local.transform(np.asarray(lon, float), np.asarray(lat, float))
        return np.stack([np.asarray(x, float), np.asarray(y, float)], axis=-1)

    def to_geodetic(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Local metres (N, 2) -> (lat, lon) arrays in degrees."""
        import numpy as np

        xy = np.asarray(xy, float)
        lon, lat = self._to_geo.transform(xy[..., 0], xy[..., 1])
        return np.asarray(lat, float), np.asarray(lon, float)


def geodesic_distance(lat1, lon1, lat2, lon2) -> np.ndarray:
    """WGS-84 geodesic distance in metres (pyproj.Geod), vectorised."""
    import numpy as np

    _, _, dist = _pyproj_constants()["GEOD"].inv(np.asarray(lon1, float), np.asarray(lat1, float),
                          np.asarray(lon2, float), np.asarray(lat2, float))
    return np.asarray(dist, float)
