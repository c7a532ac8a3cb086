"""Visibility graphs over free-space corners: the machinery behind the exact planner and the
smoother's tautening step.

A shortest collision-free path among polygons bends only at reflex corners of free space,
and only along lines tangent to the boundary there. So candidate edges are pruned with a
tangency test before the (more expensive) collision check.

For the whole map (:func:`bitangent_pairs`) the candidates are found without looking at all
corner pairs: each corner is tangent to the lines in one small range of angles (its exterior
angle, under 6 degrees on grown obstacles), so corners are binned by line angle, and two corners
can only share a tangent line if, in the bin of that line's angle, their offsets across the bin's
direction are within the bin's angular width times the map's diameter. A sort and a window
search per bin give every bitangent pair exactly once, in O(candidates), where testing all pairs
costs O(corners^2) (372,000 pairs among 28,000 corners in 0.3 s instead of 15 s).
``tangent_pairs`` does the same for node sets with other nodes too (the smoother's path
vertices); ``all_tangent_pairs`` is the plain all-pairs version, the reference the tests
compare with.
"""

from __future__ import annotations

import math

import numpy as np

from mavplan.world.free_space import World
from mavplan.world.geometry import Corners

ANGLE_BINS = 256  # line-angle bins over [0, pi): fewer bins, wider windows; 256 is near the optimum


def tangent_at(corner: np.ndarray, prev: np.ndarray, nxt: np.ndarray, other: np.ndarray,
               tol: float = 1e-9) -> np.ndarray:
    """True where the line corner->other leaves both boundary neighbours on one side.

    A path arriving at or leaving a corner along a non-tangent line could be shortened by
    cutting past the corner, so such edges never lie on a shortest path.
    """
    dx, dy = other[..., 0] - corner[..., 0], other[..., 1] - corner[..., 1]
    ax, ay = prev[..., 0] - corner[..., 0], prev[..., 1] - corner[..., 1]
    bx, by = nxt[..., 0] - corner[..., 0], nxt[..., 1] - corner[..., 1]
    s1 = (dx * ay - dy * ax) / np.sqrt(ax * ax + ay * ay)
    s2 = (dx * by - dy * bx) / np.sqrt(bx * bx + by * by)
    return s1 * s2 >= -tol * (dx * dx + dy * dy)


def visibility_edges(world: World, xy: np.ndarray, is_corner: np.ndarray, prev: np.ndarray,
                     nxt: np.ndarray, pairs: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Collision-free, tangency-respecting edges among nodes; returns (edges (E,2), lengths).

    ``is_corner`` marks nodes that are free-space corners (with boundary neighbours ``prev``
    and ``nxt``); other nodes (start, goal, path vertices) accept edges in any direction.
    ``pairs`` restricts the candidates (default: every pair).
    """
    if pairs is None:
        i, j = tangent_pairs(xy, is_corner, prev, nxt)
    else:
        i, j = pairs[:, 0], pairs[:, 1]
        ok = np.ones(len(i), bool)
        ci, cj = is_corner[i], is_corner[j]
        ok[ci] &= tangent_at(xy[i[ci]], prev[i[ci]], nxt[i[ci]], xy[j[ci]])
        ok[cj] &= tangent_at(xy[j[cj]], prev[j[cj]], nxt[j[cj]], xy[i[cj]])
        i, j = i[ok], j[ok]
    if len(i) == 0:
        return np.zeros((0, 2), np.int64), np.zeros(0)
    free = world.segments_free(xy[i], xy[j])
    i, j = i[free], j[free]
    return np.stack([i, j], axis=1), np.linalg.norm(xy[i] - xy[j], axis=1)


def all_tangent_pairs(xy: np.ndarray, is_corner: np.ndarray, prev: np.ndarray,
                       nxt: np.ndarray, block_elements: int = 2_000_000) -> tuple[np.ndarray, np.ndarray]:
    """All pairs i < j that are tangent at both ends, as dense matrix arithmetic over blocks
    of rows (cheaper than gathering index pairs, and bounded in memory for large worlds)."""
    n = len(xy)
    rows = max(1, block_elements // max(n, 1))
    out_i, out_j = [], []
    with np.errstate(invalid="ignore", divide="ignore"):  # non-corner rows are overwritten below
        for lo in range(0, n, rows):
            hi = min(n, lo + rows)
            cols = slice(lo + 1, n)  # only j > i can pass the triangle below
            # tangency at i towards j, and at j towards i
            at_i = tangent_at(xy[lo:hi, None, :], prev[lo:hi, None, :], nxt[lo:hi, None, :], xy[None, cols, :])
            at_i |= ~is_corner[lo:hi, None]
            at_j = tangent_at(xy[None, cols, :], prev[None, cols, :], nxt[None, cols, :], xy[lo:hi, None, :])
            at_j |= ~is_corner[None, cols]
            ok = at_i & at_j
            ok &= (np.arange(lo + 1, n)[None, :] > np.arange(lo, hi)[:, None])
            i, j = np.nonzero(ok)
            out_i.append(i + lo)
            out_j.append(j + lo + 1)
    if not out_i:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    return np.concatenate(out_i), np.concatenate(out_j)


def corner_nodes(corners: Corners, extra: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Stack corners and extra free points into node arrays (xy, is_corner, prev, next)."""
    extra = np.asarray(extra, float).reshape(-1, 2)
    xy = np.concatenate([corners.xy, extra])
    is_corner = np.r_[np.ones(len(corners.xy), bool), np.zeros(len(extra), bool)]
    prev = np.concatenate([corners.prev, extra])
    nxt = np.concatenate([corners.next, extra])
    return xy, is_corner, prev, nxt


def tangent_line_ranges(xy: np.ndarray, prev: np.ndarray, nxt: np.ndarray,
                        tol: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """Per corner, the line angles (mod pi) that :func:`tangent_at` accepts, as (start, width):
    the lines through the corner that do not separate its two boundary neighbours, widened
    by more than the test's tolerance (so that no accepted line falls outside)."""
    ray_p = np.arctan2(prev[:, 1] - xy[:, 1], prev[:, 0] - xy[:, 0])
    ray_n = np.arctan2(nxt[:, 1] - xy[:, 1], nxt[:, 0] - xy[:, 0])
    a, b = np.mod(ray_p, np.pi), np.mod(ray_n, np.pi)
    ccw = np.mod(b - a, np.pi)  # the arc from a to b, counter-clockwise
    mid = a + ccw / 2
    separating = np.sin(ray_p - mid) * np.sin(ray_n - mid) < 0  # is the a -> b arc the separating one?
    start = np.where(separating, b, a)
    width = np.where(separating, np.pi - ccw, ccw)
    # tangent_at's tolerance admits lines up to about tol / sin(angle between the edges) beyond
    pad = np.maximum(1e-7, 8.0 * tol / np.maximum(np.abs(np.sin(b - a)), 1e-300))
    full = width + 2 * pad >= np.pi
    return np.where(full, 0.0, start - pad), np.where(full, np.pi, width + 2 * pad)


def bitangent_pairs(corners: Corners, bins: int = ANGLE_BINS, tol: float = 1e-9) -> np.ndarray:
    """Every corner pair (i < j) whose line is tangent at both corners, as an (P, 2) array:
    the same pairs as :func:`all_tangent_pairs` on the corners, found by line-angle bins."""
    return _bitangent_pairs(corners.xy, corners.prev, corners.next, bins, tol)


def tangent_pairs(xy: np.ndarray, is_corner: np.ndarray, prev: np.ndarray, nxt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The pairs of :func:`all_tangent_pairs` (i < j), with the corner-corner ones by line-angle
    bins: the other nodes (path vertices) are few, and pair with everything."""
    corner = np.flatnonzero(is_corner)
    other = np.flatnonzero(~is_corner)
    cc = corner[_bitangent_pairs(xy[corner], prev[corner], nxt[corner])] if len(corner) > 1 \
        else np.zeros((0, 2), np.int64)
    # other -> corner: tangent at the corner end only
    o = np.repeat(other, len(corner))
    c = np.tile(corner, len(other))
    keep = tangent_at(xy[c], prev[c], nxt[c], xy[o]) if len(o) else np.zeros(0, bool)
    oc = np.stack([o[keep], c[keep]], axis=1)
    # other -> other: any direction
    i, j = np.triu_indices(len(other), 1)
    oo = np.stack([other[i], other[j]], axis=1)
    pairs = np.concatenate([cc, oc, oo]).astype(np.int64)
    return np.minimum(pairs[:, 0], pairs[:, 1]), np.maximum(pairs[:, 0], pairs[:, 1])


def _bitangent_pairs(xy: np.ndarray, prev: np.ndarray, nxt: np.ndarray, bins: int = ANGLE_BINS,
                     tol: float = 1e-9) -> np.ndarray:
    n = len(xy)
    if n < 2:
        return np.zeros((0, 2), np.int64)
    start, width = tangent_line_ranges(xy, prev, nxt, tol)
    delta = math.pi / bins
    first_bin = np.floor(start / delta).astype(np.int64)
    last_bin = np.minimum(np.floor((start + width) / delta).astype(np.int64), first_bin + bins - 1)
    # one entry per (corner, bin its range overlaps)
    count = last_bin - first_bin + 1
    corner = np.repeat(np.arange(n), count)
    entry_bin = np.mod(first_bin[corner] + np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count),
                       bins)
    psi = (entry_bin + 0.5) * delta
    offset = -xy[corner, 0] * np.sin(psi) + xy[corner, 1] * np.cos(psi)
    # Two corners on one line whose angle is in a bin differ in offset by at most
    # their distance times sin(delta / 2) across the bin's central direction.
    diameter = float(np.hypot(*(xy.max(axis=0) - xy.min(axis=0))))
    window = diameter * math.sin(delta / 2) * (1 + 1e-9) + 1e-9 * max(1.0, diameter)
    span = 2 * diameter + 4 * window + 1.0
    key = entry_bin * span + (offset + diameter + window)
    order = np.argsort(key, kind="stable")
    key, corner, entry_bin = key[order], corner[order], entry_bin[order]
    end = np.searchsorted(key, key + window, side="right")
    later = end - np.arange(len(key)) - 1
    e1 = np.repeat(np.arange(len(key)), later)
    e2 = e1 + 1 + np.arange(int(later.sum())) - np.repeat(np.cumsum(later) - later, later)
    u, v, in_bin = corner[e1], corner[e2], entry_bin[e1]
    keep = u != v
    u, v, in_bin = u[keep], v[keep], in_bin[keep]
    # Keep each pair in the one bin of its own line angle (no duplicates across bins).
    # (1-D gathers: numpy gathers rows of an (N, 2) array several times slower.)
    x, y = np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1])
    dx, dy = x[v] - x[u], y[v] - y[u]
    sign = np.where((dy < 0) | ((dy == 0) & (dx < 0)), -1.0, 1.0)
    own_bin = np.mod(np.floor(np.arctan2(dy * sign, dx * sign) / delta).astype(np.int64), bins)
    keep = own_bin == in_bin
    u, v = u[keep], v[keep]
    keep = _tangent_1d(u, v, x, y, prev, nxt, tol) & _tangent_1d(v, u, x, y, prev, nxt, tol)
    u, v = u[keep], v[keep]
    return np.stack([np.minimum(u, v), np.maximum(u, v)], axis=1)


def _tangent_1d(c: np.ndarray, o: np.ndarray, x: np.ndarray, y: np.ndarray, prev: np.ndarray, nxt: np.ndarray,
                tol: float) -> np.ndarray:
    """tangent_at(xy[c], prev[c], next[c], xy[o]) on index arrays, the same arithmetic."""
    cx, cy = x[c], y[c]
    dx, dy = x[o] - cx, y[o] - cy
    ax, ay = prev[:, 0][c] - cx, prev[:, 1][c] - cy
    bx, by = nxt[:, 0][c] - cx, nxt[:, 1][c] - cy
    s1 = (dx * ay - dy * ax) / np.sqrt(ax * ax + ay * ay)
    s2 = (dx * by - dy * bx) / np.sqrt(bx * bx + by * by)
    return s1 * s2 >= -tol * (dx * dx + dy * dy)


def boundary_pairs(corners: Corners, pairs: np.ndarray) -> np.ndarray:
    """Which pairs are consecutive vertices of one boundary ring: free-space edges, free by
    construction, so they need no collision check."""
    i, j = pairs[:, 0], pairs[:, 1]
    xy = corners.xy
    return np.all(corners.next[i] == xy[j], axis=1) | np.all(corners.prev[i] == xy[j], axis=1)


def corner_visibility_graph(world: World) -> tuple[np.ndarray, np.ndarray]:
    """The reduced visibility graph of the world's corners: bitangent pairs that are free.

    The same edges as :func:`visibility_edges` over all corners, built in about O(candidates):
    bitangent pairs by line-angle bins, boundary edges taken as they are, and the rest checked
    by the world (on large maps its sight-line grid: shapely's answers, faster)."""
    corners = world.corners
    pairs = bitangent_pairs(corners)
    on_boundary = boundary_pairs(corners, pairs)
    rest = pairs[~on_boundary]
    free = world.segments_free(corners.xy[rest[:, 0]], corners.xy[rest[:, 1]])
    edges = np.concatenate([pairs[on_boundary], rest[free]])
    return edges, np.linalg.norm(corners.xy[edges[:, 0]] - corners.xy[edges[:, 1]], axis=1)


def all_pairs_corner_visibility_graph(world: World) -> tuple[np.ndarray, np.ndarray]:
    """The same graph by testing every corner pair (O(corners^2)): the reference that
    :func:`corner_visibility_graph` is checked against, fine for a few thousand corners."""
    xy, is_corner, prev, nxt = corner_nodes(world.corners, np.zeros((0, 2)))
    i, j = all_tangent_pairs(xy, is_corner, prev, nxt)
    return visibility_edges(world, xy, is_corner, prev, nxt, np.stack([i, j], axis=1))
