"""A mission built from a planned path: the flight items for the vehicle type, the fence
fitted round what it flies, the rally points, and every check an autopilot would make."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from mavplan.autopilots import autopilot as autopilot_rules
from mavplan.frame import GeoPoint
from mavplan.mission.checks import check_mission
from mavplan.mission.fence_items import fence_items
from mavplan.mission.model import ALT_FRAMES, Mission, MissionError, MissionItem
from mavplan.mission.options import Limits, MissionOptions
from mavplan.mission.rally import build_rally

if TYPE_CHECKING:  # pragma: no cover - typing only
    from mavplan.scenario.model import Scenario
    from mavplan.world.free_space import World


def build_mission(scenario: Scenario, path_xy: np.ndarray, options: MissionOptions = MissionOptions(),
                  world: "World | None" = None, query: int | None = None,
                  legs: Sequence[tuple[int, Any]] | None = None, check_flight: bool = True) -> Mission:
    """Mission, fence and rally for a smoothed path (local metres), checked against the limits.

    Home is the path's first point. The waypoints fly with the settings of ``query``
    (mavplan.scenario.legs: its altitude, speed, hold, acceptance radius, yaw and end), or, for a path
    made of several legs (`mavplan fly`), with ``legs``: (first path index, LegSettings) pairs.
    ``world`` (built from the scenario at the query's altitude when not given) supplies free
    space, the obstacles that block there (only those are fenced) and the ones flown over;
    ``check_flight`` checks that what the vehicle flies beyond the path - a plane's climb-out
    and its loiter circle, the way home - is free, and that no climb or descent passes too low
    over an obstacle (mavplan.planning.profile); off only for the size checks that commands make before
    planning.
    """
    from mavplan.mission.flight_items import flight_items
    from mavplan.scenario.legs import leg_settings
    from mavplan.planning.profile import vertical_profile
    from mavplan.scenario.vehicles import MAV_TYPES

    where = f"{scenario.file}: mission"
    path = _check_path(path_xy, where)
    frame = ALT_FRAMES[options.alt_frame]
    vehicle = scenario.vehicle
    autopilot = vehicle.autopilot
    rules = autopilot_rules(autopilot)
    if not rules.terrain_frames and options.alt_frame == "terrain":
        raise MissionError(where, f"{rules.title} does not accept terrain-relative mission items "
                                  "(MAV_MISSION_UNSUPPORTED_FRAME); use --alt-frame relative or amsl")
    legs = list(legs) if legs else [(0, leg_settings(scenario, query, options))]
    starts = np.array([first for first, _ in legs], int)
    point_legs = [legs[k][1] for k in np.searchsorted(starts, np.arange(len(path)), side="right") - 1]
    last = point_legs[-1]
    if last.end == "none" and vehicle.is_plane:
        raise MissionError(where, f"a {vehicle.type} cannot stop at its last waypoint (ArduPlane returns home when "
                                  "its mission ends): end with loiter, land or rtl")
    if world is None:
        world = _world(scenario, None, min(leg.altitude for _, leg in legs))
    from mavplan.mission.plane_ends import settle_default_end

    settled, end_note = settle_default_end(world, path, last, vehicle) if check_flight else (last, None)
    if settled is not last:
        point_legs = [settled if leg is last else leg for leg in point_legs]
        last = settled
    lat, lon = scenario.frame.to_geodetic(path)
    lat, lon = np.atleast_1d(lat), np.atleast_1d(lon)
    # Home is where the vehicle arms: the take-off point, on ground at the origin's altitude
    # (the flat-ground assumption behind a fixed flight altitude).
    home = GeoPoint(float(lat[0]), float(lon[0]), scenario.origin.alt)
    offset = home.alt if options.alt_frame == "amsl" else 0.0
    ground = home.alt if options.alt_frame == "amsl" else 0.0
    point_alt = np.array([leg.altitude for leg in point_legs], float)
    profile = vertical_profile(vehicle, point_alt, path, last.end)
    if vehicle.type == "plane":
        t_lat, t_lon = scenario.frame.to_geodetic(np.asarray(profile.takeoff_xy, float))
        profile.takeoff_latlon = (float(t_lat), float(t_lon))
        w_lat, w_lon = scenario.frame.to_geodetic(profile.waypoints)
        profile.waypoint_latlon = np.c_[np.atleast_1d(w_lat), np.atleast_1d(w_lon)]
    rtl_back = last.end == "rtl" and len(path) > 1 and check_flight and \
        not _straight_return_free(scenario, world, path)
    if check_flight:
        check_flown(scenario, world, path, profile, last, where)
    built = flight_items(vehicle.type, autopilot, frame, lat, lon, path, point_legs, offset, ground,
                         profile, options.speed_item, rtl_back, where)
    if last.end == "loiter" and last.loiter_center is not None and built.items:
        c_lat, c_lon = scenario.frame.to_geodetic(np.asarray(last.loiter_center, float))
        built.items[-1] = built.items[-1].replace(x=float(c_lat), y=float(c_lon))

    limits = options.limits(autopilot)
    route_path = profile.track if vehicle.type == "plane" else path
    fitted = fit_mission_fence(scenario, route_path, options, limits, world, where, end=last.end,
                               loiter=_loiter_ring(path, last, vehicle))
    fence = fence_items(scenario, fitted)
    rally = build_rally(scenario)
    mission = Mission.assemble(autopilot, home, built.items, fence, rally, cruise_speed=float(point_legs[0].speed),
                               hover_speed=float(point_legs[0].speed), vehicle_type=MAV_TYPES[vehicle.type])
    mission.fence_report = fitted
    mission.end_note = end_note
    mission.fence_margin = float(fitted.margin) if fitted is not None else None
    offset_seq = 1 if mission.has_home_item else 0
    mission.point_seq = np.where(built.point_item >= 0, built.point_item + offset_seq, -1)
    mission.profile = profile
    check_mission(mission, limits, where)
    return mission


def _loiter_ring(path: np.ndarray, leg, vehicle) -> np.ndarray | None:
    """The circle a vehicle ending with a loiter flies round the goal, or round the centre the
    flight planner placed it at (None: no loiter, or the autopilot's own radius, which mavplan
    cannot know). Where the radii it is flown between are known, both circles (one line from
    the outer to the inner, which lies between them)."""
    if leg.end != "loiter" or not leg.loiter_radius:
        return None
    t = np.linspace(0.0, 2 * np.pi, 73)
    circle = np.c_[np.cos(t), np.sin(t)]
    centre = path[-1] if leg.loiter_center is None else np.asarray(leg.loiter_center, float)
    if leg.loiter_flown is None:
        return centre + abs(leg.loiter_radius) * circle
    inner, outer = leg.loiter_flown
    return np.vstack([centre + outer * circle, centre + inner * circle])


def _check_turns(vehicle, profile, last, where: str) -> None:
    """A plane or VTOL cannot turn tighter than its turn radius at the leg's speed: a mission
    that asks it to is refused (it would overshoot the corner, towards whatever is there)."""
    from mavplan.humanize import metres, number, point
    from mavplan.scenario.vehicles import flyable_radius

    need = vehicle.turn_radius(last.speed) or 0.0
    flown = profile.track if vehicle.type == "plane" else profile.waypoints
    radius, corner = flyable_radius(flown)
    if radius < need * (1 - 1e-3):  # a millimetre a metre: rounding, a start a few mm from the query's
        raise MissionError(where, f"the path turns near {point(corner)} with a radius of "
                                  f"{metres(radius)}, tighter than the {metres(need)} a {vehicle.type} turns at "
                                  f"{number(last.speed)} m/s with a {vehicle.max_bank_deg:g} degree "
                                  "bank: no planner found a path with room for its turns there (try --planner voronoi "
                                  "or another planner, or a lower speed)")


def check_flown(scenario: Scenario, world: "World", path: np.ndarray, profile, last, where: str) -> None:
    """What the mission flies besides the planned path must be free too: a plane's straight
    climb-out and the line from its end to the first waypoint kept, and the loiter circle; and
    no part of the flight may pass lower over an obstacle it flies over than its top plus the
    vertical clearance."""
    from mavplan.humanize import metres, point
    from mavplan.planning.profile import conflicts

    vehicle = scenario.vehicle
    if vehicle.type == "plane":
        track = profile.track
        if len(profile.waypoints) == 1 and len(path) > 1 and profile.skipped == len(path) - 2:
            reach = float(np.hypot(*(path[-1] - path[0])))
            if reach < float(np.hypot(*(profile.takeoff_xy - path[0]))):
                raise MissionError(where, f"the goal is {metres(reach)} from the start, closer than the "
                                          f"{metres(float(np.hypot(*(profile.takeoff_xy - path[0]))))} a plane climbs "
                                          "straight out before it can turn: no plane can fly this query")
        # on the first leg, the climb-out flies the planned path; past its end, it must be free
        free = np.ones(2, bool) if profile.on_path else world.segments_free(track[:2], track[1:3])
        if not free[0]:
            raise MissionError(where, f"a plane climbs straight out along its first leg for "
                                      f"{metres(float(np.hypot(*(track[1] - track[0]))))} to its take-off altitude, and "
                                      f"that line from {point(track[0])} leaves the free space: give the query a start "
                                      "with a longer first leg, or a lower vehicle.altitude")
        if not free[1]:
            raise MissionError(where, f"a plane turns from the end of its climb-out {point(track[1])} towards the "
                                      f"first waypoint it keeps {point(track[2])}, and that line leaves the free space")
    if vehicle.is_plane:
        _check_turns(vehicle, profile, last, where)
    ring = _loiter_ring(path, last, vehicle)
    if ring is not None and vehicle.is_plane and not world.path_free(ring):
        raise MissionError(where, f"the {metres(abs(last.loiter_radius))} loiter circle round the goal {point(path[-1])} is "
                                  "not free: set a smaller loiter_radius, or end with land")
    found = conflicts(world, profile, vehicle.vertical_clearance)
    if found:
        c = found[0]
        ob = world.overflown[c.obstacle]
        raise MissionError(where, f"the flight passes {point(c.where)} at {metres(c.altitude)} or lower, over "
                                  f"{ob.source} ({metres(ob.height)} high, so at least {metres(c.needed)} is needed "
                                  f"with vehicle.vertical_clearance {metres(vehicle.vertical_clearance)})")


def mission_route(scenario: Scenario, world: "World | None", path: np.ndarray, end: str,
                  loiter: np.ndarray | None = None):
    """What the vehicle flies: the path, the straight line of RTL from its end (to home and to
    every rally point nearer than home, when that line is free; otherwise the mission flies the
    path back, which is the path), the loiter circle, and the rally points themselves."""
    from mavplan.mission.fence_geometry import route_geometry

    lines = [path]
    if end == "rtl" and len(path) > 1 and _straight_return_free(scenario, _world(scenario, world), path):
        lines += [np.stack([path[-1], target]) for target in _return_targets(scenario, path)]
    if loiter is not None:
        lines.append(loiter)
    return route_geometry(lines, list(scenario.rally))


def fit_mission_fence(scenario: Scenario, path: np.ndarray | None, options: MissionOptions, limits: Limits,
                      world: "World | None" = None, where: str = "fence", end: str | None = None,
                      loiter: np.ndarray | None = None):
    """The fence fitted to the autopilot's limits round the route (mavplan.mission.fence_fit), or None
    with --fence none. Without a path, only the limits and the area are considered. Only the
    obstacles that block in ``world`` are fenced: those flown over are left out."""
    if options.fence == "none":
        return None
    from mavplan.mission.fence_fit import fit_fence
    from mavplan.mission.fence_geometry import route_geometry

    end = end or options.end or "rtl"
    route = mission_route(scenario, world, path, end, loiter) if path is not None else route_geometry([])
    return fit_fence(fenced_scenario(scenario, world), route, limits.max_fence_items, limits.max_polygon_vertices,
                     options.fence_margin, where)


def fenced_scenario(scenario: Scenario, world: "World | None") -> Scenario:
    """The scenario with only the obstacles that block in ``world``: what the fence holds."""
    if world is None or not world.overflown:
        return scenario
    return dataclasses.replace(scenario, obstacles=tuple(world.obstacles))


def _return_targets(scenario: Scenario, path: np.ndarray) -> np.ndarray:
    """Where RTL from the path's end may go: ArduPilot and PX4 return to the nearest of home
    and the rally points, so home and every rally point nearer than home."""
    end, home = path[-1], path[0]
    targets = [home]
    if scenario.rally:
        rally = np.asarray(scenario.rally, float).reshape(-1, 2)
        targets += list(rally[np.linalg.norm(rally - end, axis=1) <= np.linalg.norm(home - end)])
    return np.asarray(targets, float)


def _straight_return_free(scenario: Scenario, world: "World", path: np.ndarray) -> bool:
    """Whether RTL from the path's end flies a free straight line to every target it may choose."""
    end = path[-1]
    to = _return_targets(scenario, path)
    return bool(world.segments_free(np.repeat(end[None], len(to), 0), to).all())


def _world(scenario: Scenario, world: "World | None", altitude: float | None = None) -> "World":
    if world is not None:
        return world
    from mavplan.world.free_space import World  # local: world imports scenario, not the other way round

    return World.from_scenario(scenario, altitude=altitude)


def _check_path(path_xy: Any, where: str) -> np.ndarray:
    try:
        path = np.asarray(path_xy, dtype=float)
    except (TypeError, ValueError):
        raise MissionError(where, "the path is not a list of [x, y] points") from None
    if path.ndim != 2 or path.shape[1] != 2 or len(path) == 0:
        raise MissionError(where, f"the path must be a non-empty (K, 2) array of local metres, got shape {path.shape}")
    if not np.all(np.isfinite(path)):
        raise MissionError(where, "the path has non-finite coordinates")
    return path


def build_fence(scenario: Scenario, options: MissionOptions, limits: Limits, world: "World | None" = None,
                where: str = "fence", path_xy: np.ndarray | None = None) -> list[MissionItem]:
    """Fence items: the area as inclusion polygon and the obstacles as exclusion polygons and
    circles, fitted to ``limits`` round the planned path (mavplan.mission.fence_fit: every shape contains
    its raw obstacles and keeps ``options.fence_margin`` from the route). Without a path the
    fence is fitted to the limits alone."""
    path = None if path_xy is None else _check_path(path_xy, where)
    return fence_items(scenario, fit_mission_fence(scenario, path, options, limits, world, where))


__all__ = ["build_mission", "build_fence", "fit_mission_fence", "mission_route", "fenced_scenario", "check_flown"]
