"""A raster lower bound on the distance to the blocked set: the broad phase of segment checks."""

from __future__ import annotations

import math

import numpy as np
import shapely


class DistanceField:
    """A lower bound on the distance from any point to the blocked set, from a raster.

    Cells are marked free only if their whole square is free (centre inside free space
    eroded by half the cell diagonal), so every blocked point lies in a blocked cell; the
    Euclidean distance transform (scipy.ndimage) between cell centres, less one cell
    diagonal, then never overestimates the true distance. A segment whose midpoint bound
    exceeds its half-length lies in a free disc and is free.
    """

    def __init__(self, free, bounds: np.ndarray, cells: int = 256):
        from scipy import ndimage  # here, not at import: `mavplan check` never needs it

        lo, hi = np.asarray(bounds[:2], float), np.asarray(bounds[2:], float)
        self.h = float(max(hi - lo) / cells) or 1.0
        self.lo = lo - self.h
        shape = (np.ceil((hi - lo) / self.h).astype(int) + 3)[::-1]  # rows: y, columns: x
        ys = self.lo[1] + (np.arange(shape[0]) + 0.5) * self.h
        xs = self.lo[0] + (np.arange(shape[1]) + 0.5) * self.h
        gx, gy = np.meshgrid(xs, ys)
        inner = shapely.buffer(free, -self.h * math.sqrt(0.5), quad_segs=4)
        shapely.prepare(inner)
        cell_free = shapely.contains_xy(inner, gx.ravel(), gy.ravel()).reshape(shape)
        self.bound = np.maximum(ndimage.distance_transform_edt(cell_free) * self.h - self.h * math.sqrt(2.0), 0.0)
        self.bound[~cell_free] = 0.0
        self.shape = shape

    def lower_bound(self, xy: np.ndarray) -> np.ndarray:
        ij = np.floor((xy - self.lo) / self.h).astype(np.int64)
        col = np.clip(ij[:, 0], 0, self.shape[1] - 1)
        row = np.clip(ij[:, 1], 0, self.shape[0] - 1)
        return self.bound[row, col]

    def certainly_free(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        mid = 0.5 * (a + b)
        half = 0.5 * np.linalg.norm(b - a, axis=1)
        return self.lower_bound(mid) > half + 1e-9
