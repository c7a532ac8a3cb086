"""The order in which the cells are flown, and the way each is flown: a cell's lanes can be taken
first to last or last to first, starting from either end of the first, so each cell has four
tours, each with its own entry, exit and length.

The order minimises the transits: the distance from each cell's exit to the next one's entry
(a straight line through an obstacle counts BLOCKED_FACTOR times its length, as the way round
is longer), from the take-off point to the first entry, and, when the vehicle returns home, from
the last exit back. It starts from the nearest-neighbour order and improves it by 2-opt moves
(reversing a run of cells also reverses each of its tours, which is another of the cell's four)
and by moving one cell elsewhere in another of its tours, with each cell's tour chosen again
by dynamic programming between rounds, until no move shortens it.

Transit costs are symmetric, so a reversed run costs the same inside and only its two ends
change: each move is judged in constant time.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

BLOCKED_FACTOR = 1.6  # a blocked straight line: the way round is about this much longer
EXACT_PAIRS = 6_000  # up to this many (exit, entry) pairs every straight line is checked
NEAR_CELLS = 8  # beyond that, only those to the nearest cells (others count as free)
MAX_ROUNDS = 12
MOVE_RUNS = 3  # runs of up to this many units are moved at once
MANY_UNITS = 80  # (one at a time among more units than this)
EXACT_UNITS = 10  # up to this many units the order and ways are found exactly (Held-Karp)


@dataclass
class Tours:
    """Each unit's ways of being flown (a cell's four tours, a slice's two directions):
    ``entry[c, o]``, ``exit[c, o]`` (local metres) and ``length[c, o]`` (lanes, turns and
    turnarounds); ``flip[c, o]`` is the way that flies way o backwards."""

    entry: np.ndarray  # (n, k, 2)
    exit: np.ndarray  # (n, k, 2)
    length: np.ndarray  # (n, k)
    flip: np.ndarray  # (n, k) int

    def __len__(self) -> int:
        return len(self.length)

    @property
    def ways(self) -> int:
        return self.length.shape[1]


class _Costs:
    """Transit costs between every exit and entry (and home). The straight lines are checked in
    one batch, once per set of tours (kept on it: the slices are ordered more than once); where
    one is blocked, ``known`` lengths (planned paths) replace the estimate."""

    def __init__(self, tours: Tours, start: np.ndarray | None, free: Callable[[np.ndarray, np.ndarray], np.ndarray],
                 known: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None):
        n, k = len(tours), tours.ways
        self.n, self.k = n, k
        ex = tours.exit.reshape(-1, 2)
        en = tours.entry.reshape(-1, 2)
        key = None if start is None else tuple(np.round(np.asarray(start, float), 6))
        cache = tours.__dict__.setdefault("_costs", {})
        if key not in cache:
            d = np.linalg.norm(ex[:, None, :] - en[None, :, :], axis=2)
            blocked = np.zeros(d.shape, bool)
            if n > 1:
                i, j = self._pairs(tours)
                blocked[i, j] = ~free(ex[i], en[j])
            ends = None
            if start is not None:
                s = np.repeat(np.asarray(start, float).reshape(1, 2), len(en), 0)
                ends = (np.linalg.norm(en - s, axis=1), ~free(s, en), np.linalg.norm(ex - s, axis=1), ~free(ex, s), s)
            cache[key] = (d, blocked, ends)
        d, blocked, ends = cache[key]
        self.between = self._estimate(ex, en, d, blocked, known).reshape(n, k, n, k)  # exit (c, o) -> entry (d, p)
        self.start = None
        self.home = None
        if ends is not None:
            to_entry, in_blocked, from_exit, out_blocked, s = ends
            self.start = self._estimate(s, en, to_entry, in_blocked, known, paired=True).reshape(n, k)
            self.home = self._estimate(ex, s, from_exit, out_blocked, known, paired=True).reshape(n, k)
            self.home_free = ~out_blocked.reshape(n, k)  # flown by the autopilot's RTL, straight

    @staticmethod
    def _estimate(a, b, d, blocked, known, paired: bool = False) -> np.ndarray:
        """The distances, blocked ones times BLOCKED_FACTOR or their planned lengths. ``d`` is
        a matrix over (a, b) pairs, or with ``paired`` a vector over a[i] -> b[i]."""
        out = np.where(blocked, d * BLOCKED_FACTOR, d)
        if known is not None and blocked.any():
            idx = np.nonzero(blocked)
            pa, pb = (a[idx[0]], b[idx[0]]) if paired else (a[idx[0]], b[idx[1]])
            planned = known(pa, pb)
            got = np.isfinite(planned)
            out[tuple(x[got] for x in idx)] = planned[got]
        return out

    @staticmethod
    def _pairs(tours: Tours) -> tuple[np.ndarray, np.ndarray]:
        """(exit index, entry index) pairs whose straight line is checked: all of them on a
        small survey, else those between each unit and its nearest (the others count as free)."""
        n, k = len(tours), tours.ways
        if (k * n) ** 2 <= EXACT_PAIRS:
            i, j = np.meshgrid(np.arange(k * n), np.arange(k * n), indexing="ij")
            keep = (i // k) != (j // k)
            return i[keep], j[keep]
        centre = tours.entry.mean(axis=1)
        near = np.argsort(np.linalg.norm(centre[:, None] - centre[None], axis=2), axis=1)[:, 1:NEAR_CELLS + 1]
        c = np.repeat(np.arange(n), near.shape[1])
        other = near.ravel()
        o = np.arange(k)
        i = (k * c[:, None, None] + o[None, :, None]).repeat(k, axis=2).ravel()
        j = (k * other[:, None, None] + o[None, None, :]).repeat(k, axis=1).ravel()
        pairs = np.unique(np.r_[np.c_[i, j], np.c_[j // k * k + i % k, i // k * k + j % k]], axis=0)
        return pairs[:, 0], pairs[:, 1]


def order_cells(tours: Tours, start: np.ndarray | None, return_home: bool,
                free: Callable[[np.ndarray, np.ndarray], np.ndarray],
                initial: list[tuple[int, int]] | None = None,
                known: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
                home_weight: float = 1.0, exact: bool = True) -> list[tuple[int, int]]:
    """(unit, way) in flying order. ``start``: the take-off point (None: the first entry is
    home, and the way back is not counted); ``return_home``: the flight ends back at ``start``
    (RTL), so that leg counts too; ``free``: which straight segments a[i]-b[i] are free (the
    world's batch test); ``initial``: the order to improve (default: nearest neighbour);
    ``known``: planned lengths of joins (inf where not known); ``home_weight``: what a metre of
    the straight way home costs against a metre of the mission (RTL flies it at its own speed)."""
    n = len(tours)
    if n == 0:
        return []
    costs = _Costs(tours, start, free, known)
    if not return_home:
        costs.home = None
    elif costs.home is not None:
        costs.home = np.where(costs.home_free, home_weight * costs.home, costs.home)
    if exact and n <= EXACT_UNITS:
        return _exact(tours, costs)
    seq = [c for c, _ in initial] if initial else _nearest_neighbour(tours, costs)
    orient = _orientations(tours, costs, seq)
    best = _total(tours, costs, seq, orient)
    for _ in range(MAX_ROUNDS):
        seq, orient = _two_opt(tours, costs, seq, orient)
        seq, orient = _move_cells(tours, costs, seq, orient, MOVE_RUNS if len(seq) <= MANY_UNITS else 1)
        orient = _orientations(tours, costs, seq)
        total = _total(tours, costs, seq, orient)
        if total >= best - 1e-9:
            break
        best = total
    return list(zip(seq, orient))


def tour_cost(tours: Tours, start: np.ndarray | None, return_home: bool, free, order: list[tuple[int, int]],
              known=None, home_weight: float = 1.0) -> float:
    """What an order costs, as order_cells judges it."""
    costs = _Costs(tours, start, free, known)
    if not return_home:
        costs.home = None
    elif costs.home is not None:
        costs.home = np.where(costs.home_free, home_weight * costs.home, costs.home)
    return _total(tours, costs, [c for c, _ in order], [o for _, o in order])


def _exact(tours: Tours, costs: _Costs) -> list[tuple[int, int]]:
    """The cheapest order and ways of a few units (Held-Karp's dynamic programming over the sets
    of units flown, by the last unit and way: 2^n x nk states, nk transitions each, vectorised
    over the last unit and way)."""
    n, k = len(tours), tours.ways
    nk = n * k
    step = costs.between.reshape(nk, nk) + tours.length.reshape(1, nk)  # exit (c, o) -> (d, p) flown
    unit = np.repeat(np.arange(n), k)
    f = np.full((1 << n, nk), np.inf)
    back = np.full((1 << n, nk), -1, int)
    start = costs.start.reshape(nk) if costs.start is not None else np.zeros(nk)
    f[1 << unit, np.arange(nk)] = start + tours.length.reshape(nk)
    bits = 1 << np.arange(n)
    for mask in range(1, 1 << n):
        cur = f[mask]
        inside = (mask & bits) != 0
        if not np.isfinite(cur).any() or inside.all():
            continue
        cand = cur[:, None] + step  # (from, to)
        best_from = np.argmin(cand, axis=0)
        best = cand[best_from, np.arange(nk)]
        to = np.flatnonzero(~inside[unit])
        target = mask | bits[unit[to]]
        better = best[to] < f[target, to]
        f[target[better], to[better]] = best[to][better]
        back[target[better], to[better]] = best_from[to][better]
    full = (1 << n) - 1
    end = f[full] + (costs.home.reshape(nk) if costs.home is not None else 0.0)
    node, mask = int(np.argmin(end)), full
    out = []
    while node >= 0:
        out.append((int(unit[node]), int(node % k)))
        prev = int(back[mask, node])
        mask &= ~int(bits[unit[node]])
        node = prev
    return out[::-1]


def _nearest_neighbour(tours: Tours, costs: _Costs) -> list[int]:
    n = len(tours)
    left = np.ones(n, bool)
    first = tours.length + (costs.start if costs.start is not None else 0.0)
    k = tours.ways
    c, o = np.unravel_index(int(np.argmin(first)), (n, k))
    seq = [int(c)]
    left[c] = False
    for _ in range(n - 1):
        step = costs.between[seq[-1], o] + np.where(left[:, None], 0.0, np.inf)
        c, o = np.unravel_index(int(np.argmin(step)), (n, k))
        seq.append(int(c))
        left[c] = False
    return seq


def _orientations(tours: Tours, costs: _Costs, seq: list[int]) -> list[int]:
    """The best tour of each cell for this order: dynamic programming over the four tours."""
    f = tours.length[seq[0]] + (costs.start[seq[0]] if costs.start is not None else 0.0)
    back = []
    for k in range(1, len(seq)):
        step = f[:, None] + costs.between[seq[k - 1], :, seq[k], :]
        back.append(np.argmin(step, axis=0))
        f = step.min(axis=0) + tours.length[seq[k]]
    if costs.home is not None:
        f = f + costs.home[seq[-1]]
    o = int(np.argmin(f))
    out = [o]
    for b in reversed(back):
        o = int(b[o])
        out.append(o)
    return out[::-1]


def _total(tours: Tours, costs: _Costs, seq: list[int], orient: list[int]) -> float:
    total = float(tours.length[seq, orient].sum())
    if len(seq) > 1:
        total += float(costs.between[seq[:-1], orient[:-1], seq[1:], orient[1:]].sum())
    return total + _into(costs, seq, orient, 0) + _out(costs, seq, orient, len(seq) - 1)


def _into(costs: _Costs, seq, orient, i: int, node=None) -> float:
    """The transit into position i (from the take-off point at 0), with ``node`` there instead."""
    c, o = node if node is not None else (seq[i], orient[i])
    if i == 0:
        return float(costs.start[c, o]) if costs.start is not None else 0.0
    return float(costs.between[seq[i - 1], orient[i - 1], c, o])


def _out(costs: _Costs, seq, orient, j: int, node=None) -> float:
    """The transit out of position j (home, after the last, when the flight returns)."""
    c, o = node if node is not None else (seq[j], orient[j])
    if j == len(seq) - 1:
        return float(costs.home[c, o]) if costs.home is not None else 0.0
    return float(costs.between[c, o, seq[j + 1], orient[j + 1]])


def _two_opt(tours: Tours, costs: _Costs, seq, orient):
    """Reverse runs of cells (each cell flown backwards: its flipped tour) while that shortens
    the transits; the run's inside is unchanged, as transits are symmetric."""
    seq, orient = list(seq), list(orient)
    n = len(seq)
    improved = True
    while improved:
        improved = False
        for i in range(n):
            for j in range(i + 1, n):
                before = _into(costs, seq, orient, i) + _out(costs, seq, orient, j)
                head = (seq[j], int(tours.flip[seq[j], orient[j]]))
                tail = (seq[i], int(tours.flip[seq[i], orient[i]]))
                after = _into(costs, seq, orient, i, head) + _out(costs, seq, orient, j, tail)
                if after < before - 1e-9:
                    run = [(seq[k], int(tours.flip[seq[k], orient[k]])) for k in range(j, i - 1, -1)]
                    seq[i:j + 1] = [c for c, _ in run]
                    orient[i:j + 1] = [o for _, o in run]
                    improved = True
    return seq, orient


def _move_cells(tours: Tours, costs: _Costs, seq, orient, longest: int = MOVE_RUNS):
    """Take a run of up to ``longest`` units out and put it back where it costs least, as it was
    or flown backwards (each unit then flown its flipped way; a single unit in any of its ways):
    every place and way judged at once (or-opt)."""
    seq, orient = list(seq), list(orient)
    if len(seq) < 3:
        return seq, orient
    for _ in range(len(seq)):
        moved = False
        for run in range(1, min(longest, len(seq) - 1) + 1):
            k = 0
            while k + run <= len(seq):
                found = _best_move(tours, costs, seq, orient, k, run)
                if found is not None:
                    seq, orient = found
                    moved = True
                k += 1
        if not moved:
            break
    return seq, orient


def _best_move(tours: Tours, costs: _Costs, seq, orient, k: int, run: int):
    """The order with units k .. k + run - 1 moved to where they cost least, or None where no
    place is cheaper than where they are."""
    units, ways = seq[k:k + run], orient[k:k + run]
    inside = float(tours.length[units, ways].sum()) + float(sum(costs.between[a, x, b, y] for a, x, b, y in
                                                                zip(units, ways, units[1:], ways[1:])))
    removed = _into(costs, seq, orient, k) + _out(costs, seq, orient, k + run - 1) + inside
    rest_s = np.array(seq[:k] + seq[k + run:])
    rest_o = np.array(orient[:k] + orient[k + run:])
    m = len(rest_s)
    if 0 < k < len(seq) - run:
        bridge = float(costs.between[rest_s[k - 1], rest_o[k - 1], rest_s[k], rest_o[k]])
    elif k == 0:
        bridge = float(costs.start[rest_s[0], rest_o[0]]) if costs.start is not None else 0.0
    else:
        bridge = float(costs.home[rest_s[-1], rest_o[-1]]) if costs.home is not None else 0.0
    old = np.empty(m + 1)  # the transit the run goes into, at each place
    old[0] = costs.start[rest_s[0], rest_o[0]] if costs.start is not None else 0.0
    old[1:m] = costs.between[rest_s[:-1], rest_o[:-1], rest_s[1:], rest_o[1:]]
    old[m] = costs.home[rest_s[-1], rest_o[-1]] if costs.home is not None else 0.0
    if run == 1:
        options = [([units[0]], [w]) for w in range(tours.ways)]
    else:
        flipped = [int(tours.flip[c, w]) for c, w in zip(units[::-1], ways[::-1])]
        options = [(units, ways), (units[::-1], flipped)]
    best = None
    for u, w in options:
        first, last = (u[0], w[0]), (u[-1], w[-1])
        into = np.empty(m + 1)
        out = np.empty(m + 1)
        into[0] = costs.start[first] if costs.start is not None else 0.0
        into[1:] = costs.between[rest_s, rest_o, first[0], first[1]]
        out[:m] = costs.between[last[0], last[1], rest_s, rest_o]
        out[m] = costs.home[last] if costs.home is not None else 0.0
        inner = float(tours.length[u, w].sum()) + float(sum(costs.between[a, x, b, y] for a, x, b, y in
                                                            zip(u, w, u[1:], w[1:])))
        add = into + out + inner - old
        p = int(np.argmin(add))
        if best is None or add[p] < best[0]:
            best = (float(add[p]), p, u, w)
    gain, p, u, w = best
    if gain >= removed - bridge - 1e-9:
        return None
    return ([int(x) for x in list(rest_s[:p]) + list(u) + list(rest_s[p:])],
            [int(x) for x in list(rest_o[:p]) + list(w) + list(rest_o[p:])])


__all__ = ["Tours", "order_cells", "tour_cost", "BLOCKED_FACTOR"]
