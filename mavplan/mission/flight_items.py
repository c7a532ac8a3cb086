"""The mission items of one flight, per vehicle type: take-off, speed changes, waypoints with
their hold, acceptance radius and yaw, and the end (return, landing sequence, loiter).

The firmware rules each item follows are given where the item is made. In short:

- **multicopter** (ArduCopter, PX4 multicopter): NAV_TAKEOFF to the cruise altitude at the start
  (ArduCopter will not start AUTO on the ground without one, "Auto: Missing Takeoff Cmd"),
  NAV_WAYPOINTs from the start on, then RTL, NAV_LAND, NAV_LOITER_UNLIM or nothing.
- **plane** (ArduPlane, PX4 fixed wing): NAV_TAKEOFF with the minimum pitch in param1, to the
  take-off altitude, pointing along the first leg; the waypoints after the straight climb-out
  (mavplan.planning.profile); then either DO_LAND_START, the approach waypoints down the glide slope and
  NAV_LAND at the goal, or NAV_LOITER_UNLIM round the goal, or RTL where the way home is a free
  straight line.
- **vtol** (QuadPlane, PX4 VTOL): NAV_VTOL_TAKEOFF (vertical climb, then the transition towards
  the first waypoint), the waypoints, and NAV_VTOL_LAND at the goal (or a loiter, or RTL).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from mavplan.scenario.legs import LegSettings
from mavplan.mission.model import MAV, MissionError, MissionItem

NAN = math.nan


@dataclass
class FlightItems:
    """The planned items (without ArduPilot's home placeholder) and where the path's points went."""

    items: list[MissionItem]
    # planned-item index of each path point's NAV_WAYPOINT (-1 where the point is not one: a
    # plane's climb-out, a landing point); mission seq = index + 1 on ArduPilot
    point_item: np.ndarray
    land_start_item: int | None = None


def speed_type(vehicle_type: str) -> float:
    """DO_CHANGE_SPEED param1: airspeed for what flies on a wing (ArduPlane would take a
    ground speed as its minimum ground speed, MIN_GROUNDSPEED), ground speed for a multicopter."""
    return float(MAV.SPEED_TYPE_AIRSPEED if vehicle_type in ("plane", "vtol") else MAV.SPEED_TYPE_GROUNDSPEED)


def speed_item(vehicle_type: str, speed: float) -> MissionItem:
    # DO_CHANGE_SPEED has no location: frame MISSION. PX4 only parses it in the MAV_FRAME_MISSION
    # branch of parse_mavlink_mission_item (mavlink_mission.cpp). param3 throttle -1 = no change
    # (common.xml); no NaN here (ArduPilot's sanity_check_params would refuse it).
    return MissionItem(seq=0, frame=MAV.MAV_FRAME_MISSION, command=MAV.MAV_CMD_DO_CHANGE_SPEED,
                       param1=speed_type(vehicle_type), param2=float(speed), param3=-1.0)


def bearing_deg(a: np.ndarray, b: np.ndarray) -> float:
    """Compass heading (degrees, 0 north, clockwise) from local point a to b (x east, y north)."""
    d = np.asarray(b, float) - np.asarray(a, float)
    return float(math.degrees(math.atan2(d[0], d[1])) % 360.0)


def waypoint_yaw(leg: LegSettings, autopilot: str, here: np.ndarray, nxt: np.ndarray | None,
                 prev: np.ndarray | None) -> float:
    """NAV_WAYPOINT param4. NaN: the autopilot's own yaw behaviour (ArduCopter WP_YAW_BEHAVIOR,
    PX4 MPC_YAW_MODE), the only value ArduPilot's sanity_check_params allows besides a number.
    PX4 turns to a finite param4 at the waypoint; ArduCopter ignores param4 (its yaw is reset
    to WP_YAW_BEHAVIOR at every waypoint, ModeAuto::wp_start), so a fixed heading is a
    CONDITION_YAW after each waypoint there instead."""
    if autopilot != "px4" or leg.yaw == "auto":
        return NAN
    if leg.yaw == "path":
        if nxt is not None:
            return bearing_deg(here, nxt)
        return bearing_deg(prev, here) if prev is not None else NAN
    return float(leg.yaw)


def condition_yaw(heading: float) -> MissionItem:
    """ArduCopter's CONDITION_YAW to an absolute heading: param1 angle (whole degrees: AP_Mission
    keeps it as a uint16), param2 rate 0 (the default, ATC_RATE_Y_MAX), param3 direction 0
    (the shorter way), param4 0 (absolute)."""
    return MissionItem(seq=0, frame=MAV.MAV_FRAME_MISSION, command=MAV.MAV_CMD_CONDITION_YAW,
                       param1=float(round(heading) % 360))


def flight_items(vehicle_type: str, autopilot: str, frame: int, lat: np.ndarray, lon: np.ndarray,
                 path: np.ndarray, point_legs: Sequence[LegSettings], alt_offset: float, ground: float,
                 profile, speed_first: bool, rtl_back: bool, where: str) -> FlightItems:
    """Items for a path (lat/lon per point, local metres ``path``) flown with ``point_legs[i]``
    at point i. ``alt_offset`` turns altitudes above home into the frame's (AMSL: the origin's
    altitude), ``ground`` is the ground's altitude in the frame (for landings). ``profile`` is
    the vertical profile (mavplan.planning.profile) of a plane; ``rtl_back``: fly the path back before RTL
    (a multicopter whose straight line home is blocked)."""
    first, last = point_legs[0], point_legs[-1]
    items: list[MissionItem] = []
    point_item = np.full(len(path), -1, int)

    def loc(command: int, i: int | None = None, xy: tuple[float, float] | None = None, z: float = 0.0,
            **params) -> MissionItem:
        la, lo = (float(lat[i]), float(lon[i])) if i is not None else xy  # type: ignore[misc]
        return MissionItem(seq=0, frame=frame, command=command, x=la, y=lo, z=z, **params)

    def waypoint(i: int, z: float, plane: bool) -> None:
        leg = point_legs[i]
        nxt = path[i + 1] if i + 1 < len(path) else None
        prev = path[i - 1] if i > 0 else None
        # p1 hold (s), p2 acceptance radius (m, 0: the default), p3 pass radius 0, p4 yaw.
        # ArduPlane keeps p2/p3 and ignores p1; ArduCopter keeps only p1 (mavplan.mavlink.storage).
        point_item[i] = len(items)
        items.append(loc(MAV.MAV_CMD_NAV_WAYPOINT, i, z=z, param1=0.0 if plane else float(leg.hold),
                         param2=float(leg.acceptance_radius),
                         param4=NAN if plane else waypoint_yaw(leg, autopilot, path[i], nxt, prev)))
        if not plane and autopilot == "ardupilot" and not isinstance(leg.yaw, str):
            items.append(condition_yaw(float(leg.yaw)))

    def speed_before(i: int, speed_now: float | None) -> float | None:
        speed = point_legs[i].speed
        if speed_now is not None and abs(speed - speed_now) > 1e-9:
            items.append(speed_item(vehicle_type, speed))
        return speed if speed_now is not None or speed_first else speed_now

    if vehicle_type == "plane":
        _plane(items, point_item, loc, waypoint, speed_before, profile, lat, lon, path, point_legs, alt_offset,
               ground, autopilot, frame, speed_first, vehicle_type, rtl_back, where)
        land = next((k for k, it in enumerate(items) if it.command == MAV.MAV_CMD_DO_LAND_START), None)
        return FlightItems(items, point_item, land)

    # take-off. param4 yaw NaN = "use the current system yaw heading mode" (common.xml).
    if vehicle_type == "vtol":
        # Vertical climb to the cruise altitude, then the transition: PX4 first turns to the
        # bearing of the take-off point's position, transitions, and flies there as a plane
        # (Mission::handleTakeoff / do_need_move_to_takeoff), so the position is the first
        # waypoint after the start; ArduPlane's QuadPlane climbs where it stands and then flies
        # to the next waypoint. param2 0: the default transition heading.
        ahead = 1 if len(path) > 1 else 0
        items.append(loc(MAV.MAV_CMD_NAV_VTOL_TAKEOFF, ahead, z=first.altitude + alt_offset, param4=NAN))
    else:
        takeoff_yaw = NAN if autopilot != "px4" or isinstance(first.yaw, str) else float(first.yaw)
        items.append(loc(MAV.MAV_CMD_NAV_TAKEOFF, 0, z=first.altitude + alt_offset, param4=takeoff_yaw))
    speed_now = None
    if speed_first:
        items.append(speed_item(vehicle_type, first.speed))
        speed_now = first.speed
    wing = vehicle_type == "vtol"
    # A VTOL is in cruise flight after its transition: it does not turn back to the start.
    points = list(range(1 if wing else 0, len(path)))
    landing_here = wing and last.end == "land"
    if landing_here and len(points) > 1:
        points = points[:-1]  # NAV_VTOL_LAND flies to the goal itself
    for i in points:
        speed_now = speed_before(i, speed_now)
        waypoint(i, point_legs[i].altitude + alt_offset, wing)
    if rtl_back:
        # RTL flies straight home (or to a nearer rally point); when that line crosses an
        # obstacle or leaves the area, come back along the planned path (free by construction)
        # and return from there, where home is the nearest.
        for i in range(len(path) - 2, -1, -1):
            items.append(loc(MAV.MAV_CMD_NAV_WAYPOINT, i, z=last.altitude + alt_offset, param1=float(last.hold),
                             param2=float(last.acceptance_radius), param4=NAN))
    _end(items, loc, last, len(path) - 1, ground, vehicle_type, alt_offset)
    return FlightItems(items, point_item)


def _end(items, loc, last: LegSettings, goal: int, ground: float, vehicle_type: str, alt_offset: float) -> None:
    if last.end == "rtl":
        # PX4 accepts NAV_RETURN_TO_LAUNCH only with frame MISSION (it is missing from the
        # global-frame branch of parse_mavlink_mission_item and would be MAV_MISSION_UNSUPPORTED).
        items.append(MissionItem(seq=0, frame=MAV.MAV_FRAME_MISSION, command=MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH))
    elif last.end == "loiter":
        # Circle the goal until told otherwise: how a plane without a landing ends (it cannot
        # hover). param3 is the radius, positive clockwise; 0 takes the autopilot's default
        # (ArduPlane WP_LOITER_RAD, PX4 NAV_LOITER_RAD).
        items.append(loc(MAV.MAV_CMD_NAV_LOITER_UNLIM, goal, z=last.altitude + alt_offset,
                         param3=float(last.loiter_radius), param4=NAN))
    elif last.end == "land":
        if vehicle_type == "vtol":
            # NAV_VTOL_LAND: fly to the goal as a plane, transition back, descend vertically.
            # param1 0: the default approach (NAVIGATION_LAND_OPT), param3 approach altitude NaN
            # (none), param7 the ground.
            items.append(loc(MAV.MAV_CMD_NAV_VTOL_LAND, goal, z=ground, param3=NAN, param4=NAN))
        else:
            # Land at the last path point; param7 is the "ground level in current frame".
            items.append(loc(MAV.MAV_CMD_NAV_LAND, goal, z=ground, param4=NAN))


def _plane(items, point_item, loc, waypoint, speed_before, profile, lat, lon, path, point_legs, alt_offset,
           ground, autopilot, frame, speed_first, vehicle_type, rtl_back, where) -> None:
    """A plane's items: take-off along the first leg, the waypoints after the climb-out, and the
    landing sequence or loiter."""
    from mavplan.scenario.vehicles import PLANE_TAKEOFF_PITCH_DEG

    first, last = point_legs[0], point_legs[-1]
    if rtl_back:
        raise MissionError(where, "the straight line home from the goal is blocked, and a plane cannot fly its "
                                  "path back (it would have to turn round on the spot at the goal): end with "
                                  "loiter or land instead")
    # NAV_TAKEOFF: param1 the minimum pitch (ArduPlane, whole degrees; PX4 uses FW_TKO_PITCH_MIN),
    # z the take-off altitude. ArduPlane climbs straight on its launch heading and ignores the
    # position (Plane::do_takeoff); PX4 flies towards it: the end of the straight climb-out.
    items.append(MissionItem(seq=0, frame=frame, command=MAV.MAV_CMD_NAV_TAKEOFF, param1=PLANE_TAKEOFF_PITCH_DEG,
                             param4=NAN, x=float(profile.takeoff_latlon[0]), y=float(profile.takeoff_latlon[1]),
                             z=profile.takeoff_alt + alt_offset))
    speed_now = None
    if speed_first:
        items.append(speed_item(vehicle_type, first.speed))
        speed_now = first.speed
    landing = last.end == "land"
    n = len(profile.waypoints)
    for k in range(n):
        i = int(profile.path_index[k])
        z = float(profile.waypoint_alt[k]) + alt_offset
        if landing and k == profile.land_start:
            # DO_LAND_START marks where the landing sequence begins: ArduPlane's RTL_AUTOLAND and
            # a DO_LAND_START command jump there (AP_Mission::jump_to_landing_sequence). PX4
            # takes it once, before the approach waypoint (FeasibilityChecker::checkFixedWingLanding),
            # and only with frame MISSION; ArduPlane also uses its location to pick the nearest
            # sequence, so there it carries the glide's start.
            if autopilot == "px4":
                items.append(MissionItem(seq=0, frame=MAV.MAV_FRAME_MISSION, command=MAV.MAV_CMD_DO_LAND_START))
            else:
                la, lo = profile.waypoint_latlon[k]
                items.append(MissionItem(seq=0, frame=frame, command=MAV.MAV_CMD_DO_LAND_START, x=float(la),
                                         y=float(lo), z=z))
        if landing and k == n - 1:
            # NAV_LAND at the touchdown point; the item before it is the approach waypoint, above
            # the touchdown by the glide slope (PX4 checkFixedWindLandApproach); param1 0: abort
            # altitude from the take-off (ArduPlane), param7 the ground.
            la, lo = profile.waypoint_latlon[k]
            items.append(MissionItem(seq=0, frame=frame, command=MAV.MAV_CMD_NAV_LAND, param4=NAN, x=float(la),
                                     y=float(lo), z=ground))
            if i >= 0:
                point_item[i] = len(items) - 1
            continue
        if i >= 0:
            speed_now = speed_before(i, speed_now)
            waypoint(i, z, True)
        else:  # an approach point between two path points
            la, lo = profile.waypoint_latlon[k]
            items.append(MissionItem(seq=0, frame=frame, command=MAV.MAV_CMD_NAV_WAYPOINT,
                                     param2=float(last.acceptance_radius), param4=NAN, x=float(la), y=float(lo),
                                     z=z))
    if not landing:
        _end(items, loc, last, len(path) - 1, ground, vehicle_type, alt_offset)


__all__ = ["FlightItems", "flight_items", "speed_item", "bearing_deg"]
