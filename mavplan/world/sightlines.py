"""Exact batched "is this segment in free space?" for long segments on large maps.

shapely's ``covers`` on the whole free polygon costs 30-300 µs per segment once free space has
tens of thousands of boundary vertices, and the exact planner asks it about hundreds of
thousands of long segments. A segment lies in free space when it crosses no boundary edge and
one of its points is free, so a grid over the boundary answers most of them in numpy:

* every boundary edge is registered in each cell its (slightly grown) pieces touch. A cell with
  no edge lies wholly inside free space or wholly outside it; one point test per connected
  region of such cells tells which (``FREE`` or ``BLOCKED``); the others are ``MIXED``;
* a few points along each segment, in bisection order: one in a ``BLOCKED`` cell means blocked
  (most blocked segments end here after a handful of samples);
* the segment meets the edges of the ``MIXED`` cells it touches (a coarse grid of 8 x 8 cells
  skips open space): orientation tests with a tolerance ``tau`` say "crosses" (blocked),
  "apart", or "touches / nearly collinear" (unsure);
* a segment that crosses nothing and touches nothing is wholly free or wholly blocked: one of
  its points (a sample in a pure cell, or a shapely point test) decides. Unsure ones, a few
  dozen on a 2 km map, go to shapely ``covers``.

An edge that shares an endpoint with the segment cannot cross it; it only matters when the two
run along each other, which counts as unsure. So every answer is the one shapely's covers would
give: the grid decides only where no rounding can matter, and shapely decides the rest.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

MIXED, FREE, BLOCKED = 0, 1, 2
COARSE = 8  # fine cells per coarse cell side
CULL_ROUNDS = 6  # bisection rounds of samples: up to 63 points per segment
REGISTER_PAD = 1e-6  # grid units an edge's cells are grown by (far above rounding)
QUERY_PAD = 1e-7  # grid units a segment's cells are grown by


def _ranges(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(owner, value) for every integer in each closed range lo[i]..hi[i] (empty when hi < lo)."""
    cnt = np.maximum(hi - lo + 1, 0)
    owner = np.repeat(np.arange(len(lo)), cnt)
    value = np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt - lo, cnt)
    return owner, value


def cells_touched(p: np.ndarray, q: np.ndarray, pad: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(segment, column, row) of every unit cell whose closed square, grown by ``pad``, meets
    the segment p[k] -> q[k] (grid coordinates); a superset when in doubt, never a subset.

    Walks the columns of the segment's longer axis and takes, in each, the rows between where
    the segment enters and leaves it: no sorting of crossings needed."""
    steep = np.abs(q[:, 1] - p[:, 1]) > np.abs(q[:, 0] - p[:, 0])
    P = np.where(steep[:, None], p[:, ::-1], p)
    Q = np.where(steep[:, None], q[:, ::-1], q)
    swap = P[:, 0] > Q[:, 0]
    P, Q = np.where(swap[:, None], Q, P), np.where(swap[:, None], P, Q)
    seg, col = _ranges(np.floor(P[:, 0] - pad).astype(np.int64), np.floor(Q[:, 0] + pad).astype(np.int64))
    px, py = np.ascontiguousarray(P[:, 0])[seg], np.ascontiguousarray(P[:, 1])[seg]
    qx, qy = np.ascontiguousarray(Q[:, 0])[seg], np.ascontiguousarray(Q[:, 1])[seg]
    x0 = np.clip(col - pad, px, qx)
    x1 = np.clip(col + 1 + pad, px, qx)
    dx = qx - px
    slope = np.divide(qy - py, dx, out=np.zeros(len(seg)), where=dx > 0)
    y0 = py + (x0 - px) * slope
    y1 = py + (x1 - px) * slope
    y0, y1 = np.where(dx > 0, y0, np.minimum(py, qy)), np.where(dx > 0, y1, np.maximum(py, qy))
    k, row = _ranges(np.floor(np.minimum(y0, y1) - pad).astype(np.int64),
                     np.floor(np.maximum(y0, y1) + pad).astype(np.int64))
    s, c = seg[k], col[k]
    st = steep[s]
    return s, np.where(st, row, c), np.where(st, c, row)


def _clip_to_squares(p: np.ndarray, q: np.ndarray, lo: np.ndarray, size: float) -> tuple[np.ndarray, np.ndarray]:
    """The part of each segment p->q inside the square [lo, lo + size]^2 (Liang-Barsky); the
    squares are those the segment touches, so the part is never empty (at worst a point)."""
    d = q - p
    with np.errstate(divide="ignore", invalid="ignore"):
        ta = (lo - p) / d
        tb = (lo + size - p) / d
    t_in = np.where(d != 0, np.minimum(ta, tb), -np.inf)
    t_out = np.where(d != 0, np.maximum(ta, tb), np.inf)
    t0 = np.clip(t_in.max(axis=1), 0.0, 1.0)
    t1 = np.clip(t_out.min(axis=1), 0.0, 1.0)
    t1 = np.maximum(t1, t0)
    return p + t0[:, None] * d, p + t1[:, None] * d


class SightLines:
    """The boundary grid of one free-space polygon, answering batched segment queries."""

    def __init__(self, free, cell: float | None = None):
        self.free = free
        rings = shapely.get_rings(shapely.get_parts(free))
        coords, ring = shapely.get_coordinates(rings, return_index=True)
        same = ring[1:] == ring[:-1]
        self.c, self.d = coords[:-1][same], coords[1:][same]
        self.cx, self.cy = np.ascontiguousarray(self.c[:, 0]), np.ascontiguousarray(self.c[:, 1])
        self.dx, self.dy = np.ascontiguousarray(self.d[:, 0]), np.ascontiguousarray(self.d[:, 1])
        lo, hi = coords.min(axis=0), coords.max(axis=0)
        extent = float(max(hi - lo)) or 1.0
        if cell is None:
            # A quarter of the mean spacing of boundary edges over the map: 3 m for 28,000
            # edges on 2 km x 2 km, which measured fastest there and on 1 km and 3 km maps.
            spacing = math.sqrt(float(np.prod(np.maximum(hi - lo, 1e-9))) / max(len(self.c), 1))
            cell = min(max(0.25 * spacing, extent / 4096), extent / 32)
        self.g = float(cell)
        self.tau = max(1e-9, 1e-11 * extent)  # m: below this, contact counts as unsure
        margin = 2 * COARSE * self.g
        self.lo = lo - margin
        nx = int(math.ceil((hi[0] - self.lo[0] + margin) / (COARSE * self.g))) * COARSE
        ny = int(math.ceil((hi[1] - self.lo[1] + margin) / (COARSE * self.g))) * COARSE
        self.shape = (nx, ny)
        self._register_edges()
        self._classify_cells()

    # ------------------------------------------------------------------ build
    def _register_edges(self) -> None:
        n_edges = len(self.c)
        s, i, j = cells_touched(self._grid(self.c), self._grid(self.d), REGISTER_PAD)
        key = np.unique((i * self.shape[1] + j) * n_edges + s)
        cell, edge = key // n_edges, key % n_edges
        self.first_edge = np.searchsorted(cell, np.arange(self.shape[0] * self.shape[1] + 1))
        self.cell_edges = edge
        self.has_edges = np.zeros(self.shape[0] * self.shape[1], bool)
        self.has_edges[cell] = True

    def _classify_cells(self) -> None:
        """FREE / BLOCKED for every region of edge-free cells (one point test each), else MIXED."""
        from scipy import ndimage

        labels, count = ndimage.label(~self.has_edges.reshape(self.shape))
        flat = labels.ravel()
        comp, first = np.unique(flat, return_index=True)
        first, comp = first[comp > 0], comp[comp > 0]
        ci, cj = np.divmod(first, self.shape[1])
        inside = shapely.intersects_xy(self.free, self.lo[0] + (ci + 0.5) * self.g, self.lo[1] + (cj + 0.5) * self.g)
        state = np.full(count + 1, MIXED, np.int8)
        state[comp] = np.where(inside, FREE, BLOCKED)
        self.state = state[flat]
        coarse = self.has_edges.reshape(self.shape[0] // COARSE, COARSE, self.shape[1] // COARSE, COARSE)
        self.coarse_has_edges = coarse.any(axis=(1, 3)).ravel()
        self.coarse_shape = (self.shape[0] // COARSE, self.shape[1] // COARSE)

    def _grid(self, xy: np.ndarray) -> np.ndarray:
        return (xy - self.lo) / self.g

    # ------------------------------------------------------------------ queries
    def segments_free(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Which segments a[k] -> b[k] lie wholly in free space (boundary allowed), exactly as
        shapely's covers() says."""
        a = np.asarray(a, float).reshape(-1, 2)
        b = np.asarray(b, float).reshape(-1, 2)
        out = np.zeros(len(a), bool)
        if len(a) == 0:
            return out
        point = np.all(a == b, axis=1)
        if point.any():
            out[point] = shapely.intersects_xy(self.free, a[point, 0], a[point, 1])
        # Ends off the grid (outside the area) are left to shapely.
        room = self.g * np.array([self.shape[0] - 1, self.shape[1] - 1], float)
        on_grid = np.all((a - self.lo >= 0) & (a - self.lo <= room) & (b - self.lo >= 0) & (b - self.lo <= room), axis=1)
        off = ~point & ~on_grid
        if off.any():
            out[off] = shapely.covers(self.free, shapely.linestrings(np.stack([a[off], b[off]], axis=1)))
        idx = np.flatnonzero(~point & on_grid)
        alive, mid_state = self._cull(a[idx], b[idx])
        idx, mid_state = idx[alive], mid_state[alive]
        if len(idx):
            out[idx] = self._decide(a[idx], b[idx], mid_state)
        return out

    def _cull(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Samples in bisection order; False where one lies in a BLOCKED cell. Also returns the
        state of the midpoint's cell, which decides a segment that meets no edge."""
        alive = np.ones(len(a), bool)
        pa, pd = self._grid(a), (b - a) / self.g
        length = np.hypot(pd[:, 0], pd[:, 1])  # in cells
        ny = self.shape[1]
        mid = ((pa + 0.5 * pd).astype(np.int64) * [ny, 1]).sum(axis=1)
        mid_state = self.state[mid]
        alive &= mid_state != BLOCKED
        for r in range(1, CULL_ROUNDS):
            k = 2 ** r
            idx = np.flatnonzero(alive & (length >= 0.5 * k))  # spacing down to half a cell
            if len(idx) == 0:
                break
            t = (2 * np.arange(k) + 1) / (2 * k)
            x = (pa[idx, 0, None] + t * pd[idx, 0, None]).astype(np.int64)
            y = (pa[idx, 1, None] + t * pd[idx, 1, None]).astype(np.int64)
            alive[idx[(self.state[x * ny + y] == BLOCKED).any(axis=1)]] = False
        return alive, mid_state

    def _mixed_cells(self, pa: np.ndarray, pb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(segment, fine cell) for the cells with edges that each segment touches: the coarse
        cells first, then the fine cells of the part of the segment inside each coarse one."""
        s, ci, cj = cells_touched(pa / COARSE, pb / COARSE, QUERY_PAD)
        keep = self.coarse_has_edges[ci * self.coarse_shape[1] + cj]
        s, ci, cj = s[keep], ci[keep], cj[keep]
        corner = np.stack([ci, cj], axis=1) * float(COARSE)
        sa, sb = _clip_to_squares(pa[s], pb[s], corner - QUERY_PAD, COARSE + 2 * QUERY_PAD)
        k, fi, fj = cells_touched(sa, sb, QUERY_PAD)
        cell = fi * self.shape[1] + fj
        keep = self.has_edges[cell]
        return s[k[keep]], cell[keep]

    def _decide(self, a: np.ndarray, b: np.ndarray, mid_state: np.ndarray) -> np.ndarray:
        n = len(a)
        seg, cell = self._mixed_cells(self._grid(a), self._grid(b))
        count = self.first_edge[cell + 1] - self.first_edge[cell]
        ps = np.repeat(seg, count)
        pe = self.cell_edges[np.repeat(self.first_edge[cell] - (np.cumsum(count) - count), count)
                             + np.arange(int(count.sum()))]
        blocked, unsure, on_edge = self._contacts(a, b, ps, pe, n)
        result = ~blocked
        # Crossing nothing and touching nothing: wholly free or wholly blocked.
        decided = ~blocked & ~unsure & ~on_edge
        by_point = decided & (mid_state == MIXED)
        if by_point.any():
            m = 0.5 * (a[by_point] + b[by_point])
            result[by_point] = shapely.intersects_xy(self.free, m[:, 0], m[:, 1])
        if unsure.any():
            lines = shapely.linestrings(np.stack([a[unsure], b[unsure]], axis=1))
            result[unsure] = shapely.covers(self.free, lines)
        return result

    def _contacts(self, a: np.ndarray, b: np.ndarray, ps: np.ndarray, pe: np.ndarray,
                  n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per segment: does it properly cross an edge (blocked), touch one within tau (unsure),
        or is it a boundary edge itself?"""
        tau = self.tau
        # 1-D gathers (rows of (N, 2) arrays gather several times slower)
        ax, ay = np.ascontiguousarray(a[:, 0])[ps], np.ascontiguousarray(a[:, 1])[ps]
        bx, by = np.ascontiguousarray(b[:, 0])[ps], np.ascontiguousarray(b[:, 1])[ps]
        cx, cy, dx, dy = self.cx[pe], self.cy[pe], self.dx[pe], self.dy[pe]
        abx, aby, cdx, cdy = bx - ax, by - ay, dx - cx, dy - cy
        l_ab = np.hypot(abx, aby)
        l_cd = np.hypot(cdx, cdy)
        # signed distances: C, D from line AB; A, B from line CD
        d1 = (abx * (cy - ay) - aby * (cx - ax)) / l_ab
        d2 = (abx * (dy - ay) - aby * (dx - ax)) / l_ab
        d3 = (cdx * (ay - cy) - cdy * (ax - cx)) / l_cd
        d4 = (cdx * (by - cy) - cdy * (bx - cx)) / l_cd
        apart = (((d1 > tau) & (d2 > tau)) | ((d1 < -tau) & (d2 < -tau))
                 | ((d3 > tau) & (d4 > tau)) | ((d3 < -tau) & (d4 < -tau)))
        crosses = ((((d1 > tau) & (d2 < -tau)) | ((d1 < -tau) & (d2 > tau)))
                   & (((d3 > tau) & (d4 < -tau)) | ((d3 < -tau) & (d4 > tau))))
        # An edge sharing an endpoint with the segment meets it there; it matters only if
        # the two run along each other (its other end near the segment's line).
        c_shared = ((cx == ax) & (cy == ay)) | ((cx == bx) & (cy == by))
        d_shared = ((dx == ax) & (dy == ay)) | ((dx == bx) & (dy == by))
        shared = c_shared | d_shared
        far = np.where(c_shared, d2, d1)
        along = shared & (np.abs(far) <= tau)
        # A segment that is a boundary edge lies on the boundary of free space: free.
        is_edge = np.zeros(n, bool)
        is_edge[ps[c_shared & d_shared & ((cx != dx) | (cy != dy))]] = True
        blocked = np.zeros(n, bool)
        blocked[ps[crosses & ~shared]] = True
        unsure = np.zeros(n, bool)
        unsure[ps[(~apart & ~crosses & ~shared) | along]] = True
        return blocked & ~is_edge, unsure & ~blocked & ~is_edge, is_edge
