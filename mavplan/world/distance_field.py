"""A raster lower bound on the distance to the blocked set: the broad phase of segment checks."""

from __future__ import annotations

import math

import numpy as np
import shapely


BLOCK = 8  # cells a side of the blocks decided whole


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
        inner = shapely.buffer(free, -self.h * math.sqrt(0.5), quad_segs=4)
        shapely.prepare(inner)
        cell_free = self._cells_inside(inner, shape)
        self.bound = np.maximum(ndimage.distance_transform_edt(cell_free) * self.h - self.h * math.sqrt(2.0), 0.0)
        self.bound[~cell_free] = 0.0
        self.shape = shape

    def _cells_inside(self, inner, shape, block: int = BLOCK) -> np.ndarray:
        """Which cell centres lie in ``inner``: a block of cells whose square lies in it (or
        misses it) is decided whole, only the centres in the other blocks one by one (about a
        quarter of them on the maps in missions/: half the time of testing every centre)."""
        rows, cols = int(shape[0]), int(shape[1])
        br, bc = -(-rows // block), -(-cols // block)
        x0 = self.lo[0] + np.arange(bc) * (block * self.h)
        y0 = self.lo[1] + np.arange(br) * (block * self.h)
        bx, by = np.meshgrid(x0, y0)
        boxes = shapely.box(bx.ravel(), by.ravel(), bx.ravel() + block * self.h, by.ravel() + block * self.h)
        whole = shapely.contains(inner, boxes).reshape(br, bc)
        mixed = shapely.intersects(inner, boxes).reshape(br, bc) & ~whole
        out = np.repeat(np.repeat(whole, block, axis=0), block, axis=1)
        mr, mc = np.nonzero(mixed)
        k = np.arange(block)
        shape3 = (len(mr), block, block)  # each mixed block's cells: (block, row in it, column in it)
        r = np.broadcast_to(mr[:, None, None] * block + k[None, :, None], shape3).ravel()
        c = np.broadcast_to(mc[:, None, None] * block + k[None, None, :], shape3).ravel()
        out[r, c] = shapely.contains_xy(inner, self.lo[0] + (c + 0.5) * self.h, self.lo[1] + (r + 0.5) * self.h)
        return out[:rows, :cols]

    def lower_bound(self, xy: np.ndarray) -> np.ndarray:
        ij = np.floor((xy - self.lo) / self.h).astype(np.int64)
        col = np.clip(ij[:, 0], 0, self.shape[1] - 1)
        row = np.clip(ij[:, 1], 0, self.shape[0] - 1)
        return self.bound[row, col]

    def certainly_free(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        mid = 0.5 * (a + b)
        half = 0.5 * np.linalg.norm(b - a, axis=1)
        return self.lower_bound(mid) > half + 1e-9
