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
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from mavplan.errors import MavplanError
from mavplan.mission import MAV, Mission, MissionOptions
from mavplan.scenario import Query, Scenario
from mavplan.world import World

AT_START_M = 3.0  # a vehicle this close to the start flies the query from where it stands
CORNER_DEG = 2.0  # turns sharper than this get a stop: a run of gentle turns round a grown corner adds up
# Tracking margins beyond the wingspan, from the flights measured on SITL (docs/flying.md):
# ArduCopter strays at most 0.43 m from legs it flies between stops (0.04 m beside obstacles);
# PX4 SIH overshoots its stops and comes into the next leg off the line, by up to 1 m at 5 m/s;
# ArduPlane cuts its planned arcs by up to 1.2 m. The paper scenario's query 1 ends 0.83 m from
# its grown obstacle, which caps any margin there below that.
DEFAULT_MARGINS = {("ardupilot", "copter"): 0.25, ("px4", "copter"): 0.75, ("generic", "copter"): 0.75,
                   ("ardupilot", "plane"): 5.0, ("px4", "plane"): 5.0, ("generic", "plane"): 5.0}
# PX4 multicopters fly missions at most this fast (DO_CHANGE_SPEED): slower, they overshoot a
# corner stop less, and come into the next leg nearer its line.
PX4_COPTER_MAX_SPEED = 3.0
DEFAULT_CORNER_HOLD_S = 1.0
# Acceptance radius at a corner stop (NAV_WAYPOINT param2): PX4 switches to the next waypoint,
# and starts rounding the corner, once within it (its default, NAV_ACC_RAD, is 2 m);
# ArduCopter ignores it and stops on the point.
CORNER_ACCEPT_M = 0.3
PLANE_TAKEOFF_ALT_M = 30.0  # a plane's NAV_TAKEOFF goes this high; it climbs on to the cruise altitude en route
PLANE_TAKEOFF_PITCH_DEG = 15.0  # NAV_TAKEOFF param1, the minimum pitch (ArduPlane)
PLANE_CLIMB_OUT = 3.0  # waypoints within this many turn radii of the take-off point are left out


class FlightPlanError(MavplanError):
    """The flight cannot be planned from where the vehicle is (exit code 2; 3 when no path)."""


@dataclass
class Leg:
    kind: str  # "transit" | "query" | "return"
    query: int  # the query it leads to or is
    path: np.ndarray  # local metres
    first: int = 0  # index of its first point in the flight path
    last: int = 0  # index of its last point


@dataclass
class FlightPlan:
    scenario: Scenario  # as given: its wingspan is what the report holds the flight to
    planning_scenario: Scenario  # wingspan grown by the margin: what the paths were planned with
    world: World
    legs: list[Leg]
    path: np.ndarray  # the whole flight, local metres, from the take-off point
    mission: Mission
    margin: float
    corner_hold_s: float
    first_waypoint_seq: int  # mission seq of path point 0
    queries: list[int] = field(default_factory=list)
    skipped_points: int = 0  # leading path points a plane does not fly to (its climb-out)

    def seq_of_point(self, i: int) -> int:
        return self.first_waypoint_seq + i


def vehicle_xy(scenario: Scenario, lat: float, lon: float) -> np.ndarray:
    return np.asarray(scenario.frame.to_local(lat, lon), float).reshape(2)


def start_as_home(scenario: Scenario, query: Query) -> str:
    lat, lon = scenario.frame.to_geodetic(np.asarray(query.start, float))
    return f"{float(lat):.7f},{float(lon):.7f},{scenario.origin.alt:g}"


def plan_flight(scenario: Scenario, planner: str, queries: list[int], here_xy: np.ndarray, autopilot: str,
                options: MissionOptions = MissionOptions(), margin: float | None = None,
                corner_hold_s: float | None = None, plane: bool = False, seed: int = 0,
                params: dict | None = None, smoothing=None) -> FlightPlan:
    """Plan transits and queries from ``here_xy`` (the vehicle, local metres) and build the mission."""
    from mavplan.pipeline import run_planner
    from mavplan.smoothing import SmoothOptions

    frame_kind = "plane" if plane else "copter"
    if plane:
        # A plane cannot stop at a corner: plan arcs it can fly at its speed with a 45 degree bank
        # (r = v^2 / (g tan 45)), and leave the airspeed to the autopilot (AIRSPEED_CRUISE):
        # a DO_CHANGE_SPEED of the scenario's ground speed would set ArduPlane's minimum ground speed.
        from mavplan.smoothing import SmoothOptions as _Smooth

        radius = plane_turn_radius(scenario.vehicle.speed)
        if smoothing is None:
            smoothing = _Smooth(turn_radius=radius)
        # ... and end circling the last goal (a plane cannot hover, and RTL would fly straight
        # home across whatever is in the way); the circle is checked to be free below.
        end = "loiter" if options.end in ("rtl", "none") else options.end
        options = dataclasses.replace(options, speed_item=False, end=end,
                                      loiter_radius=options.loiter_radius or round(1.5 * radius, 1))
    margin = DEFAULT_MARGINS[(autopilot, frame_kind)] if margin is None else margin
    hold = (0.0 if plane else DEFAULT_CORNER_HOLD_S) if corner_hold_s is None else corner_hold_s
    speed = scenario.vehicle.speed
    if autopilot == "px4" and not plane:
        speed = min(speed, PX4_COPTER_MAX_SPEED)
    vehicle = dataclasses.replace(scenario.vehicle, autopilot=autopilot, speed=speed,
                                  wingspan=scenario.vehicle.wingspan + margin)
    planning = dataclasses.replace(scenario, vehicle=vehicle)
    world = World.from_scenario(planning)
    here = np.asarray(here_xy, float).reshape(2)
    first = scenario.queries[queries[0]]
    if not bool(world.points_free(here[None])[0]):
        home = start_as_home(scenario, first)
        raise FlightPlanError(
            f"{scenario.file}: the vehicle stands at ({here[0]:.1f}, {here[1]:.1f}) m, outside the free space "
            f"(obstacles grown by the wingspan {scenario.vehicle.wingspan:g} m plus a {margin:g} m tracking margin, "
            f"and the area): move it to query {queries[0]}'s start, {home} (for SITL: --home {home},0)")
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
    if options.end == "loiter":
        r = options.loiter_radius
        ring = at + r * np.c_[np.cos(np.linspace(0, 2 * np.pi, 73)), np.sin(np.linspace(0, 2 * np.pi, 73))]
        if not world.path_free(ring):
            raise FlightPlanError(f"{scenario.file}: the {r:g} m loiter circle round the last goal "
                                  f"({at[0]:.0f}, {at[1]:.0f}) is not free: a plane cannot end its mission there")
    if options.end == "rtl" and np.hypot(*(at - here)) > AT_START_M and \
            not bool(world.segments_free(at[None], here[None])[0]):
        # RTL flies straight home; where that line is blocked, fly a planned way back first
        # (shorter than the whole flight in reverse, which is what a mission on its own would do).
        wanted.append((at, here, "return", queries[-1]))
    legs_scenario = dataclasses.replace(planning, queries=tuple(Query(tuple(a), tuple(b)) for a, b, _, _ in wanted))
    run = run_planner(legs_scenario, world, planner, None, seed, params, smoothing or SmoothOptions())
    legs: list[Leg] = []
    for (a, b, kind, q), result in zip(wanted, run.results):
        if not result.found:
            what = {"transit": f"transit to query {q}'s start", "query": f"path for query {q}",
                    "return": "way back to the take-off point"}[kind]
            raise FlightPlanError(f"{scenario.file}: planner {planner} found no {what}: {result.reason}")
        legs.append(Leg(kind, q, np.asarray(result.smoothed, float)))
    points = [here]
    for leg in legs:
        p = leg.path
        if np.hypot(*(p[0] - points[-1])) < 1e-6:
            leg.first = len(points) - 1  # it starts where the previous leg ended
            p = p[1:]
        else:
            leg.first = len(points)
        points.extend(p)
        leg.last = len(points) - 1
    path = np.asarray(points, float)
    mission = _mission(planning, world, path, options, hold)
    first_seq = next(i for i, it in enumerate(mission.mission) if it.command == MAV.MAV_CMD_NAV_WAYPOINT
                     and not (mission.has_home_item and i == 0))
    skipped = 0
    if plane:
        mission, first_seq, skipped = _plane_departure(mission, path, first_seq, plane_turn_radius(
            scenario.vehicle.speed))
    plan = FlightPlan(scenario, planning, world, legs, path, mission, margin, hold, first_seq, list(queries))
    plan.skipped_points = skipped
    return plan


def _plane_departure(mission: Mission, path: np.ndarray, first_seq: int, radius: float):
    """A plane climbs out straight ahead from its take-off, so waypoints it would have to turn
    back for - the take-off point itself and any within ``PLANE_CLIMB_OUT`` turn radii of it -
    are left out, and the take-off goes only to ``PLANE_TAKEOFF_ALT_M`` (the climb continues on
    the way to the first waypoint kept). The climb-out is straight along the vehicle's heading:
    point it along the first leg (SITL: the fourth value of --home)."""
    items = list(mission.mission)
    takeoff = next(i for i, it in enumerate(items) if it.command == MAV.MAV_CMD_NAV_TAKEOFF)
    items[takeoff] = items[takeoff].replace(param1=PLANE_TAKEOFF_PITCH_DEG,
                                            z=min(items[takeoff].z, PLANE_TAKEOFF_ALT_M))
    reach = PLANE_CLIMB_OUT * radius
    skip = 0
    while skip < len(path) - 1 and np.hypot(*(path[skip] - path[0])) < reach:
        skip += 1
    drop = set(range(first_seq, first_seq + skip))
    planned = [it for i, it in enumerate(items) if i not in drop][1 if mission.has_home_item else 0:]
    out = Mission.assemble(mission.autopilot, mission.home, planned, mission.fence, mission.rally,
                           cruise_speed=mission.cruise_speed, hover_speed=mission.hover_speed,
                           vehicle_type=mission.vehicle_type)
    return out, first_seq - skip, skip  # point i (i >= skip) is item first_seq - skip + i


def _mission(scenario: Scenario, world: World, path: np.ndarray, options: MissionOptions, hold: float) -> Mission:
    from mavplan.mission import build_mission

    mission = build_mission(scenario, path, options, world=world)
    if hold <= 0:
        return mission
    # Stop at every corner: a hold time makes ArduCopter and PX4 come to rest on the waypoint
    # instead of rounding the corner towards the obstacle it turns round.
    turns = corner_turns(path)
    items = mission.mission
    first = next(i for i, it in enumerate(items) if it.command == MAV.MAV_CMD_NAV_WAYPOINT
                 and not (mission.has_home_item and i == 0))
    for i, turn in enumerate(turns):
        if turn > math.radians(CORNER_DEG):
            k = first + i
            items[k] = items[k].replace(param1=float(hold), param2=CORNER_ACCEPT_M)
    # the fly-back for RTL (when there is one) passes the same corners the other way
    back = [k for k in range(first + len(path), len(items)) if items[k].command == MAV.MAV_CMD_NAV_WAYPOINT]
    for j, k in enumerate(back):
        i = len(path) - 2 - j
        if 0 < i < len(path) - 1 and turns[i] > math.radians(CORNER_DEG):
            items[k] = items[k].replace(param1=float(hold), param2=CORNER_ACCEPT_M)
    return mission


def plane_turn_radius(speed: float, bank_deg: float = 45.0) -> float:
    """The tightest turn a plane flies at ``speed`` (m/s) and ``bank_deg``: v^2 / (g tan(bank))."""
    return speed ** 2 / (9.81 * math.tan(math.radians(bank_deg)))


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


__all__ = ["plan_flight", "FlightPlan", "Leg", "FlightPlanError", "vehicle_xy", "start_as_home", "corner_turns",
           "DEFAULT_MARGINS", "AT_START_M"]
