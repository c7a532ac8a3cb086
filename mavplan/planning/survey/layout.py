"""One survey laid out at one lane heading: the lanes (and the short lanes that fill the gaps
beside obstacles), the slices and cells, their order, the route, and its coverage. `plan_survey`
lays out the given heading, or for ``angle: auto`` the few best candidates, and keeps the best."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from mavplan.planning.survey.cells import Cell, decompose
from mavplan.planning.survey.coverage import Coverage, coverage
from mavplan.planning.survey.joins import Joiner
from mavplan.planning.survey.lanes import LaneFrame, Lanes, fill_lanes, lay_lanes, make_room
from mavplan.planning.survey.order import EXACT_UNITS, Tours, order_cells
from mavplan.planning.survey.region import SurveyRegion
from mavplan.planning.survey.route import Route, build_route
from mavplan.planning.survey.slices import MERGE_SPACINGS, Slices, inset_ends, merge_pieces
from mavplan.planning.survey.tours import CellTours, JointTours, free_reach, turn_step
from mavplan.world.free_space import World

FILL_MIN_SPACINGS2 = 0.25  # a gap of at least this many square spacings gets a short lane of its own
# A lane stops this many spacings short of the edge it runs into: the round end of its swath
# reaches the edge (mavplan.planning.survey.slices.inset_ends)
END_INSET_SPACINGS = 0.25
SAME_M = 1.0  # two routes this close in length fly as far
# Up to this many cells (those ordered exactly), or slices, the order judges every blocked
# transit by its shortest way round (Joiner.shortest: a Dijkstra from each end) rather than by
# an estimate
MEASURED_CELLS = EXACT_UNITS
MEASURED_SLICES = 40


@dataclass
class Part:
    """One part of the survey polygon laid out at its own heading (the whole polygon, where the
    survey has one heading)."""

    heading: float
    lanes: Lanes
    slices: Slices
    cells: list[Cell]
    tours: CellTours


@dataclass
class Layout:
    heading: float  # the first (largest) part's
    parts: list[Part]
    tours: CellTours | JointTours  # every cell's tours (the parts' numbered on from one to the next)
    order: list[tuple[int, int]]  # (cell, tour) as the cells were ordered
    flown: list[tuple[int, int]]  # (slice, way) as flown
    route: Route
    home: np.ndarray
    coverage: Coverage
    unreachable: list[int]

    @property
    def headings(self) -> list[float]:
        return [p.heading for p in self.parts]

    @property
    def lanes(self) -> Lanes:
        return self.parts[0].lanes

    @property
    def slices(self) -> Slices:
        return self.parts[0].slices

    @property
    def cells(self) -> list[Cell]:
        return self.tours.cells


def lay_out(world: World, region: SurveyRegion, settings: Any, heading: float, home: np.ndarray | None,
            joiner: Joiner, merge: float = MERGE_SPACINGS) -> Layout | None:
    """The survey at ``heading`` (None where no lane crosses its free part), its lanes flown
    round obstacles by detours up to ``merge`` spacings long."""
    return lay_out_parts(world, region, settings, [(region, heading)], home, joiner, merge)


def lay_out_parts(world: World, region: SurveyRegion, settings: Any, parts: Sequence[tuple[SurveyRegion, float]],
                  home: np.ndarray | None, joiner: Joiner, merge: float = MERGE_SPACINGS) -> Layout | None:
    """The survey with each of ``parts`` (a part of the region, its heading) laid out at its own
    heading, the cells of all of them ordered and joined as one (None where no lane crosses the
    free part of any)."""
    spacing = settings.spacing
    step = turn_step(spacing, settings.turn_radius)
    laid = [p for p in (_lay_part(world, r, settings, h, step, merge, joiner) for r, h in parts) if p is not None]
    if not laid:
        return None
    tours = laid[0].tours if len(laid) == 1 else JointTours([p.tours for p in laid])
    reachable, unreachable = _reachable(world, tours, home)
    rtl = settings.end == "rtl"
    w = float(getattr(settings, "rtl_weight", 1.0))
    # A plane's joins are rounded to its radius once the order is chosen, which the order's costs
    # do not see: the exact order (l-field-2's) can join lanes where no turn fits (a 0.7 m turn
    # by the tree line), so a plane keeps the heuristic order of the estimates.
    copter = settings.turn_radius is None
    ordered = order_cells(_subset(tours.tours, reachable), home, rtl, world.segments_free,
                          known=_measured(joiner, copter and len(reachable) <= MEASURED_CELLS), home_weight=w,
                          exact=copter)
    order = [(reachable[c], o) for c, o in ordered]
    flown = tours.slices_of(order)
    few = copter and len(flown) <= MEASURED_SLICES
    if step == 1:
        # a multicopter: the slices themselves reordered, each either way (the cells give the start)
        flown = order_cells(tours.slice_ways(), home, rtl, world.segments_free, initial=flown,
                            known=_measured(joiner, few), home_weight=w, exact=copter)
    route, first = _route(world, tours, flown, home, rtl, joiner, settings.turn_radius)
    if step == 1:
        # again, with the lengths of the paths now planned in place of their estimates
        again = order_cells(tours.slice_ways(), home, rtl, world.segments_free, initial=flown,
                            known=_measured(joiner, few, planned=True), home_weight=w, exact=copter)
        if again != flown:
            other, other_first = _route(world, tours, again, home, rtl, joiner, settings.turn_radius)
            if flown_length(other, rtl, w) < flown_length(route, rtl, w) - 1e-6:
                route, first, flown = other, other_first, again
    if rtl and home is not None:
        # flown the other way round, the tour costs the same; where that puts its longest leg
        # last, RTL flies it (straight, where it is free) and the mission itself is shorter
        back = [(s, 1 - d) for s, d in reversed(flown)]
        other, other_first = _route(world, tours, back, home, rtl, joiner, settings.turn_radius)
        if flown_length(other, rtl, w) <= flown_length(route, rtl, w) + SAME_M and \
                other.length_m < route.length_m - SAME_M:
            route, first, flown = other, other_first, back
    lanes_flown = np.array([[route.path[i], route.path[j]] for i, j in route.lanes], float).reshape(-1, 2, 2)
    return Layout(laid[0].heading, laid, tours, order, flown, route, first,
                  coverage(region.target, lanes_flown, spacing / 2), unreachable)


def _measured(joiner: Joiner, few: bool, planned: bool = False):
    """The lengths the order judges blocked transits by: the paths planned so far (``planned``),
    and where the units are ``few``, the shortest way round for the others; None: estimates."""
    if not few:
        return joiner.known if planned else None
    if not planned:
        return joiner.shortest

    def lengths(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        known = joiner.known(a, b)
        return np.where(np.isfinite(known), known, joiner.shortest(a, b))

    return lengths


def _around(joiner: Joiner, most_m: float):
    """The planned way round between two pieces of a lane, where its shortest (a Dijkstra, far
    cheaper than planning and smoothing it) is at most ``most_m``."""
    def way(a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
        if float(joiner.shortest(a[None], b[None])[0]) > most_m:
            return None
        return joiner.paths(a[None], b[None])[0]

    return way


def _lay_part(world: World, region: SurveyRegion, settings: Any, heading: float, step: int,
              merge: float, joiner: Joiner | None = None) -> Part | None:
    """One part's lanes (the gaps beside obstacles filled, room made for a plane's turns), its
    slices with their detours, its cells and their tours."""
    spacing = settings.spacing
    lanes = lay_lanes(region.target, region.flyable, LaneFrame(heading), spacing)
    if not len(lanes):
        return None
    a, b = lanes.all_ends()
    missed = coverage(region.target, np.stack([a, b], axis=1), spacing / 2).uncovered
    lanes = fill_lanes(lanes, region.flyable, missed, FILL_MIN_SPACINGS2 * spacing ** 2)
    if settings.turn_radius:  # a plane needs room to turn beyond each lane's turnaround
        lanes = make_room(lanes, free_reach(world), settings.turnaround + settings.turn_radius)
    around = None if joiner is None else _around(joiner, merge * spacing)
    slices = merge_pieces(lanes, world, spacing, planned=settings.turn_radius is None, most=merge, around=around)
    lanes = inset_ends(lanes, slices, END_INSET_SPACINGS * spacing)
    cells = decompose(lanes, region.flyable, slices.of_piece(len(lanes)), len(slices))
    tours = CellTours(lanes, slices, cells, settings.turnaround, step, free_reach(world))
    return Part(heading, lanes, slices, cells, tours)


def _route(world: World, tours: CellTours | JointTours, flown: list[tuple[int, int]], home: np.ndarray | None,
           rtl: bool, joiner: Joiner, turn_radius: float | None) -> tuple[Route, np.ndarray]:
    """The route through the slices ``flown`` ((slice, way) in order), from ``home`` (None: the
    first slice's first point)."""
    cell_of = tours.cell_of_slice()
    passes = [(tours.slice_pass(s, d), int(cell_of[s])) for s, d in flown]
    start = passes[0][0].before if home is None else home
    return build_route(world, passes, start, rtl, joiner, turn_radius), np.asarray(start, float)


def flown_length(route: Route, rtl: bool, home_weight: float = 1.0) -> float:
    """The route's length with the straight way home an RTL flies, each metre of that counted
    ``home_weight`` times (RTL flies at its own speed: mavplan.planning.survey.plan.rtl_weight)."""
    extra = home_weight * float(np.hypot(*(route.path[-1] - route.path[0]))) if rtl and len(route.path) > 1 else 0.0
    return route.length_m + extra


def _reachable(world: World, tours: CellTours | JointTours, home: np.ndarray | None) -> tuple[list[int], list[int]]:
    """The cells in the free-space region of the take-off point (without one: in the region with
    the most lane length), and the others, which no flight from there can reach."""
    regions = world.regions
    if regions.count <= 1:
        return list(range(len(tours.cells))), []
    entry = tours.tours.entry[:, 0]
    label = [regions.region_of(p) for p in entry]
    if home is not None:
        main = regions.region_of(home)
    else:
        weight: dict[Any, float] = {}
        for c, r in enumerate(label):
            weight[r] = weight.get(r, 0.0) + float(tours.tours.length[c, 0])
        main = max(weight, key=weight.get)
    keep = [c for c, r in enumerate(label) if r == main]
    return keep, [c for c, r in enumerate(label) if r != main]


def _subset(t: Tours, cells: list[int]) -> Tours:
    idx = np.asarray(cells, int)
    return Tours(t.entry[idx], t.exit[idx], t.length[idx], t.flip[idx])


__all__ = ["Layout", "Part", "lay_out", "lay_out_parts", "flown_length"]
