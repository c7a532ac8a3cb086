"""How each cell is flown: its lanes back and forth, each lane with its turnaround (flown straight
beyond both ends with the camera off, so that a plane is level and on the lane's line when the
camera comes on), in one of four tours: lanes first to last or last to first, from either end.

A multicopter takes the lanes in order. A plane cannot turn between lanes closer than twice its
turn radius, so it takes them in pairs ``step`` lanes apart, every jump at least ``step - 1``
lanes (lane_sequence); the turns are rounded to its radius afterwards.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
import shapely

from mavplan.planning.survey.cells import Cell
from mavplan.planning.survey.lanes import Lanes
from mavplan.planning.survey.order import Tours
from mavplan.planning.survey.slices import Slices


@dataclass(frozen=True)
class SlicePass:
    """One slice as a tour flies it: its pieces (lane, entry, exit) with the camera on, the
    detours between them, and the points flown before and after it with the camera off (its
    turnaround; the ends themselves where there is none)."""

    pieces: tuple[tuple[int, np.ndarray, np.ndarray], ...]
    detours: tuple[np.ndarray, ...]  # between pieces k and k + 1, in flying order
    before: np.ndarray
    after: np.ndarray

    @property
    def entry(self) -> np.ndarray:
        return self.pieces[0][1]

    @property
    def exit(self) -> np.ndarray:
        return self.pieces[-1][2]

    def points(self) -> list[np.ndarray]:
        out = [self.before] if np.hypot(*(self.before - self.entry)) > 1e-9 else []
        for k, (_, entry, exit_) in enumerate(self.pieces):
            out += [entry, exit_]
            if k < len(self.detours):
                out += list(self.detours[k][1:-1])
        if np.hypot(*(self.after - self.exit)) > 1e-9:
            out.append(self.after)
        return out


def lane_sequence(n: int, step: int) -> list[int]:
    """Lane order in a cell of ``n`` lanes: 0, 1, 2, ... for ``step`` 1; else in blocks of
    2 x ``step`` lanes, taken in pairs ``step`` apart - 0, k, 1, k + 1, ..., k - 1, 2k - 1, then the
    next block the other way round (3k, 2k, 3k + 1, 2k + 1, ...) - so that no two lanes flown one
    after the other are fewer than ``step - 1`` apart. A last block of fewer lanes is taken in
    the same order without the lanes it lacks: its jumps may be shorter (the turn there is then a
    loop, where it is free)."""
    if step <= 1 or n <= 2:
        return list(range(n))
    k = step
    out: list[int] = []
    for block, base in enumerate(range(0, n, 2 * k)):
        pairs = [(base + i, base + i + k) for i in range(k)]
        order = [x for a, b in pairs for x in ((a, b) if block % 2 == 0 else (b, a))]
        out += [x for x in order if x < n]
    return out


def turn_step(spacing: float, turn_radius: float | None) -> int:
    """The pass step for lanes ``spacing`` apart and a vehicle that turns at ``turn_radius``:
    1 where the U-turn fits between neighbouring lanes."""
    if not turn_radius or spacing >= 2 * turn_radius:
        return 1
    return math.ceil(2 * turn_radius / spacing) + 1


class CellTours:
    """The four tours of every cell, as passes over its slices, with the ``Tours`` the ordering
    works on."""

    def __init__(self, lanes: Lanes, slices: Slices, cells: list[Cell], turnaround: float, step: int,
                 free_part: Callable[[np.ndarray, np.ndarray], np.ndarray]):
        self.lanes, self.slices, self.cells, self.turnaround, self.step = lanes, slices, cells, turnaround, step
        a, b = lanes.all_ends()
        first = np.array([p[0] for p in slices.pieces], int)
        last = np.array([p[-1] for p in slices.pieces], int)
        u = lanes.frame.along
        # each slice's turnaround beyond its ends (a0 end: backwards along, a1 end: forwards), kept free
        sa, sb = a[first], b[last]
        self.beyond = (free_part(sa, sa - turnaround * u), free_part(sb, sb + turnaround * u)) if turnaround > 0 \
            else (sa, sb)
        self.ends = (a, b)
        self.passes: list[list[list[SlicePass]]] = [[self._tour(cell, o) for o in range(4)] for cell in cells]
        self.tours = self._summary()

    def slice_pass(self, s: int, d: int) -> SlicePass:
        """Slice s flown from its a0 end (``d`` 0) or its a1 end (1)."""
        a, b = self.ends
        pieces = self.slices.pieces[s]
        detours = [self.slices.detours[(i, j)] for i, j in zip(pieces[:-1], pieces[1:])]
        if d == 0:
            flown = tuple((i, a[i], b[i]) for i in pieces)
            ways = tuple(detours)
        else:
            flown = tuple((i, b[i], a[i]) for i in pieces[::-1])
            ways = tuple(p[::-1] for p in detours[::-1])
        return SlicePass(flown, ways, self.beyond[d][s], self.beyond[1 - d][s])

    def _tour(self, cell: Cell, o: int) -> list[SlicePass]:
        rev, side = divmod(o, 2)
        order = [cell.slices[k] for k in lane_sequence(len(cell.slices), self.step)]
        if rev:
            order = order[::-1]
        return [self.slice_pass(s, side if j % 2 == 0 else 1 - side) for j, s in enumerate(order)]

    def points(self, c: int, o: int) -> np.ndarray:
        return np.asarray([p for sp in self.passes[c][o] for p in sp.points()], float)

    def slice_ways(self) -> Tours:
        """Every slice's two ways (from its a0 end, from its a1 end), for ordering the slices
        themselves once the cells are ordered (made once)."""
        if getattr(self, "_slice_ways", None) is not None:
            return self._slice_ways
        n = len(self.slices)
        entry, exit_, length = np.zeros((n, 2, 2)), np.zeros((n, 2, 2)), np.zeros((n, 2))
        for s in range(n):
            for d in range(2):
                pts = np.asarray(self.slice_pass(s, d).points(), float)
                entry[s, d], exit_[s, d] = pts[0], pts[-1]
                length[s, d] = float(np.sum(np.hypot(*np.diff(pts, axis=0).T))) if len(pts) > 1 else 0.0
        self._slice_ways = Tours(entry, exit_, length, np.tile([1, 0], (n, 1)))
        return self._slice_ways

    def slices_of(self, order: list[tuple[int, int]]) -> list[tuple[int, int]]:
        """(slice, way) in flying order for cells flown in ``order`` ((cell, tour) pairs)."""
        out = []
        for c, o in order:
            for sp in self.passes[c][o]:
                first = sp.pieces[0][0]
                out.append((self.slice_of[first], 0 if np.allclose(sp.entry, self.ends[0][first]) else 1))
        return out

    @property
    def slice_of(self) -> np.ndarray:
        return self.slices.of_piece(len(self.lanes))

    def cell_of_slice(self) -> np.ndarray:
        out = np.zeros(len(self.slices), int)
        for c, cell in enumerate(self.cells):
            out[list(cell.slices)] = c
        return out

    def _summary(self) -> Tours:
        n = len(self.cells)
        entry, exit_, length = np.zeros((n, 4, 2)), np.zeros((n, 4, 2)), np.zeros((n, 4))
        flip = np.zeros((n, 4), int)
        for c in range(n):
            for o in range(4):
                pts = self.points(c, o)
                entry[c, o], exit_[c, o] = pts[0], pts[-1]
                length[c, o] = float(np.sum(np.hypot(*np.diff(pts, axis=0).T))) if len(pts) > 1 else 0.0
            for o in range(4):  # the tour that flies tour o backwards: entry and exit swapped
                same = np.flatnonzero((np.hypot(*(entry[c] - exit_[c, o]).T) < 1e-9)
                                      & (np.hypot(*(exit_[c] - entry[c, o]).T) < 1e-9))
                flip[c, o] = int(same[0]) if len(same) else o
        return Tours(entry, exit_, length, flip)


class JointTours:
    """The cells of several parts, each part's lanes at a heading of its own, as one set to order
    and fly: cells, slices and lanes numbered on from one part to the next."""

    def __init__(self, parts: list[CellTours]):
        self.parts = parts
        self.cell_base = np.cumsum([0] + [len(p.cells) for p in parts])
        self.slice_base = np.cumsum([0] + [len(p.slices) for p in parts])
        self.lane_base = np.cumsum([0] + [len(p.lanes) for p in parts])
        self.cells = [Cell(tuple(int(s + self.slice_base[k]) for s in c.slices))
                      for k, p in enumerate(parts) for c in p.cells]
        self.tours = _joined([p.tours for p in parts])
        self._slice_ways: Tours | None = None

    def _part(self, base: np.ndarray, i: int) -> tuple[int, int]:
        k = int(np.searchsorted(base, i, side="right")) - 1
        return k, int(i - base[k])

    def slice_pass(self, s: int, d: int) -> SlicePass:
        k, local = self._part(self.slice_base, s)
        sp = self.parts[k].slice_pass(local, d)
        lb = int(self.lane_base[k])
        return SlicePass(tuple((i + lb, a, b) for i, a, b in sp.pieces), sp.detours, sp.before, sp.after)

    def slice_ways(self) -> Tours:
        if self._slice_ways is None:
            self._slice_ways = _joined([p.slice_ways() for p in self.parts])
        return self._slice_ways

    def slices_of(self, order: list[tuple[int, int]]) -> list[tuple[int, int]]:
        out = []
        for c, o in order:
            k, local = self._part(self.cell_base, c)
            out += [(int(s + self.slice_base[k]), d) for s, d in self.parts[k].slices_of([(local, o)])]
        return out

    def cell_of_slice(self) -> np.ndarray:
        return np.concatenate([p.cell_of_slice() + self.cell_base[k] for k, p in enumerate(self.parts)])


def _joined(ts: list[Tours]) -> Tours:
    """Several sets of tours as one (the units of each numbered on from the last)."""
    return Tours(np.concatenate([t.entry for t in ts]), np.concatenate([t.exit for t in ts]),
                 np.concatenate([t.length for t in ts]), np.concatenate([t.flip for t in ts]))


def free_reach(world) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """A function (a, b) -> the point on each segment a[i] -> b[i] as far towards b[i] as the
    free space reaches from a[i] (a[i] is free): where a turnaround beyond a lane end stops."""
    def reach(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        a, b = np.asarray(a, float).reshape(-1, 2), np.asarray(b, float).reshape(-1, 2)
        out = b.copy()
        bad = ~world.segments_free(a, b)
        if bad.any():
            lines = shapely.linestrings(np.stack([a[bad], b[bad]], axis=1))
            cut, which = shapely.get_parts(shapely.intersection(lines, world.free), return_index=True)
            idx = np.flatnonzero(bad)
            out[idx] = a[idx]
            starts = shapely.get_coordinates(shapely.get_point(cut, 0))
            ends = shapely.get_coordinates(shapely.get_point(cut, -1))
            for k, s, e in zip(which, starts, ends):
                i = idx[k]
                if np.hypot(*(s - a[i])) < 1e-6:
                    # pulled back a millimetre, so that the point is strictly free
                    d = e - a[i]
                    length = float(np.hypot(*d))
                    out[i] = a[i] + d * max(0.0, length - 1e-3) / max(length, 1e-12)
        return out

    return reach


__all__ = ["SlicePass", "CellTours", "JointTours", "lane_sequence", "turn_step", "free_reach"]
