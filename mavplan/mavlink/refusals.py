"""What PX4 and ArduPilot refuse in an item, and with which MAV_MISSION_RESULT: the rules the
simulated vehicle answers with (:mod:`mavplan.mavlink.server`) and that mavplan checks after a
vehicle's heartbeat and before MISSION_COUNT (:func:`check_for_vehicle`), so that a mission the
vehicle would refuse is an input error (exit 2) that names the file's field, not a refusal
half-way through an upload.

Each rule is from the firmware source and was checked by sending such items to ArduCopter 4.6.2
SITL and PX4 1.15.4 SIH (``tests/item_refusals.py``, ``tests/test_item_refusals_sitl.py``):

| item | ArduCopter 4.6.2 | PX4 1.15.4 |
|---|---|---|
| unknown command (60000, 81) | UNSUPPORTED | UNSUPPORTED |
| command 0 | INVALID | UNSUPPORTED |
| unknown frame (77), NAV_WAYPOINT | UNSUPPORTED_FRAME | UNSUPPORTED_FRAME |
| unknown frame (77), DO_CHANGE_SPEED | accepted (frame unused) | UNSUPPORTED_FRAME |
| LOCAL_NED, NAV_WAYPOINT | UNSUPPORTED_FRAME | UNSUPPORTED_FRAME |
| MISSION, NAV_WAYPOINT | accepted (as AMSL) | UNSUPPORTED |
| GLOBAL_RELATIVE_ALT, DO_CHANGE_SPEED | accepted | UNSUPPORTED |
| latitude 123 / longitude 200 | INVALID_PARAM5_X / INVALID_PARAM6_Y | accepted |
| altitude NaN or 90000 m | INVALID_PARAM7 | accepted |
| NaN param1-3 of NAV_WAYPOINT, param4 of LOITER_TIME, ... | INVALID_PARAMn | accepted |
| NaN param4 of WAYPOINT, LOITER_UNLIM, LAND, TAKEOFF, VTOL_TAKEOFF; param3-4 of VTOL_LAND | accepted | accepted |
| inf param | INVALID_PARAMn | accepted |
| current 2, autocontinue 2 | accepted | accepted |
| fence vertex: frame 77 / latitude 123 / param1 NaN | UNSUPPORTED_FRAME / ERROR at the last item / SITL aborts | UNSUPPORTED_FRAME / accepted / ERROR |
| fence or rally list: NAV_WAYPOINT | UNSUPPORTED | accepted |
| rally: frame 77 / latitude 123 / altitude NaN | UNSUPPORTED_FRAME / INVALID_PARAM5_X / SITL aborts | UNSUPPORTED_FRAME / accepted / accepted |
| MISSION_COUNT 65535 mission, 256 fence, 256 rally | NO_SPACE | NO_SPACE |

Sources: ArduPilot libraries/AP_Mission/AP_Mission.cpp (``sanity_check_params``: the NaN mask;
``mavlink_int_to_mission_cmd``: the command switch, then for ``stored_in_location`` commands
latitude, longitude, altitude and frame), libraries/GCS_MAVLink/MissionItemProtocol_Fence.cpp and
MissionItemProtocol_Rally.cpp (frames, commands; a NaN fence param1 or rally altitude is cast to an
integer, which SITL traps as a floating-point exception; newer ArduPilot checks the fence's),
AC_PolyFence_loader (a fence is validated when complete). PX4 src/modules/mavlink/mavlink_mission.cpp
(``parse_mavlink_mission_item``: frames, then the commands each frame takes; no range checks).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable, Sequence

from mavplan.autopilots import MISSION_AUTOPILOTS
from mavplan.errors import InputFileError, MavplanError
from mavplan.humanize import number
from mavplan.mission.item_checks import GLOBAL_FRAMES, MAX_ITEM_ALTITUDE_M, enum_name, name_of
from mavplan.dialect import MAV, result_name

if TYPE_CHECKING:  # pragma: no cover
    from mavplan.mission.model import Mission, MissionItem

MISSION, FENCE, RALLY = MAV.MAV_MISSION_TYPE_MISSION, MAV.MAV_MISSION_TYPE_FENCE, MAV.MAV_MISSION_TYPE_RALLY
POLYGON_COMMANDS = (MAV.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, MAV.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION)
FENCE_COMMANDS = frozenset({
    MAV.MAV_CMD_NAV_FENCE_RETURN_POINT, *POLYGON_COMMANDS, MAV.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
    MAV.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
})
REL_FRAMES = (MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
VANISH = -1  # not a MAV_MISSION_RESULT: the autopilot stops (ArduCopter 4.6.2 SITL aborts)

# The commands ArduCopter 4.6.2 takes in a mission (every MAV_CMD of the dialect sent to SITL;
# the others were answered UNSUPPORTED): AP_Mission::mavlink_int_to_mission_cmd's switch.
ARDUPILOT_COMMANDS = frozenset({
    16, 17, 18, 19, 20, 21, 22, 30, 31, 82, 83, 84, 85, 92, 93, 94, 112, 114, 115, 177, 178, 179, 181, 182, 183,
    184, 188, 189, 191, 193, 194, 195, 197, 201, 202, 203, 205, 206, 207, 208, 210, 211, 212, 213, 215, 216, 217,
    218, 222, 223, 531, 532, 534, 600, 601, 1000, 2000, 2001, 2500, 2501, 3000, 42600, 42702, 42703,
})
# AP_Mission::stored_in_location: the commands whose location (and frame) ArduPilot checks.
ARDUPILOT_LOCATED = frozenset({
    MAV.MAV_CMD_NAV_WAYPOINT, MAV.MAV_CMD_NAV_LOITER_UNLIM, MAV.MAV_CMD_NAV_LOITER_TURNS, MAV.MAV_CMD_NAV_LOITER_TIME,
    MAV.MAV_CMD_NAV_LAND, MAV.MAV_CMD_NAV_TAKEOFF, MAV.MAV_CMD_NAV_CONTINUE_AND_CHANGE_ALT,
    MAV.MAV_CMD_NAV_LOITER_TO_ALT, MAV.MAV_CMD_NAV_SPLINE_WAYPOINT, MAV.MAV_CMD_NAV_GUIDED_ENABLE,
    MAV.MAV_CMD_DO_SET_HOME, MAV.MAV_CMD_DO_LAND_START, MAV.MAV_CMD_DO_GO_AROUND, MAV.MAV_CMD_DO_SET_ROI,
    MAV.MAV_CMD_NAV_VTOL_TAKEOFF, MAV.MAV_CMD_NAV_VTOL_LAND, MAV.MAV_CMD_NAV_PAYLOAD_PLACE,
})
ARDUPILOT_LOCATION_FRAMES = frozenset({MAV.MAV_FRAME_MISSION, *GLOBAL_FRAMES})
# AP_Mission::sanity_check_params: the params that may be NaN (measured on 4.6.2, which also
# lets LOITER_UNLIM's param4 be NaN); every other NaN or inf param is INVALID_PARAMn.
ARDUPILOT_NAN_PARAMS = {
    MAV.MAV_CMD_NAV_WAYPOINT: (4,), MAV.MAV_CMD_NAV_LOITER_UNLIM: (4,), MAV.MAV_CMD_NAV_LAND: (4,),
    MAV.MAV_CMD_NAV_TAKEOFF: (4,), MAV.MAV_CMD_NAV_VTOL_TAKEOFF: (4,), MAV.MAV_CMD_NAV_VTOL_LAND: (3, 4),
}
INVALID_PARAM = (MAV.MAV_MISSION_INVALID_PARAM1, MAV.MAV_MISSION_INVALID_PARAM2, MAV.MAV_MISSION_INVALID_PARAM3,
                 MAV.MAV_MISSION_INVALID_PARAM4)
PX4_FRAMES = frozenset({MAV.MAV_FRAME_GLOBAL, MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV.MAV_FRAME_GLOBAL_INT,
                        MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, MAV.MAV_FRAME_MISSION})
# PX4 parse_mavlink_mission_item: commands taken in a global frame, and in frame MISSION.
PX4_LOCATED = frozenset({
    MAV.MAV_CMD_NAV_WAYPOINT, MAV.MAV_CMD_NAV_LOITER_UNLIM, MAV.MAV_CMD_NAV_LOITER_TIME, MAV.MAV_CMD_NAV_LAND,
    MAV.MAV_CMD_NAV_TAKEOFF, MAV.MAV_CMD_NAV_LOITER_TO_ALT, MAV.MAV_CMD_DO_SET_ROI, MAV.MAV_CMD_NAV_ROI,
    MAV.MAV_CMD_DO_SET_ROI_LOCATION, MAV.MAV_CMD_NAV_VTOL_TAKEOFF, MAV.MAV_CMD_NAV_VTOL_LAND,
    MAV.MAV_CMD_CONDITION_GATE,
})
PX4_UNLOCATED = frozenset({
    MAV.MAV_CMD_DO_JUMP, MAV.MAV_CMD_NAV_ROI, MAV.MAV_CMD_DO_SET_ROI, MAV.MAV_CMD_DO_WINCH, MAV.MAV_CMD_DO_GRIPPER,
    MAV.MAV_CMD_DO_CHANGE_SPEED, MAV.MAV_CMD_DO_SET_HOME, MAV.MAV_CMD_DO_LAND_START, MAV.MAV_CMD_DO_TRIGGER_CONTROL,
    MAV.MAV_CMD_DO_DIGICAM_CONTROL, MAV.MAV_CMD_DO_MOUNT_CONFIGURE, MAV.MAV_CMD_DO_MOUNT_CONTROL,
    MAV.MAV_CMD_IMAGE_START_CAPTURE, MAV.MAV_CMD_IMAGE_STOP_CAPTURE, MAV.MAV_CMD_VIDEO_START_CAPTURE,
    MAV.MAV_CMD_VIDEO_STOP_CAPTURE, MAV.MAV_CMD_DO_CONTROL_VIDEO, MAV.MAV_CMD_DO_SET_CAM_TRIGG_DIST,
    MAV.MAV_CMD_DO_SET_CAM_TRIGG_INTERVAL, MAV.MAV_CMD_DO_VTOL_TRANSITION, MAV.MAV_CMD_NAV_DELAY,
    MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH, MAV.MAV_CMD_CONDITION_DELAY, MAV.MAV_CMD_CONDITION_DISTANCE,
})
# The most items any vehicle of the autopilot stores, where its source fixes it: ArduPilot's
# AC_PolyFence_loader::max_items() is MIN(255, storage / 8); PX4 dataman's DM_KEY_FENCE_POINTS_MAX
# is 64 (boards with less storage keep fewer). Missions and rally points depend on the board.
MAX_ITEMS = {"ardupilot": {FENCE: 255}, "px4": {FENCE: 64}}


@dataclass(frozen=True)
class Refusal:
    result: int  # a MAV_MISSION_RESULT, or VANISH
    attr: str  # the MissionItem attribute the vehicle refuses


def refusal(autopilot: str, it: "MissionItem") -> Refusal | None:
    """What ``autopilot`` ("ardupilot" or "px4") answers an uploaded item with, when not ACCEPTED."""
    if autopilot == "px4":
        return _px4(it)
    if autopilot == "ardupilot":
        return {MISSION: _ardupilot_mission, FENCE: _ardupilot_fence, RALLY: _ardupilot_rally}[it.mission_type](it)
    return None


def _px4(it: "MissionItem") -> Refusal | None:
    if it.frame not in PX4_FRAMES:
        return Refusal(MAV.MAV_MISSION_UNSUPPORTED_FRAME, "frame")
    if it.mission_type == FENCE:
        if it.command in POLYGON_COMMANDS and not it.param1 >= 3:
            return Refusal(MAV.MAV_MISSION_ERROR, "param1")  # "Fence: too few vertices"
        return None
    if it.mission_type == RALLY:
        return None
    if it.command in FENCE_COMMANDS or it.command == MAV.MAV_CMD_NAV_RALLY_POINT:
        return Refusal(MAV.MAV_MISSION_ERROR, "command")
    if it.command not in (PX4_UNLOCATED if it.frame == MAV.MAV_FRAME_MISSION else PX4_LOCATED):
        return Refusal(MAV.MAV_MISSION_UNSUPPORTED, "command")  # e.g. RTL in a global frame
    return None


def _ardupilot_mission(it: "MissionItem") -> Refusal | None:
    nan_ok = ARDUPILOT_NAN_PARAMS.get(it.command, ())
    for k in range(1, 5):
        value = getattr(it, f"param{k}")
        if math.isinf(value) or (math.isnan(value) and k not in nan_ok):
            return Refusal(INVALID_PARAM[k - 1], f"param{k}")
    if it.command == 0:
        return Refusal(MAV.MAV_MISSION_INVALID, "command")  # "reserved for storing 16 bit command IDs"
    if it.command not in ARDUPILOT_COMMANDS:
        return Refusal(MAV.MAV_MISSION_UNSUPPORTED, "command")
    if it.command == MAV.MAV_CMD_DO_JUMP and it.param1 < 1:
        return Refusal(MAV.MAV_MISSION_ERROR, "param1")
    if it.command in ARDUPILOT_LOCATED:
        located = _ardupilot_location(it, _below_location_alt_max)
        if located is not None:
            return located
        if it.frame not in ARDUPILOT_LOCATION_FRAMES:
            return Refusal(MAV.MAV_MISSION_UNSUPPORTED_FRAME, "frame")
    return None


def _below_location_alt_max(z: float) -> bool:
    return abs(z) < MAX_ITEM_ALTITUDE_M  # AP_Mission: fabsf(packet.z) >= LOCATION_ALT_MAX_M is refused


def _int16(z: float) -> bool:
    return -32768 <= z <= 32767  # MissionItemProtocol_Rally: the altitude is stored as int16 metres


def _ardupilot_location(it: "MissionItem", altitude_ok: Callable[[float], bool]) -> Refusal | None:
    """check_lat / check_lng on the degE7 values, then the altitude."""
    if not (math.isfinite(it.x) and abs(it.x) <= 90):
        return Refusal(MAV.MAV_MISSION_INVALID_PARAM5_X, "x")
    if not (math.isfinite(it.y) and abs(it.y) <= 180):
        return Refusal(MAV.MAV_MISSION_INVALID_PARAM6_Y, "y")
    if math.isnan(it.z):
        return Refusal(VANISH if it.mission_type == RALLY else MAV.MAV_MISSION_INVALID_PARAM7, "z")
    if not altitude_ok(it.z):
        return Refusal(MAV.MAV_MISSION_INVALID_PARAM7, "z")
    return None


def _ardupilot_fence(it: "MissionItem") -> Refusal | None:
    if it.frame not in GLOBAL_FRAMES:
        return Refusal(MAV.MAV_MISSION_UNSUPPORTED_FRAME, "frame")
    if it.command not in FENCE_COMMANDS:
        return Refusal(MAV.MAV_MISSION_UNSUPPORTED, "command")
    if not math.isfinite(it.param1):
        return Refusal(VANISH, "param1")  # cast to the uint8 vertex count
    return None


def _ardupilot_rally(it: "MissionItem") -> Refusal | None:
    if it.command != MAV.MAV_CMD_NAV_RALLY_POINT:
        return Refusal(MAV.MAV_MISSION_UNSUPPORTED, "command")
    if it.frame not in REL_FRAMES:
        return Refusal(MAV.MAV_MISSION_UNSUPPORTED_FRAME, "frame")
    return _ardupilot_location(it, _int16)


def fence_complete_refusal(autopilot: str, items: Sequence["MissionItem"]) -> int | None:
    """What the autopilot answers the last fence item with when the whole fence is invalid:
    ArduPilot's AC_PolyFence_loader validates a fence when it is complete (a vertex off the globe
    is MAV_MISSION_ERROR there, at the last item)."""
    if autopilot == "ardupilot" and any(abs(it.x) > 90 or abs(it.y) > 180 for it in items):
        return MAV.MAV_MISSION_ERROR
    return None


# --------------------------------------------------------------------------- before MISSION_COUNT


def check_for_vehicle(mission: "Mission", flavour: str, types: Sequence[int]) -> None:
    """Refuse, before MISSION_COUNT, what the vehicle's autopilot would refuse: an item it answers
    with anything but ACCEPTED, or more items than any such vehicle stores. The error names the
    file's field when the mission was read from a file (``mission.places``)."""
    if flavour not in MISSION_AUTOPILOTS:
        return  # another autopilot (MAVSDK's server): its rules are not known
    name = MISSION_AUTOPILOTS[flavour].title
    places = getattr(mission, "places", None)
    for mtype in types:
        items = mission.items(mtype)
        limit = MAX_ITEMS[flavour].get(mtype)
        if limit is not None and len(items) > limit:
            kind = {MISSION: "mission", FENCE: "fence", RALLY: "rally"}[mtype]
            problem = (f"{len(items)} {kind} items: more than the {limit} any {name} vehicle stores (it would "
                       "answer MAV_MISSION_NO_SPACE)")
            field = places.count_field.get(mtype, "") if places is not None else ""
            _fail(places, field, problem)
        for it in items:
            found = refusal(flavour, it)
            if found is None:
                continue
            value = getattr(it, found.attr)
            shown = number(value)
            named = enum_name("MAV_FRAME" if found.attr == "frame" else "MAV_CMD", value) \
                if found.attr in ("frame", "command") else None
            answer = "stops (ArduCopter 4.6.2 SITL aborts)" if found.result == VANISH else \
                f"answers {result_name(found.result)}"
            problem = f"{shown}{f' ({named})' if named else ''}: {name} {answer} for this in a " \
                      f"{enum_name('MAV_CMD', it.command) or it.command} item"
            place = places.place(mission, mtype, it.seq) if places is not None else None
            if place is None:
                problem = f"{it.describe()}: {name_of(it, found.attr)} {problem}"
            _fail(places, place.field(found.attr) if place is not None else "", problem)


def _fail(places, field: str, problem: str) -> None:
    if places is not None:
        raise InputFileError(places.label, field, problem)
    raise MavplanError(problem)


__all__ = ["refusal", "Refusal", "fence_complete_refusal", "check_for_vehicle", "VANISH", "ARDUPILOT_COMMANDS",
           "PX4_LOCATED", "PX4_UNLOCATED", "FENCE_COMMANDS", "MAX_ITEMS"]
