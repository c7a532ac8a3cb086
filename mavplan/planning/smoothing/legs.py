"""Stage 5: no leg longer than a maximum, by points spaced evenly along it."""

from __future__ import annotations

import math

import numpy as np


def split_legs(path: np.ndarray, max_leg: float) -> np.ndarray:
    """Insert evenly spaced points so that no leg is longer than ``max_leg``."""
    out = [path[0]]
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, int(math.ceil(np.linalg.norm(b - a) / max_leg - 1e-9)))
        t = np.arange(1, n)[:, None] / n
        out.extend(a + t * (b - a))
        out.append(b)  # exactly: a + (b - a) need not equal b in floating point
    return np.asarray(out)


__all__ = ["split_legs"]
