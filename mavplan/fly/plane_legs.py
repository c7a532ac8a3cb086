"""A plane's legs chosen together: the heading it arrives with at each point it must pass is
chosen for the leg after it.

mavplan.fly.plane_route plans each leg from where the last one left the plane, with whatever
heading its planned path arrives on. A point near the area's edge or an obstacle (a start or
goal 40 m from the edge, with turns of 60 m) can be reached heading straight at the edge, and
then nothing is flyable after it. So the route is searched depth first: at each point the leg's
own arrival comes first; where nothing is flyable after it, the leg is planned again to arrive
on one of HEADINGS headings (the ones nearest the way on first), as a turn out of the plane's
heading, a planned path, and a turn into the point's heading (of the plane's radius; where the
path between is a straight line, the circles' exact common tangent). Every arc and segment is
checked against the grown obstacles and the area. A state (a point and a heading, to within a
heading step) from which nothing was flyable is not tried again.

The search widens only where it fails. A first pass tries the planned arrivals alone. Where no
way into a point was found (the deepest failure), that point and those before it are tried
again with planned paths aimed at the turn in RUN_IN_DEG before the point (the planner's path
there may come round another side of an obstacle than its path to the point), and then with
points within NEAR_M of it (the bars allow 15 m; the NEAR_POINTS farthest from the free
space's edge, the nearest first, each on every heading, by a turn, a straight and a turn). A
point passed off its start or goal is then the one the next leg starts from and the one the
plan reports. The search has a budget (SearchBudget: ways tried and planner paths asked for),
shared out among the passes; where it is spent the route is refused saying so.
"""

from __future__ import annotations

import math
from typing import Callable, Optional

import numpy as np
import shapely

from mavplan.fly.plane_route import ITERATIONS, SETTLED_M, Router, bearing_of, circle_arc, length, tangent_turn, \
    turn_onto, unit

HEADINGS = 24  # arrival headings tried at a point, every 360 / HEADINGS degrees
EXTENSIONS = (0.0, 0.5, 1.0)  # straight on before the first turn, in turn radii, tried in turn
RUN_IN_DEG = (90.0, 180.0)  # where no way comes straight in: paths aimed at the turn in this far before
NEAR_M = 8.0  # where no way passes a point exactly: points this close to it may be passed instead ...
NEAR_RINGS = (4.0, 8.0)  # ... on these circles round it ...
NEAR_DIRECTIONS = 8  # ... this many on each ...
NEAR_POINTS = 4  # ... the ones farthest from the free space's edge first, this many of them
BUDGET = 6000  # ways into a point tried plus the planner's paths asked for, in one plan's searches
PASS_SHARES = (0.25, 0.9, 1.0)  # of the budget, spent by the end of each pass (arrivals, run-ins, near points)


class SearchBudget:
    """The work one plan's route searches may do (ways tried, planner paths asked for), shared by
    its attempts, so that a map with no flyable route is refused in bounded time; a pass of the
    search that spends its share gives way to the next, wider one."""

    def __init__(self, limit: int | None = None):
        self.limit = BUDGET if limit is None else limit
        self.used, self.until = 0, self.limit

    def spend(self, router: "Router", before: int, tries: int = 1) -> None:
        """Count ``tries`` ways and the paths the router was asked for since ``before``."""
        self.used += tries + (router.asked - before)
        if self.used > min(self.until, self.limit):
            raise _Spent()

    def share(self, level: int) -> None:
        """Let the search's pass ``level`` (0, 1, 2) spend up to its share of what is left."""
        self.until = self.used + max(0, int(PASS_SHARES[level] * self.limit) - self.used)

    @property
    def spent(self) -> bool:
        return self.used > self.limit


class _Spent(Exception):
    pass


def _side(v: np.ndarray, right: bool) -> np.ndarray:
    """The unit normal of direction v to its right (or left)."""
    return np.array([v[1], -v[0]]) if right else np.array([-v[1], v[0]])


def _arc(centre: np.ndarray, radius: float, a: np.ndarray, b: np.ndarray, clockwise: bool) -> np.ndarray:
    """The arc's waypoints from a to b (both on the circle) in the direction given."""
    a0 = math.atan2(a[1] - centre[1], a[0] - centre[0])
    a1 = math.atan2(b[1] - centre[1], b[0] - centre[0])
    sweep = -((a0 - a1) % (2 * math.pi)) if clockwise else (a1 - a0) % (2 * math.pi)
    if min(abs(sweep), 2 * math.pi - abs(sweep)) < math.radians(0.5):
        return np.asarray([a], float)
    return circle_arc(centre, radius, a0, sweep)


def common_tangent(c1: np.ndarray, cw1: bool, c2: np.ndarray, cw2: bool, radius: float):
    """Where a plane circling c1 (clockwise if cw1) leaves it, and joins the circle round c2 of
    the same radius (clockwise if cw2), on a straight tangent to both: (P1, P2), or None where
    no such tangent exists (opposite turns on overlapping circles)."""
    rel = c2 - c1
    dist = float(np.hypot(*rel))
    if dist < 1e-9:
        return None
    s1, s2 = (1.0 if cw1 else -1.0), (1.0 if cw2 else -1.0)
    k = (s1 - s2) * radius / dist
    if abs(k) > 1.0:
        return None
    phi = math.atan2(rel[1], rel[0]) - math.asin(k)
    v = np.array([math.cos(phi), math.sin(phi)])
    left = np.array([-v[1], v[0]])  # a clockwise circle's centre lies to the right of the way
    return c1 + s1 * radius * left, c2 + s2 * radius * left


def _straight(world, p, d, target, h, radius, cw1, cw2) -> np.ndarray | None:
    """Turn, straight, turn: the way from p (heading d) into target (heading h), or None."""
    c1 = p + radius * _side(d, cw1)
    c2 = target + radius * _side(h, cw2)
    tangent = common_tangent(c1, cw1, c2, cw2, radius)
    if tangent is None:
        return None
    p1, p2 = tangent
    if not bool(world.segments_free(p1[None], p2[None])[0]):
        return None  # (most candidates end here: the arcs are not worked out for them)
    arc1, arc2 = _arc(c1, radius, p, p1, cw1), _arc(c2, radius, p2, target, cw2)
    if (len(arc1) > 1 and not world.path_free(arc1)) or (len(arc2) > 1 and not world.path_free(arc2)):
        return None
    return np.vstack([arc1, arc2])


def _planned(router: Router, p, d, target, h, radius, cw1, cw2, via: np.ndarray | None = None) -> np.ndarray | None:
    """Turn, planned path, turn: the path's ends found again until its first and last points
    settle (the turn out leaves towards its first point, the turn in comes from its last). The
    first guess is the planner's path to the target, or to ``via`` (a point on the turn in,
    RUN_IN_DEG before the target: its path may come round another side)."""
    world = router.world
    guess = router.path(p, target if via is None else via)
    if guess is None or len(guess) < (3 if via is None else 2):
        return None
    aim1, aim2 = guess[1], guess[-2]
    middle = None
    for _ in range(ITERATIONS):
        t1 = tangent_turn(p, d, radius, cw1, aim1)
        t2 = tangent_turn(target, -h, radius, not cw2, aim2)  # the turn in, flown backwards
        if t1 is None or t2 is None:
            return None
        middle = router.path(t1[0][-1], t2[0][-1])
        if middle is None or len(middle) < 3:
            return None
        n1, n2 = middle[1], middle[-2]
        settled = float(np.hypot(*(n1 - aim1))) <= SETTLED_M and float(np.hypot(*(n2 - aim2))) <= SETTLED_M
        aim1, aim2 = n1, n2
        if settled:
            break
    t1 = tangent_turn(p, d, radius, cw1, aim1)
    t2 = tangent_turn(target, -h, radius, not cw2, aim2)
    if t1 is None or t2 is None or middle is None:
        return None
    arc1, arc2 = t1[0], t2[0][::-1]
    if (len(arc1) > 1 and not world.path_free(arc1)) or (len(arc2) > 1 and not world.path_free(arc2)):
        return None
    ends_free = world.segments_free(np.asarray([arc1[-1], middle[-2]]), np.asarray([middle[1], arc2[0]]))
    if not bool(ends_free.all()):
        return None
    return np.vstack([arc1, middle[1:-1], arc2])


def run_in_points(target: np.ndarray, h: np.ndarray, radius: float, cw: bool) -> list[np.ndarray]:
    """Points on the turn into ``target`` (heading h, clockwise if cw) RUN_IN_DEG before it."""
    c = target + radius * _side(h, cw)
    a0 = math.atan2(target[1] - c[1], target[0] - c[0])
    back = 1.0 if cw else -1.0  # flown backwards: a clockwise turn's angles grow
    return [c + radius * np.array([math.cos(a0 + back * math.radians(s)), math.sin(a0 + back * math.radians(s))])
            for s in RUN_IN_DEG]


def arrive_at(router: Router, p: np.ndarray, d: np.ndarray, target: np.ndarray, h: np.ndarray,
              radius: float, planned: bool = True, run_in: bool = False) -> np.ndarray | None:
    """The shortest way from p, flying d, that passes ``target`` flying h: straight on for a
    while (EXTENSIONS), a turn to either side, a straight (or, if ``planned``, a planned path
    where the straight is not free), and a turn to either side into the target. None where
    nothing is free."""
    world = router.world
    p, d, target, h = np.asarray(p, float), unit(d), np.asarray(target, float), unit(h)
    for ext in (EXTENSIONS[:1] if run_in else EXTENSIONS):
        q0 = p + d * ext * radius
        if ext > 0 and not bool(world.segments_free(p[None], q0[None])[0]):
            break
        best: tuple[float, np.ndarray] | None = None
        for cw1 in (True, False):
            for cw2 in (True, False):
                way = _straight(world, q0, d, target, h, radius, cw1, cw2) if not run_in else None
                if way is None and planned and not run_in:
                    way = _planned(router, q0, d, target, h, radius, cw1, cw2)
                for via in run_in_points(target, h, radius, cw2) if run_in else ():
                    if way is None and bool(world.points_free(via[None])[0]):
                        way = _planned(router, q0, d, target, h, radius, cw1, cw2, via)
                if way is None:
                    continue
                full = np.vstack([p[None], way]) if ext > 0 else way
                cost = length(full)
                if best is None or cost < best[0]:
                    best = (cost, full)
        if best is not None:
            return best[1]
    return None


def _headings(prefer: np.ndarray, skip: float | None) -> list[np.ndarray]:
    """HEADINGS unit vectors, nearest ``prefer`` first, less any within half a step of the
    bearing ``skip`` (already tried)."""
    step = 360.0 / HEADINGS
    base = bearing_of(prefer)
    out = []
    for b in sorted((base + step * k for k in range(HEADINGS)), key=lambda b: abs((b - base + 180) % 360 - 180)):
        if skip is not None and abs((b - skip + 180) % 360 - 180) < step / 2:
            continue
        r = math.radians(b)
        out.append(np.array([math.sin(r), math.cos(r)]))
    return out


class RouteError(Exception):
    """No flyable route: ``leg`` is the index of the leg (len(targets): the end) that failed
    the deepest into the route (no way into its point was found from any way the plane passed
    the point before); ``spent``: the search stopped on its budget."""

    def __init__(self, leg: int, spent: bool = False, used: int = 0):
        super().__init__(leg)
        self.leg, self.spent, self.used = leg, spent, used


def plan_route(router: Router, p: np.ndarray, d: np.ndarray, targets: list[np.ndarray], radius: float,
               finish: Callable[[np.ndarray, np.ndarray], Optional[object]], search: bool = True,
               budget: SearchBudget | None = None):
    """The ways from p (flying d) through every target in turn (each ending at the point passed:
    the target, or with ``search`` where no way passes it exactly a point within NEAR_M of it),
    and the end ``finish`` gives for the last point and the heading it is reached with (None
    where none fits): (ways, end). Without ``search``, each leg arrives as its own path does.

    With ``search``, the ways into each point are widened only where the search failed: first
    every point is tried with the planned arrivals alone; where no way into a point was found
    (the deepest failure), it and the points before it are tried again with paths aimed round
    other sides (run-in points), then with the near points; the states found dead beyond it
    stay dead. Raises
    RouteError."""
    step = 360.0 / HEADINGS
    budget = budget or SearchBudget()
    dead: set[tuple[int, int, int]] = set()
    widened = [0] * len(targets)  # 0: arrivals; 1: and run-in aims; 2: and near points
    deepest = [0]

    def key(k: int, heading: np.ndarray, near: int) -> tuple[int, int, int]:
        return k, near, int(round(bearing_of(heading) / step)) % HEADINGS

    def fail(k: int) -> None:
        deepest[0] = max(deepest[0], k)

    def go(k: int, at: np.ndarray, heading: np.ndarray, near: int):
        if key(k, heading, near) in dead:
            return None
        if k == len(targets):
            end = finish(at, heading)
            if end is None:
                fail(k)
                dead.add(key(k, heading, near))
                return None
            return [], end
        after = targets[k + 1] if k + 1 < len(targets) else None

        def known_dead(h: np.ndarray, passed: int) -> bool:
            return key(k + 1, h, passed) in dead

        for way, passed in _candidates(router, at, heading, targets[k], after, radius, search, budget, known_dead,
                                       widened[k]):
            rest = go(k + 1, way[-1], unit(way[-1] - way[-2]), passed)
            if rest is not None:
                return [way, *rest[0]], rest[1]
        fail(k)
        dead.add(key(k, heading, near))
        return None

    furthest = 0  # the deepest failure of any pass: the point reported
    while True:
        deepest[0] = 0
        if search:
            budget.share(max(widened, default=0))
        cut = False
        try:
            found = go(0, np.asarray(p, float), unit(d), 0)
        except _Spent:
            found, cut = None, True  # this pass's share is spent: on to a wider one
        if found is not None:
            return found
        k = deepest[0]
        level = min(widened[:k + 1]) if k < len(targets) else 2
        furthest = max(furthest, k)
        if not search or level == 2 or budget.spent:
            raise RouteError(furthest, spent=cut, used=budget.used)
        widened[:k + 1] = [max(w, level + 1) for w in widened[:k + 1]]
        dead = {s for s in dead if s[0] > k}  # the states whose ways on reach these points again


def near_points(world, target: np.ndarray) -> np.ndarray:
    """The free points within NEAR_M of ``target`` worth passing instead of it: of those on
    NEAR_RINGS, the NEAR_POINTS farthest from the free space's edge, the nearest the target first."""
    a = np.linspace(0, 2 * np.pi, NEAR_DIRECTIONS, endpoint=False)
    pts = np.vstack([target + r * np.c_[np.cos(a), np.sin(a)] for r in NEAR_RINGS])
    pts = pts[world.points_free(pts)]
    if not len(pts):
        return pts
    room = shapely.distance(shapely.points(pts), world.free.boundary)
    pts = pts[np.argsort(-room, kind="stable")[:NEAR_POINTS]]
    return pts[np.argsort(np.round(np.hypot(*(pts - target).T), 6), kind="stable")]


def _candidates(router: Router, p, d, target, after, radius, search: bool, budget: SearchBudget,
                known_dead: Callable[[np.ndarray, int], bool], widened: int = 0):
    """The ways into ``target`` to try, lazily, each with which point it passes (0: the target,
    k: the k-th near point): the leg's own arrival first, then arrivals on each heading, nearest
    the direction on to ``after`` (or the leg's own arrival) first; where ``widened``, then the
    planned arrivals aimed at their run-in points, and (2) the near points on each heading (a
    turn, a straight and a turn). A heading from which nothing was flyable on (``known_dead``)
    is not tried again."""
    before = router.asked
    own = turn_onto(router, p, d, target, radius)
    if search:
        budget.spend(router, before)
    skip = None
    if own is not None and len(own) > 1:
        yield own, 0
        skip = bearing_of(own[-1] - own[-2])
    if not search:
        return
    prefer = None
    if after is not None:
        on = router.path(target, np.asarray(after, float))
        if on is not None and len(on) > 1:
            prefer = on[1] - on[0]
    if prefer is None:
        prefer = (own[-1] - own[-2]) if own is not None and len(own) > 1 else (target - p)
    for h in _headings(prefer, skip):
        if known_dead(h, 0):
            continue
        before = router.asked
        way = arrive_at(router, p, d, target, h, radius)
        budget.spend(router, before)
        if way is not None and len(way) > 1:
            yield way, 0
    for h in _headings(prefer, None) if widened >= 1 else ():  # the planned paths aimed round another side
        if known_dead(h, 0):
            continue
        before = router.asked
        way = arrive_at(router, p, d, target, h, radius, run_in=True)
        budget.spend(router, before)
        if way is not None and len(way) > 1:
            yield way, 0
    near = near_points(router.world, np.asarray(target, float)) if widened >= 2 else ()
    for k, q in enumerate(near, start=1):
        for h in _headings(prefer, None):
            if known_dead(h, k):
                continue
            way = arrive_at(router, p, d, q, h, radius, planned=False)
            budget.spend(router, router.asked)
            if way is not None and len(way) > 1:
                yield way, k


__all__ = ["plan_route", "arrive_at", "common_tangent", "near_points", "run_in_points", "RouteError", "SearchBudget",
           "HEADINGS", "NEAR_M"]
