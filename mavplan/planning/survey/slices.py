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
from typing import Callable

import numpy as np

import shapely
import shapely.ops

from mavplan.planning.survey.joins import length
from mavplan.planning.survey.lanes import Lanes
from mavplan.planning.smoothing.merge import merge_short_legs
from mavplan.world.free_space import World

MERGE_SPACINGS = 3.0
HULL_TOUCH_M = 0.05  # a lane end this near the hull of the obstacles it stops at is on it
HULL_OUT_M = 1e-3
DETOUR_LEG_M = 3.0  # the legs of a detour, at least (a multicopter stops at each of its corners)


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


def merge_pieces(lanes: Lanes, world: World, spacing: float, planned: bool = True,
                 most: float = MERGE_SPACINGS,
                 around: Callable[[np.ndarray, np.ndarray], np.ndarray | None] | None = None) -> Slices:
    """The slices: neighbouring pieces on a line joined where the detour between them is at
    most ``most`` spacings long (``planned``: round obstacles too, else only straight across a
    free gap). ``around(a, b)``: a planned way round where the hull's is none (a piece that
    stops in a hollow of an obstacle, such as a pond's inlet, is not on its hull)."""
    n = len(lanes)
    same = np.flatnonzero(lanes.line[1:] == lanes.line[:-1]) if n > 1 else np.zeros(0, int)
    gap = lanes.a0[same + 1] - lanes.a1[same]
    cand = same[gap <= most * spacing]
    joined: dict[int, np.ndarray] = {}
    if len(cand):
        a0, a1 = lanes.all_ends()
        ok = world.segments_free(a1[cand], a0[cand + 1])
        for i, free in zip(cand, ok):
            path = np.array([a1[i], a0[i + 1]]) if free else (hull_detour(world, a1[i], a0[i + 1]) if planned else None)
            if path is None and planned and around is not None:
                path = around(a1[i], a0[i + 1])
            if path is not None and length(path) <= most * spacing:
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


def inset_ends(lanes: Lanes, slices: Slices, inset: float) -> Lanes:
    """The lanes with each slice's two outer ends pulled ``inset`` metres in (at most a quarter of
    the piece): a lane that stops short of the edge it runs into still covers it with the round
    end of its swath, but for two small corners (at a quarter spacing, 0.011 spacing^2 an end)."""
    if inset <= 0 or not len(lanes):
        return lanes
    a0, a1 = lanes.a0.copy(), lanes.a1.copy()
    first = np.array([p[0] for p in slices.pieces], int)
    last = np.array([p[-1] for p in slices.pieces], int)
    a0[first] += np.minimum(inset, 0.25 * (lanes.a1[first] - lanes.a0[first]))
    a1[last] -= np.minimum(inset, 0.25 * (lanes.a1[last] - lanes.a0[last]))
    return Lanes(lanes.frame, lanes.spacing, lanes.offsets, lanes.line, a0, a1, lanes.extra)


def hull_detour(world: World, a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    """The way from a to b round the obstacles the straight line crosses: along the shorter side
    of the convex hull of their grown shapes (a and b lie on its edge: the ends of lane pieces
    that stop at them), or None where that way is not free (another obstacle, the boundary)."""
    if world.inflated_tree is None:
        return None
    line = shapely.linestrings(np.stack([a, b]))
    hits = world.inflated_tree.query(line, predicate="intersects")
    if not len(hits):
        return None
    # a millimetre out, so that the way round lies in free space, not on its edge
    hull = shapely.convex_hull(shapely.union_all([world.inflated[k] for k in hits])).buffer(
        HULL_OUT_M, join_style="mitre")
    ring = hull.exterior
    if ring.distance(shapely.points(a)) > HULL_TOUCH_M or ring.distance(shapely.points(b)) > HULL_TOUCH_M:
        return None
    total = ring.length
    sa, sb = ring.project(shapely.points(a)), ring.project(shapely.points(b))
    lo, hi = min(sa, sb), max(sa, sb)
    one = shapely.ops.substring(ring, lo, hi)
    other = shapely.ops.substring(ring, hi, total).coords[:] + shapely.ops.substring(ring, 0.0, lo).coords[1:]
    best = None
    for way, backwards in ((np.asarray(one.coords), sa > sb), (np.asarray(other), sa < sb)):
        path = np.vstack([a, way[::-1] if backwards else way, b])
        if best is None or length(path) < length(best):
            if world.path_free(path):
                best = path
    # the many short legs round a grown obstacle's rounded corners as a few corners just outside them
    return None if best is None else merge_short_legs(world, best, DETOUR_LEG_M)


__all__ = ["Slices", "merge_pieces", "inset_ends", "hull_detour", "MERGE_SPACINGS"]
