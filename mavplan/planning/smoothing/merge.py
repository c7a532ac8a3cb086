"""Stage 3: runs of very short legs round the many-sided approximation of a rounded obstacle
corner become a few corners just outside it: the only stage that may lengthen a path (by at
most its budget)."""

from __future__ import annotations

import bisect
import math

import numpy as np

from mavplan.world.free_space import World


def merge_short_turns(world: World, path: np.ndarray, radius: float) -> np.ndarray:
    """Replace runs of short legs that wrap one obstacle (a polygonal arc) by as few corners
    as the geometry allows (one, where the run turns by less than about 170 degrees), when the
    new legs are free.

    A vehicle with a turn radius larger than the obstacle's corner radius cannot follow
    those short legs anyway; one corner there can be rounded with the full radius.
    """
    return merge_short_legs(world, path, 2 * radius, max_turn=math.radians(170.0), fewest=True)


def merge_short_legs(world: World, path: np.ndarray, min_leg: float, max_turn: float = math.pi / 2,
                     fewest: bool = False, max_added: float | None = None, checked: bool = True) -> np.ndarray:
    """Fewer waypoints where the path follows a polygonal arc: runs of legs shorter than
    ``min_leg`` that all turn one way (a taut path wrapping the many-sided approximation of
    a rounded obstacle corner) are replaced by fewer corners.

    The new corners are where lines that support the run meet: the legs before and after
    the run, and between them lines through run vertices at equal steps of heading. Every
    such line leaves the run on its inner side, so the new corners lie outside the arc (the
    path swings a little wide of the obstacle, never into it) and the path gets a little
    longer: with k corners for a turn of T radians on an arc of radius r, by about
    r * T**3 / (12 * k**2). Each new corner turns by at most ``max_turn``. By default the most
    corners whose legs between them are at least ``min_leg`` are used (the least added
    length); ``fewest`` uses the fewest corners instead (for rounding with a turn radius).
    ``max_added`` (m) caps the length all merges together may add: past it, the runs whose
    next option (one more corner, or none) saves the most length take it. A replacement
    that is not free falls back to more corners, and then to the run as it was.
    ``checked=False`` returns the preferred replacements without checking them (for a caller
    that checks the whole path anyway, and calls again with checking if that fails).
    """
    path = np.asarray(path, float)
    n = len(path)
    if n < 3 or not min_leg or min_leg <= 0:
        return path
    d = np.diff(path, axis=0)
    lengths = np.hypot(d[:, 0], d[:, 1])
    short = lengths < min_leg
    if not short.any():
        return path
    heading = np.arctan2(d[:, 1], d[:, 0])
    turn = (np.diff(heading) + math.pi) % (2 * math.pi) - math.pi  # turn[v - 1]: at vertex v
    groups = _one_way_runs(short, turn, n)
    if not groups:
        return path
    # New corners sit on lines moved this far outward, so that a leg that touches the arc at
    # a run vertex passes outside it despite rounding (the world tests coverage exactly).
    eps = 1e-9 * max(1.0, float(np.abs(path).max()))
    options = [_RunOptions(path, heading, lengths, turn, a, b, min_leg, max_turn, fewest, eps) for a, b in groups]
    first = [opts.valid(0) for opts in options]
    if max_added is not None:
        first = _within_budget(options, first, max_added)
    merged = _assemble(path, groups, options, first)
    if not checked or world.path_free(merged):
        return merged
    # Some replacement is not free: decide run by run, each checked against its neighbours.
    choice: list[int | None] = [None] * len(groups)
    for g, (a, b) in enumerate(groups):
        if first[g] is None:
            continue
        for c in range(first[g], len(options[g])):
            repl = options[g][c]
            if repl is None:
                continue
            choice[g] = c
            trial = _assemble(path[:b + 2], groups[:g + 1], options[:g + 1], choice[:g + 1])
            if world.path_free(trial[-(len(repl) + 2):]):  # from the vertex before to the one after
                break
        else:
            choice[g] = None
    return _assemble(path, groups, options, choice)


def _within_budget(options, choice, max_added: float) -> list[int | None]:
    """Choices whose added lengths sum to at most ``max_added``: while over, the run whose next
    option (one more corner; after the last, no merge) saves the most length takes it."""
    choice = list(choice)
    cost = [0.0 if c is None else opts.added(c) for opts, c in zip(options, choice)]
    total = sum(cost)
    while total > max_added:
        best, best_save, best_next, best_cost = None, 0.0, None, 0.0
        for g, c in enumerate(choice):
            if c is None:
                continue
            nxt = options[g].valid(c + 1)
            nxt_cost = 0.0 if nxt is None else options[g].added(nxt)
            if cost[g] - nxt_cost > best_save:
                best, best_save, best_next, best_cost = g, cost[g] - nxt_cost, nxt, nxt_cost
        if best is None:
            break
        choice[best], cost[best] = best_next, best_cost
        total -= best_save
    return choice


def _one_way_runs(short: np.ndarray, turn: np.ndarray, n: int) -> list[tuple[int, int]]:
    """Vertex ranges (a, b), 0 < a < b < n - 1, joined by short legs and turning one way."""
    groups = []
    short, turn = short.tolist(), turn.tolist()  # scalar loops: plain Python numbers are faster
    i, legs = 0, len(short)
    while i < legs:
        if not short[i]:
            i += 1
            continue
        j = i
        while j + 1 < legs and short[j + 1]:
            j += 1
        a, b = max(i, 1), min(j + 1, n - 2)
        start, sign = a, 0
        for v in range(a, b + 1):
            t = turn[v - 1]
            s = 0 if abs(t) < 1e-12 else (1 if t > 0 else -1)
            if s and sign and s != sign:
                groups.append((start, v - 1))
                start = v
            if s:
                sign = s
        groups.append((start, b))
        i = j + 1
    return [(a, b) for a, b in groups if b > a]


class _RunOptions:
    """Replacements for the run of vertices a..b, preferred first, each with fewer corners
    than the run has; computed on demand (usually only the first is ever needed). An entry
    is None where that number of corners does not give corners in order. (Plain Python
    arithmetic: the arrays are a few points long, where numpy's per-call cost dominates.)"""

    def __init__(self, path, heading, lengths, turn, a, b, min_leg, max_turn, fewest, eps):
        self.a, self.b, self.eps = a, b, eps
        self.m = m = b - a + 1
        self.pts = path[a - 1:b + 2].tolist()  # the vertex before the run, the run, the one after
        self.h0 = float(heading[a - 1])
        self.old = float(lengths[a - 1:b + 1].sum())  # from the vertex before to the one after
        self.first_leg, self.last_leg = float(lengths[a - 1]), float(lengths[b])
        self.cum = np.abs(np.cumsum(turn[a - 1:b])).tolist()  # heading change up to each run vertex
        self.total = total = float(np.sum(turn[a - 1:b]))
        self.cache: dict[int, tuple[np.ndarray, float] | None] = {}
        self.ks: list[int] = []
        if abs(total) < 1e-12:  # a straight run: its vertices are not needed at all
            self.ks = [0]
            return
        if abs(total) >= 2 * math.pi - 1e-6:
            return
        k_min = max(1, math.ceil(abs(total) / max_turn - 1e-9))
        if k_min > m - 1:
            return
        if fewest:
            self.ks = list(range(k_min, m))
            return

        def legs_ok(k: int) -> bool:
            got = self._get(k)
            return got is not None and (k < 2 or got[2] >= min_leg * (1 - 1e-9))

        # Between k corners the legs are a little longer than run length / k: start there, and
        # look at one more corner only when that is nearly long enough.
        run_length = self.old - self.first_leg - self.last_leg
        k = max(k_min, min(m - 1, int(run_length / min_leg)))
        while k > k_min and not legs_ok(k):
            k -= 1
        while k + 1 <= m - 1 and run_length / (k + 1) >= 0.9 * min_leg and legs_ok(k + 1):
            k += 1
        self.ks = list(range(k, m))

    def __len__(self) -> int:
        return len(self.ks)

    def __getitem__(self, c: int) -> np.ndarray | None:
        got = self._get(self.ks[c])
        return None if got is None else got[0]

    def added(self, c: int) -> float:
        """Length the option adds between the vertex before the run and the one after."""
        return self._get(self.ks[c])[1]

    def valid(self, c: int) -> int | None:
        """The first option from c on that exists, or None."""
        while c < len(self.ks):
            if self._get(self.ks[c]) is not None:
                return c
            c += 1
        return None

    def _get(self, k: int):
        if k not in self.cache:
            self.cache[k] = self._corners(k)
        return self.cache[k]

    def _corners(self, k: int):
        """(corners (k, 2), added length, shortest leg between corners), or None."""
        pts, total, m = self.pts, self.total, self.m
        before, first, last, after = pts[0], pts[1], pts[m], pts[m + 1]
        if k == 0:
            return np.zeros((0, 2)), math.dist(before, after) - self.old, math.inf
        side = self.eps if total > 0 else -self.eps  # the run turns left: its inside is on the left
        lines = []
        for j in range(k + 1):
            phi = total * j / k  # heading of each line, from the one into the run
            if j == 0:
                px, py = first
            elif j == k:
                px, py = last
            else:
                px, py = pts[1 + min(bisect.bisect_left(self.cum, abs(phi) - 1e-15), m - 1)]
            ux, uy = math.cos(self.h0 + phi), math.sin(self.h0 + phi)
            lines.append((px + side * uy, py - side * ux, ux, uy))  # moved outward
        xs = []
        for (px, py, ux, uy), (qx, qy, vx, vy) in zip(lines[:-1], lines[1:]):
            den = ux * vy - uy * vx
            if abs(den) < 1e-12:
                return None
            t = ((qx - px) * vy - (qy - py) * vx) / den
            xs.append((px + t * ux, py + t * uy))
        # the corners must come in order along each line: after the run's first vertex on the
        # line into the run, before its last vertex on the line out of it
        u0, uk = lines[0][2:], lines[-1][2:]
        if (xs[0][0] - first[0]) * u0[0] + (xs[0][1] - first[1]) * u0[1] < -1e-9 * (1 + self.first_leg) or \
                (last[0] - xs[-1][0]) * uk[0] + (last[1] - xs[-1][1]) * uk[1] < -1e-9 * (1 + self.last_leg):
            return None
        shortest = math.inf
        length = math.dist(before, xs[0]) + math.dist(xs[-1], after)
        for j in range(1, k):
            ux, uy = lines[j][2:]
            dx, dy = xs[j][0] - xs[j - 1][0], xs[j][1] - xs[j - 1][1]
            if dx * ux + dy * uy <= 0:
                return None
            leg = math.hypot(dx, dy)
            shortest = min(shortest, leg)
            length += leg
        return np.array(xs), length - self.old, shortest


def _assemble(path: np.ndarray, groups, options, choice) -> np.ndarray:
    pieces, last = [], 0
    for (a, b), opts, c in zip(groups, options, choice):
        if c is None:
            continue
        pieces += [path[last:a], opts[c]]
        last = b + 1
    pieces.append(path[last:])
    return np.vstack(pieces)


__all__ = ["merge_short_legs", "merge_short_turns"]
