"""The whole survey flight as one path: from the take-off point to the first cell, each cell's
tour, the transits between cells, and the way home where the straight line back is blocked.

Every join that is not a free straight line (a turn round a bulge of the boundary, a transit
round an obstacle) is planned by one of mavplan's planners, built once for all of them and
smoothed as `mavplan plan` smooths a path, so it keeps the wingspan. A plane's turns are
rounded to its radius on the join alone (round the lane ends' turnaround points): the lanes
themselves stay straight and whole.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mavplan.planning.survey.joins import Joiner
from mavplan.planning.survey.tours import SlicePass
from mavplan.world.free_space import World


@dataclass
class Leg:
    kind: str  # "lane" (camera on), "detour" (between two pieces of a lane), "turnaround", "turn"
    # (between lanes of a cell), "transit" (between cells), "return" (home)
    first: int  # index of its first point in the path
    last: int  # index of its last point
    lane: int | None = None  # the lane (a lane leg)
    cell: int | None = None


@dataclass
class Route:
    path: np.ndarray  # (N, 2) local metres, from the take-off point
    legs: list[Leg]
    planned: int = 0  # joins planned by the planner (the rest are straight lines)
    planner_s: float = 0.0
    lanes: list[tuple[int, int]] = field(default_factory=list)  # (entry, exit) path index of each lane flown

    @property
    def length_m(self) -> float:
        return float(np.sum(np.hypot(*np.diff(self.path, axis=0).T))) if len(self.path) > 1 else 0.0


class _Builder:
    """Points and legs, appended in flying order; joins kept aside until they are planned."""

    def __init__(self, home: np.ndarray):
        self.pieces: list[tuple[str, np.ndarray, dict]] = []  # (kind, points, extra) in order
        self.at = np.asarray(home, float)
        self.home = self.at

    def join(self, kind: str, to: np.ndarray) -> None:
        to = np.asarray(to, float)
        if np.hypot(*(to - self.at)) > 1e-9:
            self.pieces.append((kind, np.array([self.at, to]), {}))
        self.at = to

    def slice(self, sp: SlicePass, cell: int) -> None:
        self.join("turn", sp.before)  # (joins from another cell are made before)
        if np.hypot(*(sp.entry - sp.before)) > 1e-9:
            self.pieces.append(("turnaround", np.array([sp.before, sp.entry]), {}))
        for k, (lane, entry, exit_) in enumerate(sp.pieces):
            if k:
                self.pieces.append(("detour", sp.detours[k - 1], {}))
            self.pieces.append(("lane", np.array([entry, exit_]), {"lane": lane, "cell": cell}))
        if np.hypot(*(sp.after - sp.exit)) > 1e-9:
            self.pieces.append(("turnaround", np.array([sp.exit, sp.after]), {}))
        self.at = sp.after


def build_route(world: World, passes: list[tuple[SlicePass, int]], home: np.ndarray, return_home: bool,
                joiner: Joiner, turn_radius: float | None = None) -> Route:
    """The flight path through the slices in ``passes`` ((pass, cell) in flying order), from
    ``home``; back there at the end (where the straight line is blocked) when ``return_home``.
    A join within a cell is a turn, one between cells a transit; those that are not free
    straight lines are ``joiner``'s planned paths."""
    b = _Builder(home)
    cell = None
    for sp, c in passes:
        b.join("turn" if c == cell else "transit", sp.before)
        b.slice(sp, c)
        cell = c
    if return_home and len(b.pieces):
        end = b.at
        if np.hypot(*(end - b.home)) > 1e-9 and not bool(world.segments_free(end[None], b.home[None])[0]):
            b.join("return", b.home)
    pieces = b.pieces
    joins = [k for k, (kind, _, _) in enumerate(pieces) if kind in ("turn", "transit", "return")]
    before = joiner.planned
    if joins:
        a = np.array([pieces[k][1][0] for k in joins])
        z = np.array([pieces[k][1][-1] for k in joins])
        joiner.paths(a, z)  # all at once: the planner is built (if at all) for the first of them
        for k in joins:
            kind, pts, extra = pieces[k]
            pieces[k] = (kind, joiner.path(pts[0], pts[-1], kind), extra)
    if turn_radius:
        pieces = _round_turns(world, pieces, joins, turn_radius, joiner)
    return _assemble(home, pieces, joiner.planned - before, joiner.seconds)


def _round_turns(world: World, pieces, joins: list[int], radius: float, joiner: Joiner):
    """A plane's joins with their corners rounded: each join with the legs next to it (its
    turnarounds, so that the arc starts where the camera is off; where a lane has none, as at an
    obstacle, the lane itself, which the arc then shortens), the arc's ends moved onto them.
    A join that still turns too tight (one that meets its lane head-on) is flown through the
    best of the approaches beside the lane's ends (mavplan.planning.survey.approach); what
    still turns too tight is refused by the survey's turn check. The way from the take-off
    point, where its first leg is too short for the climb-out, starts with one instead (see
    approach.departures)."""
    from mavplan.planning.survey.approach import best_approach, climb_room, direction

    out = list(pieces)
    for k in joins:
        kind, pts, extra = out[k]
        before, after = _beside(out, k, -1, radius), _beside(out, k, 1, radius)
        head = out[before[-1]][1][0] if before else None
        tail = out[after[-1]][1][-1] if after else None
        # where the arcs may use the lane itself, they shorten it by a turn radius at most
        lanes = (out[before[0]][1][0] if len(before) == 2 else None, out[after[0]][1][-1] if len(after) == 2 else None)
        plan = joiner.plain
        into = direction(head, pts[0]) if head is not None else None
        leave = direction(pts[-1], tail) if after else None
        lanes = lanes + (into, leave)
        if k == 0 and not before and float(np.hypot(*(pts[1] - pts[0]))) < climb_room(radius):
            rounded = _climb_out(world, pts, tail, radius, plan, lanes)
        else:
            rounded = _fly(world, head, pts, tail, radius, lanes=lanes)
            if rounded is None or not _wide(rounded, radius, lanes):
                other = best_approach(world, pts[0], pts[-1], into, leave, radius, plan,
                                      lambda p: _flyable(world, head, p, tail, radius, lanes=lanes))
                if other is not None:
                    rounded = _fly(world, head, other, tail, radius, lanes=lanes)
        if rounded is None:
            continue
        inner = rounded[1 if before else 0: len(rounded) - (1 if after else 0)]
        if len(inner) < 2:
            continue
        if before:
            _cut(out, before, inner[0], -1)
        if after:
            _cut(out, after, inner[-1], 1)
        out[k] = (kind, inner, extra)
    return out


def _beside(out, k: int, step: int, radius: float) -> list[int]:
    """The legs beside join k (step -1: before it, 1: after) that its arcs may use: its
    turnaround, and the lane beyond where the turnaround is shorter than the radius (an obstacle
    or the edge close to the lane's end); none where the join meets no lane."""
    j = k + step
    if not 0 <= j < len(out) or out[j][0] not in ("turnaround", "lane"):
        return []
    if out[j][0] == "turnaround" and 0 <= j + step < len(out) and out[j + step][0] == "lane" and \
            float(np.hypot(*(out[j][1][-1] - out[j][1][0]))) < radius:
        return [j, j + step]
    return [j]


def _cut(out, legs: list[int], at: np.ndarray, step: int) -> None:
    """The legs beside a join (``legs``, nearest first) cut where its rounded path leaves
    (step -1) or meets (step 1) them, at ``at``: the turnaround, or the lane beyond it, which the
    arc then shortens (its turnaround left empty)."""
    near = legs[0]
    if len(legs) == 2:
        lane = out[legs[1]][1]
        d = lane[-1] - lane[0]
        joint = lane[-1] if step < 0 else lane[0]
        if step * float(np.dot(at - joint, d)) > 0:  # on the lane itself
            ends = (lane[0], at) if step < 0 else (at, lane[-1])
            out[legs[1]] = (out[legs[1]][0], np.array(ends), out[legs[1]][2])
            out[near] = (out[near][0], np.array([at, at]), out[near][2])
            return
    pts = out[near][1]
    ends = (pts[0], at) if step < 0 else (at, pts[-1])
    out[near] = (out[near][0], np.array(ends), out[near][2])


def _climb_out(world: World, pts: np.ndarray, tail: np.ndarray | None, radius: float, plan,
               lanes: tuple) -> np.ndarray | None:
    """The way from the take-off point ``pts[0]`` to the first lane with a straight climb-out
    first (approach.departures, each tried with the approaches of best_approach), rounded; the
    way as it is, rounded, where none flies."""
    from mavplan.planning.survey.approach import best_approach, climb_room, departures, direction

    start, need = pts[0], climb_room(radius)
    leave = direction(pts[-1], tail) if tail is not None else None
    for depart in departures(world, start, pts[1], pts[-1], radius):
        other = best_approach(world, depart, pts[-1], direction(start, depart), leave, radius, plan,
                              lambda p: _flyable(world, start, p, tail, radius, need, lanes))
        if other is not None:
            return _fly(world, start, other, tail, radius, need, lanes)
    return _fly(world, None, pts, tail, radius, lanes=lanes)


def _fly(world: World, head: np.ndarray | None, pts: np.ndarray, tail: np.ndarray | None,
         radius: float, first: float = 0.0, lanes: tuple = (None, None)) -> np.ndarray | None:
    """The join ``pts`` with the legs' far ends ``head`` and ``tail`` (where given), its corners
    rounded to ``radius``; None where the rounded path is not free, its first leg is shorter
    than ``first``, or it leaves or meets a lane more than a radius from the lane's end
    (``lanes``: the exit of the lane before, the entry of the lane after, where the arcs may
    use them)."""
    from mavplan.planning.smoothing.arcs import round_corners

    path = np.vstack(([head] if head is not None else []) + [pts] + ([tail] if tail is not None else []))
    rounded, _ = round_corners(world, path, radius)
    if first and float(np.hypot(*(rounded[1] - rounded[0]))) < first:
        return None
    for end, at in zip(lanes[:2], (rounded[1], rounded[-2])):
        if end is not None and float(np.hypot(*(at - end))) > radius * (1 + 1e-6):
            return None
    return rounded if world.path_free(rounded) else None


def _flyable(world: World, head, pts: np.ndarray, tail, radius: float, first: float = 0.0,
             lanes: tuple = (None, None)) -> np.ndarray | None:
    rounded = _fly(world, head, pts, tail, radius, first, lanes)
    return rounded if rounded is not None and _wide(rounded, radius, lanes) else None


def _wide(path: np.ndarray, radius: float, lanes: tuple = (None,) * 4) -> bool:
    """Whether ``path`` turns no tighter than ``radius``, with the lanes it leaves and meets
    (``lanes[2:]``: their headings, where it has them) flown straight on before and after it:
    an arc whose corner was pushed aside must still meet its lane's line head-on."""
    from mavplan.scenario.vehicles import flyable_radius

    into, leave = lanes[2:] if len(lanes) == 4 else (None, None)
    ext = np.vstack(([path[0] - 4 * radius * into] if into is not None else []) + [path] +
                    ([path[-1] + 4 * radius * leave] if leave is not None else []))
    return bool(flyable_radius(ext)[0] >= radius * (1 - 1e-3))


def _assemble(home: np.ndarray, pieces, planned: int, planner_s: float) -> Route:
    points = [np.asarray(home, float)]
    legs: list[Leg] = []
    lanes: list[tuple[int, int]] = []
    for kind, pts, extra in pieces:
        pts = np.asarray(pts, float)
        if np.hypot(*(pts[0] - points[-1])) > 1e-9:
            points.append(pts[0])
        first = len(points) - 1
        points.extend(pts[1:])
        leg = Leg(kind, first, len(points) - 1, extra.get("lane"), extra.get("cell"))
        legs.append(leg)
        if kind == "lane":
            lanes.append((leg.first, leg.last))
    return Route(np.asarray(points, float), legs, planned, planner_s, lanes)


__all__ = ["Route", "Leg", "build_route"]
