"""Geodetic -> local metres for the tests, with pyproj transformers of their own (not
mavplan.frame): an azimuthal equidistant projection on the origin, one transformer per origin."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from pyproj import CRS, Transformer


@lru_cache(maxsize=64)
def _transformer(lat: float, lon: float) -> Transformer:
    aeqd = CRS.from_proj4(f"+proj=aeqd +lat_0={lat!r} +lon_0={lon!r} +x_0=0 +y_0=0 +datum=WGS84 +units=m")
    return Transformer.from_crs(CRS.from_epsg(4326), aeqd, always_xy=True)


def independent_to_local(origin, lat, lon) -> np.ndarray:
    """(N, 2) local metres of the points (lat, lon) about ``origin`` (anything with .lat, .lon)."""
    x, y = _transformer(float(origin.lat), float(origin.lon)).transform(np.asarray(lon, float), np.asarray(lat, float))
    return np.stack([np.atleast_1d(x), np.atleast_1d(y)], axis=-1)
