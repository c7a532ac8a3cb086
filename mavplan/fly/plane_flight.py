"""The flight plan of a plane (the plane branch of mavplan.fly.plan.plan_flight).

Planned for what ArduPlane will fly (mavplan.fly.plane): arcs of 1.3 L1 at the airspeed the
mission commands, obstacles grown by the wingspan and a tracking margin of a fifth of L1, arc
waypoints accepted one L1 distance early. Where the vehicle's own NAVL1_PERIOD gives no plan
(its turns too wide for the map), the plan is made again for NAVL1_PERIOD 10, which `fly`
then sets.

The flight: a straight climb-out along the heading the vehicle has (ArduPlane climbs on its
launch heading), refused with the heading to use where that line is not free; then every leg
from where the last left the plane (mavplan.fly.plane_route), each start and goal passed on a
heading from which the next leg and the end can be flown (mavplan.fly.plane_legs; first as each
leg's own path arrives, then searched), and the end (mavplan.fly.plane_end).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from mavplan.fly.plane import ARC_STEP_DEG, TAKEOFF_REACH_M, TIGHT_PERIOD, PlaneGuidance
from mavplan.fly.plane_end import EndError, choose_end
from mavplan.fly.plane_legs import HEADINGS, NEAR_M, RouteError, SearchBudget, plan_route
from mavplan.fly.plane_route import Router, bearing_of, heading_vector
from mavplan.dialect import MAV
from mavplan.mission.options import MissionOptions
from mavplan.scenario.model import Scenario
from mavplan.world.free_space import World

JUNCTION_ACCEPT_M = 1.0
CLIMB_YAW_WITHIN = 10  # a suggested yaw may differ from the first leg's bearing by this many degrees


def plan_plane(scenario: Scenario, planner: str, queries: list[int], here_xy, autopilot: str,
               options: MissionOptions, margin: float | None, seed: int, params, vehicle_params: dict | None,
               heading_deg: float | None):
    """The FlightPlan of a plane flying ``queries`` from ``here_xy`` (local metres), where it
    stands heading ``heading_deg`` (None: along its first leg); ``vehicle_params`` as read
    from the vehicle (mavplan.fly.params)."""
    from mavplan.fly.flight_plan import FlightPlanError
    from mavplan.scenario.legs import leg_settings

    speed = max(leg_settings(scenario, q, options).speed for q in queries)
    amsl = scenario.origin.alt + min(scenario.cruise_altitude(q) for q in queries)
    guidance = PlaneGuidance.from_params(vehicle_params or {}, speed, amsl)
    periods = [guidance]
    if guidance.period > TIGHT_PERIOD and margin is None:
        periods.append(guidance.with_period(
            TIGHT_PERIOD, f"with NAVL1_PERIOD {guidance.period:g} no plan fits the map (L1 {guidance.l1:.0f} m, arcs of "
                          f"{guidance.turn_radius:.0f} m)"))
    # each leg arriving as its own path does first; then with the arrival headings searched
    # (mavplan.fly.plane_legs), the tighter turns first: they leave more ways round
    attempts = [(g, False) for g in periods] + [(g, True) for g in reversed(periods)]
    error, searched = None, False
    budget = SearchBudget()  # shared: a map with no flyable route is refused in seconds
    for g, search in attempts:
        if search and budget.spent:
            break
        try:
            return _plan_with(scenario, planner, queries, np.asarray(here_xy, float).reshape(2), autopilot, options,
                              margin, seed, params, g, heading_deg, search, budget)
        except (FlightPlanError, EndError) as exc:
            if error is None or (search and not searched):  # the tightest turns' own reason
                error, searched = exc, search
    if isinstance(error, EndError):
        raise FlightPlanError(f"{scenario.file}: {error}")
    raise error  # type: ignore[misc]


def _plan_with(scenario, planner, queries, here, autopilot, options, margin, seed, params, g: PlaneGuidance,
               heading_deg, search: bool, budget: SearchBudget):
    from mavplan.fly.flight_plan import AT_START_M, FlightPlan, FlightPlanError, Leg, start_as_home
    from mavplan.scenario.legs import leg_settings
    from mavplan.mission.builder import build_mission
    from mavplan.planning.smoothing.smooth import SmoothOptions

    margin = g.margin if margin is None else margin
    radius = g.turn_radius
    vehicle = dataclasses.replace(scenario.vehicle, type="plane", autopilot=autopilot, speed=g.airspeed,
                                  max_bank_deg=g.equivalent_bank_deg, wingspan=scenario.vehicle.wingspan + margin)
    planning = dataclasses.replace(scenario, vehicle=vehicle)
    altitude = min(planning.cruise_altitude(q) for q in queries)
    world = World.from_scenario(planning, altitude=altitude)
    smoothing = SmoothOptions(turn_radius=radius, arc_step_deg=ARC_STEP_DEG)
    router = Router(planning, world, planner, seed, params, smoothing)
    first = scenario.queries[queries[0]]
    start0 = np.asarray(first.start, float)
    climb = TAKEOFF_REACH_M + radius

    def suggestion() -> str:
        """query 0's start as SITL's --home, facing along its first leg."""
        path = router.path(start0, np.asarray(first.goal, float))
        yaw = bearing_of(path[1] - path[0]) if path is not None and len(path) > 1 else 0.0
        whole = climb_yaw(world, start0, yaw, climb)
        return f"{start_as_home(scenario, first)},{yaw if whole is None else whole:.0f}"

    if not bool(world.points_free(here[None])[0]):
        home = suggestion()
        raise FlightPlanError(
            f"{scenario.file}: the vehicle stands at ({here[0]:.1f}, {here[1]:.1f}) m, outside the free space "
            f"(obstacles grown by the wingspan {scenario.vehicle.wingspan:g} m and the margin {margin:.1f} m, and the "
            f"area): move it to query {queries[0]}'s start, facing along its first leg (for SITL: --home {home})")
    if heading_deg is None:  # no heading known: climb out along the first leg
        target = start0 if np.hypot(*(start0 - here)) > AT_START_M else np.asarray(first.goal, float)
        path = router.path(here, target)
        heading_deg = bearing_of(path[1] - path[0]) if path is not None and len(path) > 1 else 0.0
    d = heading_vector(heading_deg)
    climb_end = here + d * climb
    if not bool(world.segments_free(here[None], climb_end[None])[0]):
        raise FlightPlanError(f"{scenario.file}: {_heading_advice(router, here, start0, first, heading_deg, climb, scenario)}")

    # the legs, each from where the last left the plane
    wanted: list[tuple[np.ndarray, str, int]] = []
    at = here
    for q in queries:
        start, goal = np.asarray(scenario.queries[q].start, float), np.asarray(scenario.queries[q].goal, float)
        if not (q == queries[0] and np.hypot(*(start - at)) <= AT_START_M):
            wanted.append((start, "transit", q))
        wanted.append((goal, "query", q))
        at = goal
    last_q = queries[-1]
    own = scenario.queries[last_q].mission
    explicit = options.end or own.end or scenario.mission.end
    wanted_end = "land" if explicit == "land" else "loiter"
    explicit_radius = own.loiter_radius or options.loiter_radius or scenario.mission.loiter_radius or None

    end_errors: list[EndError] = []

    def finish(p: np.ndarray, heading: np.ndarray):
        """The end for the last goal reached flying ``heading``; None (its error kept) where none fits."""
        try:
            return choose_end(router, p, heading, g, wanted_end, explicit_radius, explicit in ("loiter", "land"))
        except EndError as exc:
            end_errors.append(exc)
            return None

    # the arrival heading at each point is chosen for the leg after it (mavplan.fly.plane_legs)
    try:
        ways, end = plan_route(router, climb_end, d, [t for t, _, _ in wanted], radius, finish, search, budget)
    except RouteError as exc:
        if exc.leg == len(wanted) and end_errors:
            raise end_errors[0]
        raise FlightPlanError(f"{scenario.file}: {_route_refusal(exc, wanted, planner, radius, search)}") from None
    legs: list[Leg] = []
    passed_off: list[str] = []
    for k, ((point, kind, q), way) in enumerate(zip(wanted, ways)):
        legs.append(Leg(kind, q, np.vstack([here[None], way]) if k == 0 else way))
        legs[-1].passed_m = miss = float(np.hypot(*(way[-1] - point)))
        if miss > 1e-6:
            passed_off.append(f"query {q}'s {'start' if kind == 'transit' else 'goal'} ({point[0]:.0f}, "
                              f"{point[1]:.0f}) is passed {miss:.1f} m from it, at ({way[-1][0]:.1f}, "
                              f"{way[-1][1]:.1f}): no way through it exactly keeps a plane turning at {radius:.0f} m "
                              f"clear")
    pose_p = ways[-1][-1]
    if len(end.way):
        legs.append(Leg("end", last_q, np.vstack([pose_p, end.way])))
    points = [legs[0].path[0]]
    for leg in legs:
        leg.first = len(points) - 1
        points.extend(leg.path[1:])
        leg.last = len(points) - 1
    path = np.asarray(points, float)
    opts = dataclasses.replace(options, speed_item=True, end=end.kind)
    settings = []
    for leg in legs:
        s = leg_settings(planning, leg.query, opts)
        settings.append((0 if not settings else leg.first, dataclasses.replace(s, speed=g.airspeed)))
    if end.kind == "loiter":
        i, s = settings[-1]
        settings[-1] = (i, dataclasses.replace(s, end="loiter", loiter_radius=end.radius,
                                               loiter_center=tuple(map(float, end.centre)), loiter_flown=end.flown))
    mission = build_mission(planning, path, opts, world=world, legs=settings)
    junctions = {0, 1} | {leg.last for leg in legs}
    _accept_early(mission, path, junctions, g)
    seqs = [int(s) for s in mission.point_seq if s >= 0]
    plan = FlightPlan(scenario, planning, world, legs, path, mission, margin, 0.0, seqs[0] if seqs else 0,
                      list(queries))
    plan.skipped_points = int(mission.profile.skipped) if mission.profile is not None else 0
    plan.notes.extend(passed_off)
    plan.guidance, plan.end, plan.heading_deg = g, end, heading_deg
    plan.expected_path = np.vstack([path, _end_line(path[-1], end)])
    return plan


def _route_refusal(exc: RouteError, wanted, planner: str, radius: float, search: bool) -> str:
    """Why no route: the point no flyable way arrives at, and whether the search was cut short."""
    point, kind, q = wanted[exc.leg]
    what = f"query {q}'s start" if kind == "transit" else f"query {q}'s goal"
    before = "the take-off" if exc.leg == 0 else (
        f"query {wanted[exc.leg - 1][2]}'s {'start' if wanted[exc.leg - 1][1] == 'transit' else 'goal'}")
    how = (f"on any of {HEADINGS} headings, through it or within {NEAR_M:g} m of it" if search
           else "as its planned path does")
    msg = (f"planner {planner}: no way into {what} ({point[0]:.0f}, {point[1]:.0f}) that a plane turning at "
           f"{radius:.0f} m can fly from where it passes {before}, arriving {how}, clear of the obstacles (grown by "
           f"the wingspan and margin) and in the area")
    if exc.spent:
        msg += f" (the search stopped after {exc.used} ways and paths tried)"
    return msg


def _end_line(p: np.ndarray, end) -> np.ndarray:
    """What the end flies after the path: the loiter's circle (at the middle of the radii it is
    flown at, from where the path joins it), or the landing's roll-out."""
    if end.kind == "land":
        return np.asarray([end.rollout_end], float)
    c = np.asarray(end.centre, float)
    r = 0.5 * (end.flown[0] + end.flown[1])
    a0 = float(np.arctan2(*(p - c)[::-1]))
    a = a0 + np.sign(-end.radius) * np.linspace(0, 2 * np.pi, 73)  # param3 > 0: clockwise
    return c + r * np.c_[np.cos(a), np.sin(a)]


def _accept_early(mission, path: np.ndarray, junctions: set[int], g: PlaneGuidance) -> None:
    """Arc waypoints get NAV_WAYPOINT param2 = one L1 distance: ArduPlane then steers along the
    arc ahead instead of lagging outside it (mavplan.fly.plane). Not a turn's first point after
    a straight longer than L1 (there the plane would cut inside the turn), nor the points the
    plane must pass (the end of the climb-out, starts, goals): those get 1 m, so that ArduPlane
    counts them reached where it crosses the line through them square to its leg."""
    items = mission.mission
    legs_before = np.r_[np.inf, np.hypot(*np.diff(path, axis=0).T)]
    for i, seq in enumerate(mission.point_seq):
        seq = int(seq)
        if seq < 0 or items[seq].command != MAV.MAV_CMD_NAV_WAYPOINT or items[seq].param2 != 0:
            continue
        if i in junctions:
            # passed, not cut: ArduPlane's own acceptance grows with the turn to the next item
            # (min(WP_RADIUS, L1) at 90 degrees: 47 m early, before a loiter beside the goal)
            items[seq] = items[seq].replace(param2=JUNCTION_ACCEPT_M)
        elif legs_before[i] <= g.l1:
            items[seq] = items[seq].replace(param2=g.accept_m)


def climb_yaw(world, here: np.ndarray, bearing: float, climb: float, within: int = CLIMB_YAW_WITHIN) -> int | None:
    """The whole-degree heading nearest ``bearing`` (within ``within`` degrees) whose straight
    climb-out is free, and stays free half a degree either side (a yaw given to SITL in whole
    degrees, and the heading it reports, are that close); None where none is."""
    base = int(round(bearing))
    for yaw in sorted(range(base - within, base + within + 1), key=lambda y: (abs(y - bearing), y)):
        ends = here + np.asarray([heading_vector(yaw + e) for e in (-0.5, 0.0, 0.5)]) * climb
        if bool(world.segments_free(np.repeat(here[None], 3, axis=0), ends).all()):
            return yaw % 360
    return None


def _heading_advice(router: Router, here, start0, first, heading_deg: float, climb: float, scenario) -> str:
    """Why the climb-out along the vehicle's heading is refused, and the heading to use."""
    world = router.world
    target = start0 if np.hypot(*(start0 - here)) > 3.0 else np.asarray(first.goal, float)
    path = router.path(here, target)
    msg = (f"the vehicle heads {heading_deg:.0f} degrees, and a plane climbs out straight ahead for {climb:.0f} m: "
           "that line leaves the free space")
    if path is not None and len(path) > 1:
        leg = bearing_of(path[1] - path[0])
        yaw = climb_yaw(world, here, leg, climb)
        lat, lon = scenario.frame.to_geodetic(here)
        if yaw is not None:
            along = "along its first leg" if abs((yaw - leg + 180) % 360 - 180) < 0.5 else \
                f"the nearest its first leg ({leg:.1f} degrees) with a free climb-out"
            return msg + (f"; turn it to {yaw:.0f} degrees, {along} (for SITL: --home "
                          f"{float(lat):.7f},{float(lon):.7f},{scenario.origin.alt:g},{yaw:.0f})")
    return msg + "; no heading along its first leg has a free climb-out either: move the vehicle"


__all__ = ["plan_plane"]
