"""What each autopilot keeps of an uploaded item: the form a later download returns it in.

A verifying download cannot be compared with what was sent byte for byte: autopilots store
items in their own structures and rebuild MISSION_ITEM_INT from them. These rules, from the
autopilots' sources (and checked against ArduCopter 4.6.2 and PX4 1.15 SITL by the tests),
say what comes back. :mod:`mavplan.mavlink.operations` compares downloads with them, and the
simulated vehicle stores what the autopilot it imitates would store.

ArduPilot (libraries/AP_Mission/AP_Mission.cpp, mavlink_int_to_mission_cmd and
mission_cmd_to_mavlink_int; libraries/GCS_MAVLink/MissionItemProtocol_*.cpp):
- mission seq 0 is home, rewritten by the vehicle; ``current`` is 0 unless that item is
  being flown, ``autocontinue`` is always 1;
- a location keeps its degE7 latitude/longitude and its altitude in whole centimetres
  (``location.alt = z * 100``, truncated to int32), with the frame reduced to GLOBAL,
  GLOBAL_RELATIVE_ALT or GLOBAL_TERRAIN_ALT; commands without a location come back in frame
  GLOBAL with x = y = z = 0;
- params: only those the command's Mission_Command stores (the table below), in its
  integer types; NaN comes back as 0;
- fence items come back in frame GLOBAL with z = 0 and param1 only; rally points in frame
  GLOBAL_RELATIVE_ALT with their altitude in whole metres (``RallyLocation.alt`` is int16).

PX4 (src/modules/mavlink/mavlink_mission.cpp, parse_mavlink_mission_item and
format_mavlink_mission_item):
- items keep seq, command, autocontinue and location; global frames come back as their
  ``_INT`` forms; items in frame MISSION keep params 1-4, x, y (rounded) and z;
- params of located commands: only those mission_item_s stores (table below); yaw comes back
  wrapped to [0, 360) degrees;
- ``current`` marks the item PX4 will fly next (the one uploaded as current).
"""

from __future__ import annotations

import math
import struct
from typing import Callable

from mavplan.dialect import MAV
from mavplan.mission.model import FENCE, FRAME_SYNONYMS, MISSION, RALLY, MissionItem

# Commands whose location ArduPilot stores (AP_Mission::stored_in_location).
AP_LOCATED = frozenset({
    MAV.MAV_CMD_NAV_WAYPOINT, MAV.MAV_CMD_NAV_LOITER_UNLIM, MAV.MAV_CMD_NAV_LOITER_TURNS,
    MAV.MAV_CMD_NAV_LOITER_TIME, MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH, MAV.MAV_CMD_NAV_LAND, MAV.MAV_CMD_NAV_TAKEOFF,
    MAV.MAV_CMD_NAV_CONTINUE_AND_CHANGE_ALT, MAV.MAV_CMD_NAV_LOITER_TO_ALT, MAV.MAV_CMD_NAV_SPLINE_WAYPOINT,
    MAV.MAV_CMD_NAV_VTOL_TAKEOFF, MAV.MAV_CMD_NAV_VTOL_LAND, MAV.MAV_CMD_NAV_PAYLOAD_PLACE,
    MAV.MAV_CMD_DO_SET_HOME, MAV.MAV_CMD_DO_LAND_START, MAV.MAV_CMD_DO_RETURN_PATH_START,
    MAV.MAV_CMD_DO_GO_AROUND, MAV.MAV_CMD_DO_SET_ROI,
})


def _u8(v: float) -> float:
    return float(int(v) & 0xFF) if math.isfinite(v) else 0.0


def _u16(v: float) -> float:
    return float(int(v) & 0xFFFF) if math.isfinite(v) and v >= 0 else 0.0


def _f32(v: float) -> float:
    """A float as a float32 field holds it."""
    return struct.unpack("<f", struct.pack("<f", v))[0] if math.isfinite(v) else v


def _zero_nan(v: float) -> float:
    return 0.0 if math.isnan(v) else _f32(v)


def _sign(v: float) -> float:
    return -1.0 if (math.isfinite(v) and v < 0) else 1.0


# ArduPilot: command -> (param1..param4 of the download, from the uploaded item). ``plane``
# selects ArduPlane's encoding of NAV_WAYPOINT (acceptance and pass radius in p1's bytes)
# over the copter's (hold time).
def _ap_params(it: MissionItem, plane: bool) -> tuple[float, float, float, float]:
    c, p1, p2, p3, p4 = it.command, it.param1, it.param2, it.param3, it.param4
    if c == MAV.MAV_CMD_NAV_WAYPOINT:
        return (0.0, _u8(p2), _u8(p3), 0.0) if plane else (_u16(p1), 0.0, 0.0, 0.0)
    if c == MAV.MAV_CMD_NAV_LOITER_UNLIM:
        return 0.0, 0.0, _u16(abs(p3)) * _sign(p3) if math.isfinite(p3) else 0.0, 0.0
    if c == MAV.MAV_CMD_NAV_LOITER_TURNS:
        return _u8(p1), _u8(abs(p3)) * _sign(p3) if math.isfinite(p3) else 0.0, 0.0, float(p4 > 0)
    if c == MAV.MAV_CMD_NAV_LOITER_TIME:
        return _u16(p1), 0.0, _sign(p3), float(p4 > 0)
    if c == MAV.MAV_CMD_NAV_LAND:
        return _u16(p1), 0.0, 0.0, _sign(p4)
    if c in (MAV.MAV_CMD_NAV_TAKEOFF, MAV.MAV_CMD_NAV_SPLINE_WAYPOINT, MAV.MAV_CMD_DO_SET_HOME):
        return _u16(p1), 0.0, 0.0, 0.0
    if c == MAV.MAV_CMD_NAV_LOITER_TO_ALT:
        return 0.0, _u16(abs(p2)) * _sign(p2) if math.isfinite(p2) else 0.0, 0.0, float(p4 > 0)
    if c == MAV.MAV_CMD_DO_CHANGE_SPEED:
        return _u8(p1), _zero_nan(p2), _zero_nan(p3), 0.0
    if c in (MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH, MAV.MAV_CMD_DO_LAND_START, MAV.MAV_CMD_DO_GO_AROUND):
        return 0.0, 0.0, 0.0, 0.0
    if c == MAV.MAV_CMD_DO_JUMP:
        return _u16(p1), _u16(p2), 0.0, 0.0
    # Not tabled: assume everything is kept (verify then compares all four).
    return _zero_nan(p1), _zero_nan(p2), _zero_nan(p3), _zero_nan(p4)


def _ap_alt(z: float) -> float:
    """int32 centimetres, truncated towards zero (``location.alt = packet.z * 100.0f``)."""
    return math.trunc(_f32(_f32(z) * 100.0)) * 0.01


def ardupilot_form(it: MissionItem, plane: bool = False) -> MissionItem:
    """What ArduPilot returns for an item it accepted (mission seq 0 excepted: that is home)."""
    base = FRAME_SYNONYMS.get(it.frame, it.frame)
    if it.mission_type == FENCE:
        return it.replace(frame=MAV.MAV_FRAME_GLOBAL, current=0, autocontinue=0, param1=_f32(it.param1),
                          param2=0.0, param3=0.0, param4=0.0, z=0.0)
    if it.mission_type == RALLY:
        return it.replace(frame=MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT, current=0, autocontinue=0, param1=0.0,
                          param2=0.0, param3=0.0, param4=0.0, z=float(math.trunc(it.z)))
    p = _ap_params(it, plane)
    if it.command in AP_LOCATED:
        frame = base if base != MAV.MAV_FRAME_MISSION else MAV.MAV_FRAME_GLOBAL
        return it.replace(frame=frame, current=0, autocontinue=1, param1=p[0], param2=p[1], param3=p[2],
                          param4=p[3], z=_ap_alt(it.z))
    return it.replace(frame=MAV.MAV_FRAME_GLOBAL, current=0, autocontinue=1, param1=p[0], param2=p[1],
                      param3=p[2], param4=p[3], x=0.0, y=0.0, z=0.0)


def _wrap_deg(v: float) -> float:
    """PX4 keeps yaw as wrap_2pi(radians(p4)) and sends degrees() of it back."""
    if not math.isfinite(v):
        return v
    return _f32(math.degrees(math.radians(v) % (2 * math.pi)))


def _px4_params(it: MissionItem) -> tuple[float, float, float, float]:
    c, p1, p2, p3, p4 = it.command, it.param1, it.param2, it.param3, it.param4
    if c == MAV.MAV_CMD_NAV_WAYPOINT:
        return _f32(p1), _f32(p2), 0.0, _wrap_deg(p4)
    if c == MAV.MAV_CMD_NAV_LOITER_UNLIM:
        return 0.0, 0.0, _f32(p3), _wrap_deg(p4)
    if c == MAV.MAV_CMD_NAV_LOITER_TIME:
        return _f32(p1), float(p2 > 0), _f32(p3), float(p4 > 0)
    if c == MAV.MAV_CMD_NAV_LAND:
        return 0.0, _f32(p2), 0.0, _wrap_deg(p4)
    if c in (MAV.MAV_CMD_NAV_TAKEOFF, MAV.MAV_CMD_NAV_VTOL_TAKEOFF, MAV.MAV_CMD_NAV_VTOL_LAND):
        return 0.0, 0.0, 0.0, _wrap_deg(p4)
    if c == MAV.MAV_CMD_NAV_LOITER_TO_ALT:
        return float(p1 > 0), _f32(p2), 0.0, float(p4 > 0)
    if c in (MAV.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, MAV.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION):
        return float(int(p1 + 0.5)), 0.0, 0.0, 0.0
    if c in (MAV.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, MAV.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION):
        return _f32(p1), 0.0, 0.0, 0.0
    return 0.0, 0.0, 0.0, 0.0


def px4_form(it: MissionItem) -> MissionItem:
    """What PX4 returns for an item it accepted."""
    if it.frame == MAV.MAV_FRAME_MISSION:
        return it.replace(param1=_f32(it.param1), param2=_f32(it.param2), param3=_f32(it.param3),
                          param4=_f32(it.param4), x=float(round(it.x)), y=float(round(it.y)), z=_f32(it.z))
    p = _px4_params(it)
    base = FRAME_SYNONYMS.get(it.frame, it.frame)
    # The frame is rebuilt from altitude_is_relative, which fence points never set.
    relative = base == MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT and it.mission_type != FENCE
    frame = MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT if relative else MAV.MAV_FRAME_GLOBAL_INT
    return it.replace(frame=frame, param1=p[0], param2=p[1], param3=p[2], param4=p[3], z=_f32(it.z))


def generic_form(it: MissionItem) -> MissionItem:
    """A vehicle that stores items as sent (MAVSDK's mission server): float32 params and z."""
    return it.replace(param1=_f32(it.param1), param2=_f32(it.param2), param3=_f32(it.param3),
                      param4=_f32(it.param4), z=_f32(it.z))


def stored_form(it: MissionItem, autopilot: str, plane: bool = False) -> MissionItem:
    """The item as a download from ``autopilot`` ("ardupilot", "px4" or "generic") returns it."""
    if autopilot == "ardupilot":
        return ardupilot_form(it, plane)
    if autopilot == "px4":
        return px4_form(it)
    return generic_form(it)


FORMS: dict[str, Callable[..., MissionItem]] = {"ardupilot": ardupilot_form, "px4": px4_form,
                                                "generic": generic_form}

__all__ = ["stored_form", "ardupilot_form", "px4_form", "generic_form", "AP_LOCATED", "MISSION"]
