"""Which way round the obstacles a path goes: two paths with the same ends are in one
homotopy class when the loop they form encloses no obstacle.

Smoothing cannot move a path across an obstacle, so planners offer alternatives only from
other classes; this test tells them apart with winding numbers of one point per obstacle.
"""

from __future__ import annotations

import numpy as np


def winding_numbers(loop: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Winding number of a closed polyline (first point need not repeat) around each point."""
    loop = np.asarray(loop, float)
    a = loop[None, :, :] - points[:, None, :]
    b = np.roll(loop, -1, axis=0)[None, :, :] - points[:, None, :]
    cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    dot = a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]
    return np.rint(np.arctan2(cross, dot).sum(axis=1) / (2 * np.pi)).astype(int)


def same_class(path_a: np.ndarray, path_b: np.ndarray, obstacle_points: np.ndarray) -> bool:
    """True when path_a and path_b (same start and goal) go the same way round every obstacle."""
    if len(obstacle_points) == 0:
        return True
    loop = np.concatenate([path_a, path_b[::-1][1:-1]])
    return not np.any(winding_numbers(loop, obstacle_points))


def class_weights(n: int) -> np.ndarray:
    """A fixed random 64-bit weight per obstacle point (the same for every run): a path's
    signature is the weighted sum of its signed crossings of the obstacles' rays."""
    return np.random.default_rng(0x5EED).integers(1, 2**62, size=n, dtype=np.uint64)


def ray_crossings(a: np.ndarray, b: np.ndarray, points: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Per segment a[k] -> b[k], its H-signature: the sum over obstacle points p of
    weight[p] times the signed crossings of the ray going up from p (uint64, wrapping).

    Two paths with the same ends are in one homotopy class exactly when the loop they form
    winds round no point, i.e. crosses every ray as often up as down: when their signatures
    (sums over their segments) are equal, up to a collision of random 64-bit sums. Signatures
    add along a path, so a shortest-path tree gives every node's in one pass.
    """
    a = np.asarray(a, float).reshape(-1, 2)
    b = np.asarray(b, float).reshape(-1, 2)
    out = np.zeros(len(a), np.uint64)
    if len(points) == 0 or len(a) == 0:
        return out
    order = np.argsort(points[:, 0], kind="stable")
    px = points[order, 0]
    lo, hi = np.minimum(a[:, 0], b[:, 0]), np.maximum(a[:, 0], b[:, 0])
    # half-open x ranges [lo, hi): a vertex exactly above a point counts for one of its segments
    first, last = np.searchsorted(px, lo, side="left"), np.searchsorted(px, hi, side="left")
    count = last - first
    seg = np.repeat(np.arange(len(a)), count)
    pt = order[np.repeat(first - (np.cumsum(count) - count), count) + np.arange(int(count.sum()))]
    pa, pb, p = a[seg], b[seg], points[pt]
    t = (p[:, 0] - pa[:, 0]) / (pb[:, 0] - pa[:, 0])
    y = pa[:, 1] + t * (pb[:, 1] - pa[:, 1])
    up = y > p[:, 1]
    sign = np.where(pb[:, 0] > pa[:, 0], 1, -1)[up]
    contribution = weights[pt[up]] * sign.astype(np.int64).astype(np.uint64)  # -w wraps to 2^64 - w
    np.add.at(out, seg[up], contribution)
    return out
