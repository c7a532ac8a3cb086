"""Stage 1: greedy line-of-sight jumps between a raw path's vertices, one batched check per
vertex kept."""

from __future__ import annotations

import numpy as np

from mavplan.world.free_space import World


def shortcut(world: World, path: np.ndarray) -> np.ndarray:
    """Greedy vertex shortcut: from each kept vertex jump to the farthest vertex it sees.

    All candidates from one vertex are checked in one batched call; tautening afterwards
    removes what greed leaves, so the optimal vertex subset is not worth its O(n^2) checks.
    """
    out = [0]
    i, n = 0, len(path)
    while i < n - 1:
        j = np.arange(i + 2, n)
        seen = world.segments_free(np.repeat(path[i][None], len(j), 0), path[j]) if len(j) else j.astype(bool)
        i = int(j[seen].max()) if seen.any() else i + 1  # raw legs are free by contract
        out.append(i)
    return path[out]


__all__ = ["shortcut"]
