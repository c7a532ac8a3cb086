"""The one check of a polygon ring (the area, a polygon obstacle, a GeoJSON outer ring): at
least 3 distinct points, a closing point equal to the first dropped, not all on one line, a
valid polygon (no self-intersection) with an area."""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np
from shapely.geometry import Polygon
from shapely.validation import explain_validity

CLOSING_TOLERANCE_M = 1e-9  # a last point this close to the first closes the ring


def polygon_ring(points: Sequence, fld: str, fail: Callable[[str, str], None]) -> np.ndarray:
    """``points`` (local metres) as an (N, 2) ring without its closing point, or ``fail(fld,
    problem)`` (which raises) saying what is wrong with it."""
    pts = [np.asarray(p, float).reshape(2) for p in points]
    if len(pts) >= 2 and float(np.max(np.abs(pts[0] - pts[-1]))) <= CLOSING_TOLERANCE_M:
        pts = pts[:-1]  # an explicitly closed ring, as GeoJSON writes them
    if len(pts) < 3:
        fail(fld, f"a polygon needs at least 3 distinct points, got {len(pts)}")
    arr = np.asarray(pts, float)
    if np.linalg.matrix_rank(arr - arr.mean(axis=0), tol=1e-9 * max(1.0, float(np.abs(arr).max()))) < 2:
        fail(fld, "all its points lie on one line: the polygon has no area")
    poly = Polygon(arr)
    if not poly.is_valid:
        fail(fld, f"invalid polygon: {explain_validity(poly)}")
    if poly.area <= 0:
        fail(fld, "polygon has zero area")
    return arr


__all__ = ["polygon_ring"]
