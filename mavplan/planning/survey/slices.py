"""Slices: the lane pieces on one line that are flown as one lane, with a short detour between
them - round a small obstacle (a pylon, a shed) or straight across a gap outside the polygon
(a notch in its edge).

Without them a pylon in the middle of a field cuts one line in two, and the boustrophedon
decomposition splits the field into four cells round it, each joined to the next by a transit;
with them the line is flown through, round the pylon, and the field stays one cell. A detour is
taken where it is at most MERGE_SPACINGS lane spacings long; a longer one (round a tree line
crossing many lanes) costs more than the cells it saves.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mavplan.planning.survey.joins import Joiner, length
from mavplan.planning.survey.lanes import Lanes

MERGE_SPACINGS = 3.0


@dataclass
class Slices:
    pieces: list[tuple[int, ...]]  # the lane pieces of each slice, in order along
    detours: dict[tuple[int, int], np.ndarray] = field(default_factory=dict)  # (i, j): i's a1 end -> j's a0 end

    def __len__(self) -> int:
        return len(self.pieces)

    def of_piece(self, n_pieces: int) -> np.ndarray:
        out = np.zeros(n_pieces, int)
        for s, pieces in enumerate(self.pieces):
            out[list(pieces)] = s
        return out


def merge_pieces(lanes: Lanes, joiner: Joiner | None, spacing: float, planned: bool = True) -> Slices:
    """The slices: neighbouring pieces on a line joined where the detour between them is short
    (``planned``: round obstacles too, else only straight across a free gap)."""
    n = len(lanes)
    same = np.flatnonzero(lanes.line[1:] == lanes.line[:-1]) if n > 1 else np.zeros(0, int)
    gap = lanes.a0[same + 1] - lanes.a1[same]
    cand = same[gap <= MERGE_SPACINGS * spacing]
    joined: dict[int, np.ndarray] = {}
    if len(cand) and joiner is not None:
        a0, a1 = lanes.all_ends()
        if planned:
            paths = joiner.paths(a1[cand], a0[cand + 1])
        else:
            ok = joiner.world.segments_free(a1[cand], a0[cand + 1])
            paths = [np.array([a1[i], a0[i + 1]]) if free else None for i, free in zip(cand, ok)]
        for i, path in zip(cand, paths):
            if path is not None and length(path) <= MERGE_SPACINGS * spacing:
                joined[int(i)] = path
    pieces: list[tuple[int, ...]] = []
    run = [0] if n else []
    for i in range(1, n):
        if i - 1 in joined:
            run.append(i)
        else:
            pieces.append(tuple(run))
            run = [i]
    if run:
        pieces.append(tuple(run))
    return Slices(pieces, {(i, i + 1): p for i, p in joined.items()})


__all__ = ["Slices", "merge_pieces", "MERGE_SPACINGS"]
