"""What a scripted flight flies: from where the vehicle stands, through each chosen query, as one
mission in which every metre is planned.

The vehicle takes off where it stands. If that is the first query's start (within
``AT_START_M``), the query's path is flown as planned; if it stands elsewhere in free space, a
transit from there to the start is planned first with the same planner and clearance; with
several queries, each is preceded by a transit from the previous goal. A vehicle outside the
free space is refused, with the start as ``LAT,LON,ALT`` for SITL's ``--home``.

Paths are planned with a *tracking margin* on top of the wingspan, and the mission stops the
vehicle at every corner: a multicopter rounds corners it flies through (ArduCopter's S-curves
came 1.2 m inside a planned corner on the paper scenario), while one that stops at a corner
strays only centimetres on the straight legs between. See docs/flying.md for the numbers.
A start or goal that lies within the margin (but outside the wingspan) is reached by a short
straight hop from the nearest point that keeps the whole margin: the margin holds everywhere
else, rather than shrinking for the whole flight to what the tightest goal allows.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from mavplan.fly.flight_plan import AT_START_M, FlightPlan, FlightPlanError, Leg, start_as_home
from mavplan.mission.model import MAV, Mission
from mavplan.mission.options import MissionOptions
from mavplan.scenario.model import Query, Scenario
from mavplan.scenario.vehicles import TRACKING_MARGINS_M
from mavplan.world.free_space import World

CORNER_DEG = 2.0  # turns sharper than this get a stop: a run of gentle turns round a grown corner adds up
# Tracking margins beyond the wingspan, per (autopilot, airframe): mavplan.scenario.vehicles
DEFAULT_MARGINS = TRACKING_MARGINS_M
# PX4 multicopters fly missions at most this fast (DO_CHANGE_SPEED): slower, they overshoot a
# corner stop less, and come into the next leg nearer its line.
PX4_COPTER_MAX_SPEED = 3.0
DEFAULT_CORNER_HOLD_S = 1.0
# Acceptance radius at a corner stop (NAV_WAYPOINT param2): PX4 switches to the next waypoint,
# and starts rounding the corner, once within it (its default, NAV_ACC_RAD, is 2 m);
# ArduCopter ignores it and stops on the point.
CORNER_ACCEPT_M = 0.3
# A hop into the margin is flown slowly, and so are the last metres before it: PX4 SIH, arriving
# at a hop's start at 3 m/s, ran 1.3 m past it towards the obstacle the hop leads to (and 0.8 m
# past the goal after), 1.99 m from it with a 2 m wingspan. A stop cannot take back an overshoot
# that the margin no longer covers there.
HOP_SPEED = 1.0  # m/s
HOP_APPROACH_M = 5.0  # slow from this far before the hop's start
# A hop into a goal within the margin comes in along the obstacle's edge: one of these lengths
# and directions, judged by where an overshoot this long past the goal would end (PX4 SIH ran
# 0.7 to 1.2 m past goals it stopped at).
ARRIVAL_HOPS_M = (3.0, 5.0, 8.0, 12.0)
ARRIVAL_DIRECTIONS = 72
OVERSHOOT_M = 1.5
RUN_AWAY_M = 0.05  # an overshoot that ends at least this much farther from the obstacles "runs away"


class Hops:
    """Short straight hops into the margin: a start or goal that lies within the tracking margin
    of an obstacle (``world``: grown by wingspan + margin) but outside its wingspan (``bare``)
    is reached from the nearest point that keeps the whole margin, when the hop between them
    keeps the wingspan."""

    NUDGE_M = 0.02  # past the grown outline, so that the entry point is strictly free

    def __init__(self, world: World, bare: World):
        self.world, self.bare = world, bare

    def entry(self, p: np.ndarray) -> np.ndarray | None:
        """Where the planned part of a leg begins or ends for point ``p``: ``p`` itself when it
        keeps the margin; else the hop's other end: the nearest point that keeps the margin
        when the straight hop there keeps the wingspan, or the nearest of the hops that
        ``arrival`` looks at (round a cusp of the margin's outline the nearest point may not
        do); None when none works."""
        import shapely
        from shapely.ops import nearest_points

        p = np.asarray(p, float).reshape(2)
        if bool(self.world.points_free(p[None])[0]):
            return p
        if self.world.free.is_empty or not bool(self.bare.points_free(p[None])[0]):
            return None
        edge = np.asarray(nearest_points(self.world.free, shapely.Point(p))[0].coords[0], float)
        step = edge - p
        e = edge + step / max(float(np.hypot(*step)), 1e-12) * self.NUDGE_M
        if bool(self.world.points_free(e[None])[0]) and bool(self.bare.segments_free(p[None], e[None])[0]):
            return e
        starts, lengths, _, ok = self._hops(p)
        return starts[np.flatnonzero(ok)[np.argmin(lengths[ok])]] if ok.any() else None

    def end(self, p: np.ndarray) -> np.ndarray:
        """``entry(p)``, or ``p`` itself where there is none (the planner then says why)."""
        e = self.entry(p)
        return np.asarray(p, float) if e is None else e

    def _hops(self, p: np.ndarray):
        """Hops into ``p`` (ARRIVAL_HOPS_M long, ARRIVAL_DIRECTIONS ways): their starts, lengths,
        the runs past ``p`` (OVERSHOOT_M on in the hop's direction), and which start keeping the
        margin and keep the wingspan, the run past included."""
        angle = np.linspace(0.0, 2 * np.pi, ARRIVAL_DIRECTIONS, endpoint=False)
        ways = np.tile(np.c_[np.cos(angle), np.sin(angle)], (len(ARRIVAL_HOPS_M), 1))
        lengths = np.repeat(np.asarray(ARRIVAL_HOPS_M, float), ARRIVAL_DIRECTIONS)
        starts = p + lengths[:, None] * ways
        past = p - OVERSHOOT_M * ways
        here = np.repeat(p[None], len(starts), 0)
        ok = self.world.points_free(starts) & self.bare.segments_free(here, starts) & \
            self.bare.segments_free(here, past)
        return starts, lengths, past, ok

    def arrival(self, p: np.ndarray) -> np.ndarray:
        """Where a leg that ends at ``p`` stops being planned: ``p`` when it keeps the margin;
        else the start of a hop that comes into ``p`` along the obstacle's edge: of the hops
        ``_hops`` looks at, the shortest whose run past ``p`` ends farther from every obstacle
        than ``p`` (by RUN_AWAY_M), the one that runs farthest of those, so that a vehicle that
        overshoots the goal runs along the edge and away, not into it (where none does, the one
        that runs farthest); ``end(p)`` where no hop works."""
        p = np.asarray(p, float).reshape(2)
        if bool(self.world.points_free(p[None])[0]) or not bool(self.bare.points_free(p[None])[0]):
            return self.end(p)
        starts, lengths, past, ok = self._hops(p)
        if not ok.any():
            return self.end(p)
        room = np.where(ok, self.bare.clearance(past), -np.inf)
        away = room >= float(self.bare.clearance(p[None])[0]) + RUN_AWAY_M
        # the shortest hop whose overshoot runs away from every obstacle; else the best one
        pool = np.flatnonzero(away & (lengths == lengths[away].min())) if away.any() else np.flatnonzero(ok)
        return starts[pool[np.argmax(room[pool])]]


def plan_flight(scenario: Scenario, planner: str, queries: list[int], here_xy: np.ndarray, autopilot: str,
                options: MissionOptions = MissionOptions(), margin: float | None = None,
                corner_hold_s: float | None = None, plane: bool = False, seed: int = 0,
                params: dict | None = None, smoothing=None, vehicle_params: dict | None = None,
                heading_deg: float | None = None) -> FlightPlan:
    """Plan transits and queries from ``here_xy`` (the vehicle, local metres) and build the mission.

    ``plane``: plan for a fixed-wing, whatever the scenario's type: for what ArduPlane's
    guidance flies with ``vehicle_params`` (as read from the vehicle), climbing out on
    ``heading_deg`` (mavplan.fly.plane_flight)."""
    from mavplan.scenario.legs import leg_settings
    from mavplan.planning.pipeline import run_planner
    from mavplan.planning.smoothing.smooth import SmoothOptions

    kind = "plane" if plane else ("multicopter" if scenario.vehicle.type == "plane" else scenario.vehicle.type)
    frame_kind = "plane" if kind == "plane" else "copter"
    base_vehicle = dataclasses.replace(scenario.vehicle, type=kind)
    if kind == "plane":
        from mavplan.fly.plane_flight import plan_plane

        return plan_plane(scenario, planner, queries, here_xy, autopilot, options, margin, seed, params,
                          vehicle_params, heading_deg)
    margin = DEFAULT_MARGINS[(autopilot, frame_kind)] if margin is None else margin
    hold = (0.0 if kind == "plane" else DEFAULT_CORNER_HOLD_S) if corner_hold_s is None else corner_hold_s
    speed = scenario.vehicle.speed
    if autopilot == "px4" and kind != "plane":
        speed = min(speed, PX4_COPTER_MAX_SPEED)
    vehicle = dataclasses.replace(base_vehicle, autopilot=autopilot, speed=speed,
                                  wingspan=scenario.vehicle.wingspan + margin)
    planning = dataclasses.replace(scenario, vehicle=vehicle)
    if autopilot == "px4" and kind != "plane" and scenario.mission.yaw is None:
        # PX4's own yaw (MPC_YAW_MODE 0) turns the nose towards the current waypoint, so that a
        # vehicle that runs past a corner stop swings round to face back at it, and on leaving
        # swings round again past the next leg's heading: SIH flew 2 m off its leg doing so, its
        # setpoints too. Facing each leg's direction from its first waypoint does not swing.
        planning = dataclasses.replace(planning, mission=dataclasses.replace(scenario.mission, yaw="path"))
    # Every leg is planned at the lowest altitude among the queries flown, where the most
    # obstacles block: the vehicle changes altitude on the legs between queries.
    altitude = min(planning.cruise_altitude(q) for q in queries)
    world = World.from_scenario(planning, altitude=altitude)
    bare = World.from_scenario(dataclasses.replace(scenario, vehicle=base_vehicle), altitude=altitude) \
        if margin > 0 else None
    # (a plane cannot fly a hop's sharp corners: its ends must keep the whole margin)
    hops = Hops(world, bare) if bare is not None and kind != "plane" else None
    here = np.asarray(here_xy, float).reshape(2)
    first = scenario.queries[queries[0]]
    if not (bool(world.points_free(here[None])[0]) or (hops is not None and hops.entry(here) is not None)):
        home = start_as_home(scenario, first)
        raise FlightPlanError(
            f"{scenario.file}: the vehicle stands at ({here[0]:.1f}, {here[1]:.1f}) m, outside the free space "
            f"(obstacles grown by the wingspan {scenario.vehicle.wingspan:g} m, and the area): move it to "
            f"query {queries[0]}'s start, {home} (for SITL: --home {home},0)")
    # (from, to, kind, query) for every leg, in flying order
    wanted: list[tuple[np.ndarray, np.ndarray, str, int]] = []
    at = here
    for q in queries:
        start, goal = np.asarray(scenario.queries[q].start, float), np.asarray(scenario.queries[q].goal, float)
        near = np.hypot(*(start - at)) <= AT_START_M and bool(world.segments_free(at[None], start[None])[0])
        if not near:
            wanted.append((at, start, "transit", q))
        wanted.append((start, goal, "query", q))
        at = goal
    final = leg_settings(planning, queries[-1], options)
    if final.end == "loiter" and final.loiter_radius:
        r = final.loiter_radius
        ring = at + r * np.c_[np.cos(np.linspace(0, 2 * np.pi, 73)), np.sin(np.linspace(0, 2 * np.pi, 73))]
        if not world.path_free(ring):
            raise FlightPlanError(f"{scenario.file}: the {r:g} m loiter circle round the last goal "
                                  f"({at[0]:.0f}, {at[1]:.0f}) is not free: a plane cannot end its mission there")
    if final.end == "rtl" and np.hypot(*(at - here)) > AT_START_M and \
            not bool(world.segments_free(at[None], here[None])[0]):
        # RTL flies straight home; where that line is blocked, fly a planned way back first
        # (shorter than the whole flight in reverse, which is what a mission on its own would do).
        wanted.append((at, here, "return", queries[-1]))
    # Ends within the margin are planned from and to their entry points, and hopped to (an
    # arrival along the obstacle's edge, so that an overshoot runs past it, not into it)
    ends = [(hops.end(a), hops.arrival(b)) if hops is not None else (a, b) for a, b, _, _ in wanted]
    legs_scenario = dataclasses.replace(planning, queries=tuple(Query(tuple(a), tuple(b)) for a, b in ends))
    run = run_planner(legs_scenario, world, planner, None, seed, params, smoothing or SmoothOptions())
    margin_cost = _MarginCost(scenario, planning, bare, world, planner, seed, params, smoothing, margin) \
        if bare is not None else None
    legs: list[Leg] = []
    for (a, b, kind_, q), (ea, eb), result in zip(wanted, ends, run.results):
        if not result.found:
            what = {"transit": f"transit to query {q}'s start", "query": f"path for query {q}",
                    "return": "way back to the take-off point"}[kind_]
            closed = margin_cost.closed(q, a, b) if margin_cost is not None and kind_ == "query" else None
            if closed is not None:
                raise FlightPlanError(f"{scenario.file}: planner {planner} found no {what}: {closed}; or move "
                                      "the vehicle's ends, or use --margin", exit_code=3)
            raise FlightPlanError(f"{scenario.file}: planner {planner} found no {what}: {result.reason}")
        path = np.asarray(result.smoothed, float)
        head = [a] if np.hypot(*(ea - a)) > 1e-9 else []
        tail = [b] if np.hypot(*(eb - b)) > 1e-9 else []
        slow_from = None
        if tail and kind != "plane":
            path, slow_from = _approach(path)
            slow_from += len(head)
        legs.append(Leg(kind_, q, np.asarray([*head, *path, *tail], float), slow_from=slow_from))
    points = [here]
    for leg in legs:
        p = leg.path
        shared = np.hypot(*(p[0] - points[-1])) < 1e-6
        offset = len(points) - 1 if shared else len(points)  # (a leg starts where the last ended)
        leg.first = offset
        if leg.slow_from is not None:
            leg.slow_from += offset
        points.extend(p[1:] if shared else p)
        leg.last = len(points) - 1
    path = np.asarray(points, float)
    settings = _leg_speeds(legs, [leg_settings(planning, leg.query, options) for leg in legs])
    mission = _mission(planning, world, path, options, hold, settings)
    seqs = [int(s) for s in mission.point_seq if s >= 0]
    first_seq = seqs[0] if seqs else 0
    plan = FlightPlan(scenario, planning, world, legs, path, mission, margin, hold, first_seq, list(queries))
    if margin_cost is not None:
        plan.notes = margin_cost.detours(legs)
    plan.skipped_points = int(mission.profile.skipped) if mission.profile is not None else 0
    return plan


class _MarginCost:
    """The plan's own route for each query (the wingspan alone, as `mavplan plan` flies it), and
    what the flight's margin costs against it (mavplan.fly.margin_check)."""

    def __init__(self, scenario, planning, bare, world, planner, seed, params, smoothing, margin):
        self.scenario, self.bare, self.world, self.margin = scenario, bare, world, margin
        self.planning = dataclasses.replace(planning, vehicle=dataclasses.replace(
            planning.vehicle, wingspan=scenario.vehicle.wingspan))
        self.planner, self.seed, self.params, self.smoothing = planner, seed, params, smoothing
        self.routes: dict[int, np.ndarray | None] = {}

    def route(self, q: int) -> np.ndarray | None:
        """The plan's route for query ``q`` (None: it has none either)."""
        from mavplan.planning.pipeline import run_planner
        from mavplan.planning.smoothing.smooth import SmoothOptions

        if q not in self.routes:
            query = self.scenario.queries[q]
            legs = dataclasses.replace(self.planning, queries=(Query(tuple(query.start), tuple(query.goal)),))
            r = run_planner(legs, self.bare, self.planner, None, self.seed, self.params,
                            self.smoothing or SmoothOptions()).results[0]
            self.routes[q] = np.asarray(r.smoothed, float) if r.found else None
        return self.routes[q]

    def closed(self, q: int, a: np.ndarray, b: np.ndarray) -> str | None:
        from mavplan.fly.margin_check import closed_note, find_gap

        route = self.route(q)
        if route is None:
            return None
        return closed_note(self.scenario, q, self.margin, route, find_gap(self.scenario, self.bare, self.world, route))

    def detours(self, legs: list[Leg]) -> list[str]:
        from mavplan.fly.margin_check import LONGER_BY, detour_note, find_gap

        out = []
        for leg in legs:
            if leg.kind != "query":
                continue
            route = self.route(leg.query)
            if route is None or _length(leg.path) <= (1 + LONGER_BY) * _length(route):
                continue
            gap = find_gap(self.scenario, self.bare, self.world, route)
            note = detour_note(self.scenario, leg.query, self.margin, leg.path, route, gap)
            if note:
                out.append(note)
        return out


def _length(path: np.ndarray) -> float:
    return float(np.sum(np.hypot(*np.diff(np.asarray(path, float), axis=0).T))) if len(path) > 1 else 0.0


def _approach(path: np.ndarray) -> tuple[np.ndarray, int]:
    """``path`` (ending at a hop's start) with a point HOP_APPROACH_M before its end, on its
    last segment (where that is longer), and that point's index: where the slow approach begins."""
    path = np.asarray(path, float)
    if len(path) < 2:
        return path, len(path) - 1
    end, before = path[-1], path[-2]
    length = float(np.hypot(*(end - before)))
    if length <= HOP_APPROACH_M + 1.0:  # short: slow from the corner before it
        return path, len(path) - 2
    w = end + (before - end) * (HOP_APPROACH_M / length)
    return np.concatenate([path[:-1], w[None], path[-1:]]), len(path) - 1


def _leg_speeds(legs: list[Leg], settings: list) -> list:
    """(first path index, LegSettings) for the mission: each leg's own (a transit has those of
    the query it leads to), and HOP_SPEED on the way to each point after where a leg's slow
    approach begins, up to its goal. (A point's speed is the one it is flown to at: the mission
    changes speed before its waypoint. The goal is the next leg's first point when they share
    it: it is flown to slowly too, and the next leg's own speed comes after it.)"""
    out = []
    for k, (leg, own) in enumerate(zip(legs, settings)):
        start = 0 if k == 0 else leg.first
        previous = legs[k - 1] if k else None
        if previous is not None and previous.slow_from is not None and previous.last == leg.first:
            out.append((start, dataclasses.replace(own, speed=min(own.speed, HOP_SPEED))))
            start += 1
        out.append((start, own))
        if leg.slow_from is not None:
            out.append((leg.slow_from + 1, dataclasses.replace(own, speed=min(own.speed, HOP_SPEED))))
    # a later entry at the same index wins: a leg whose slow approach begins at the goal it
    # shares with the leg before starts slowly at once
    merged: dict[int, object] = {}
    for first, leg_setting in out:
        merged[first] = leg_setting
    return sorted(merged.items(), key=lambda kv: kv[0])


def _mission(scenario: Scenario, world: World, path: np.ndarray, options: MissionOptions, hold: float,
             legs) -> Mission:
    from mavplan.mission.builder import build_mission

    return hold_corners(build_mission(scenario, path, options, world=world, legs=legs), path, hold)


def hold_corners(mission: Mission, path: np.ndarray, hold: float) -> Mission:
    """The mission with a stop of ``hold`` seconds at every corner of ``path`` sharper than
    CORNER_DEG: a hold time makes ArduCopter and PX4 come to rest on the waypoint instead of
    rounding the corner towards the obstacle it turns round."""
    if hold <= 0:
        return mission
    turns = corner_turns(path)
    items = mission.mission
    for i, turn in enumerate(turns):
        k = int(mission.point_seq[i])
        if turn > math.radians(CORNER_DEG) and k >= 0 and items[k].command == MAV.MAV_CMD_NAV_WAYPOINT:
            items[k] = items[k].replace(param1=max(float(hold), items[k].param1), param2=CORNER_ACCEPT_M)
    # the fly-back for RTL (when there is one) passes the same corners the other way
    last = int(mission.point_seq[len(path) - 1])
    back = [k for k in range(last + 1, len(items)) if items[k].command == MAV.MAV_CMD_NAV_WAYPOINT]
    for j, k in enumerate(back):
        i = len(path) - 2 - j
        if 0 < i < len(path) - 1 and turns[i] > math.radians(CORNER_DEG):
            items[k] = items[k].replace(param1=max(float(hold), items[k].param1), param2=CORNER_ACCEPT_M)
    return mission


def corner_turns(path: np.ndarray) -> np.ndarray:
    """Heading change at each point of the path (radians; 0 at both ends)."""
    out = np.zeros(len(path))
    if len(path) < 3:
        return out
    d1 = path[1:-1] - path[:-2]
    d2 = path[2:] - path[1:-1]
    a = np.arctan2(d1[:, 1], d1[:, 0])
    b = np.arctan2(d2[:, 1], d2[:, 0])
    out[1:-1] = np.abs((b - a + np.pi) % (2 * np.pi) - np.pi)
    return out


__all__ = ["plan_flight", "Hops", "corner_turns", "hold_corners", "DEFAULT_MARGINS"]
