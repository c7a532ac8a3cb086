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
        pieces = _round_turns(world, pieces, joins, turn_radius)
    return _assemble(home, pieces, joiner.planned - before, joiner.seconds)


def _round_turns(world: World, pieces, joins: list[int], radius: float):
    """A plane's joins with their corners rounded: each join with the legs next to it (its
    turnarounds, so that the arc starts where the camera is off; where a lane has none, as at an
    obstacle, the lane itself, which the arc then shortens), the arc's ends moved onto them.
    What still turns too tight is refused by the survey's turn check."""
    from mavplan.planning.smoothing.arcs import round_corners

    out = list(pieces)
    for k in joins:
        kind, pts, extra = out[k]
        prev_ok = k > 0 and out[k - 1][0] in ("turnaround", "lane")
        next_ok = k + 1 < len(out) and out[k + 1][0] in ("turnaround", "lane")
        path = np.vstack(([out[k - 1][1][0]] if prev_ok else []) + [pts] + ([out[k + 1][1][-1]] if next_ok else []))
        rounded, _ = round_corners(world, path, radius)
        if not world.path_free(rounded):
            continue
        inner = rounded[1 if prev_ok else 0: len(rounded) - (1 if next_ok else 0)]
        if len(inner) < 2:
            continue
        if prev_ok:
            out[k - 1] = (out[k - 1][0], np.array([out[k - 1][1][0], inner[0]]), out[k - 1][2])
        if next_ok:
            out[k + 1] = (out[k + 1][0], np.array([inner[-1], out[k + 1][1][-1]]), out[k + 1][2])
        out[k] = (kind, inner, extra)
    return out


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
