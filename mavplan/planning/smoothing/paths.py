"""What the smoothing stages share: the clearance tolerance, the tightest arc, and a path
without repeated points."""

from __future__ import annotations

import numpy as np

CLEARANCE_TOL = 1e-6  # m
MIN_ARC_RADIUS = 0.5  # m: below this a corner is left sharp rather than rounded ever tighter


def dedupe(path: np.ndarray) -> np.ndarray:
    """Drop consecutive repeated points."""
    if len(path) < 2:
        return path
    keep = np.r_[True, np.any(np.abs(np.diff(path, axis=0)) > 1e-12, axis=1)]
    return path[keep]


__all__ = ["CLEARANCE_TOL", "MIN_ARC_RADIUS", "dedupe"]
