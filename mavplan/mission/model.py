"""The mission model: MAVLink mission, geofence and rally items built from a planned path.

A :class:`Mission` holds the three MAVLink mission-protocol lists (``MAV_MISSION_TYPE_MISSION``,
``_FENCE`` and ``_RALLY``) exactly as an uploader sends them with MISSION_COUNT /
MISSION_ITEM_INT: sequence numbers from 0, one ``current`` item, and the ArduPilot home
placeholder at mission seq 0 when the vehicle is an ArduPilot one. File writers, readers and
the uploader all share it, so that a file read from another tool goes up exactly as mavplan's
own missions do.

Coordinates are kept as float degrees (``x`` = latitude, ``y`` = longitude) and turned into
the int32 degE7 fields of MISSION_ITEM_INT only at the message boundary (:meth:`MissionItem.x_int`).
Command and frame numbers always come from pymavlink's constants (the MAVLink 2 ``ardupilotmega``
dialect, :mod:`mavplan.dialect`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Iterable, Sequence

from mavplan.autopilots import MISSION_AUTOPILOTS, autopilot as autopilot_rules
from mavplan.errors import MavplanError
from mavplan.frame import GeoPoint
from mavplan.mission.item_checks import GLOBAL_FRAMES, INT32_MAX, INT32_MIN, xy_scale
from mavplan.dialect import MAV, command_name

MISSION = MAV.MAV_MISSION_TYPE_MISSION
FENCE = MAV.MAV_MISSION_TYPE_FENCE
RALLY = MAV.MAV_MISSION_TYPE_RALLY
MISSION_TYPE_NAMES = {MISSION: "mission", FENCE: "fence", RALLY: "rally"}

ENDS = ("rtl", "land", "loiter", "none")
ALT_FRAMES = {
    "relative": MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    "amsl": MAV.MAV_FRAME_GLOBAL,
    "terrain": MAV.MAV_FRAME_GLOBAL_TERRAIN_ALT,
}
# raw: the fitted fence round the raw obstacles (see mavplan.mission.fence_fit); none: no fence. The
# obstacles grown by the wingspan ("inflated") are gone: the path runs along them, so such a
# fence could never keep a margin from it.
FENCE_MODES = ("raw", "none")


FRAME_SYNONYMS = {
    MAV.MAV_FRAME_GLOBAL_INT: MAV.MAV_FRAME_GLOBAL,
    MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    MAV.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT: MAV.MAV_FRAME_GLOBAL_TERRAIN_ALT,
}
# Commands whose params 5-7 are a location (and whose altitude QGC records).
LOCATION_COMMANDS = frozenset({
    MAV.MAV_CMD_NAV_WAYPOINT, MAV.MAV_CMD_NAV_TAKEOFF, MAV.MAV_CMD_NAV_LAND,
    MAV.MAV_CMD_NAV_LOITER_UNLIM, MAV.MAV_CMD_NAV_LOITER_TIME, MAV.MAV_CMD_NAV_LOITER_TURNS,
    MAV.MAV_CMD_NAV_LOITER_TO_ALT, MAV.MAV_CMD_NAV_SPLINE_WAYPOINT, MAV.MAV_CMD_NAV_VTOL_TAKEOFF,
    MAV.MAV_CMD_NAV_VTOL_LAND, MAV.MAV_CMD_NAV_RALLY_POINT,
})
POLYGON_COMMANDS = (MAV.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, MAV.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION)
CIRCLE_COMMANDS = (MAV.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, MAV.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION)

# The vehicle class written into .plan files. Scenarios do not say what airframe flies them;
# the paper's vehicle (5 m/s, hovering at corners) is a multirotor.
DEFAULT_VEHICLE_TYPE = MAV.MAV_TYPE_QUADROTOR


class MissionError(MavplanError):
    """A mission that cannot be built or would not fit the autopilot: one line, exit code 2."""

    def __init__(self, where: str, problem: str):
        self.where = where
        self.problem = problem
        super().__init__(f"{where}: {problem}" if where else problem)


# --------------------------------------------------------------------------- items


def frame_name(frame: int) -> str:
    entry = MAV.enums["MAV_FRAME"].get(frame)
    return entry.name if entry is not None else str(frame)


def is_global(frame: int) -> bool:
    return frame in GLOBAL_FRAMES


def _same(a: float, b: float, tol: float) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= tol


@dataclass(frozen=True)
class MissionItem:
    """One MISSION_ITEM_INT, with x/y as float degrees for global frames (raw values otherwise)."""

    seq: int
    frame: int
    command: int
    current: int = 0
    autocontinue: int = 1
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: float = 0.0  # latitude (deg) in global frames
    y: float = 0.0  # longitude (deg) in global frames
    z: float = 0.0  # altitude (m) in the item's frame
    mission_type: int = MISSION

    # --- int32 fields of MISSION_ITEM_INT
    @property
    def x_int(self) -> int:
        """x as sent in MISSION_ITEM_INT: degE7 for global frames, the raw integer otherwise."""
        return _to_int(self.x, self.frame)

    @property
    def y_int(self) -> int:
        return _to_int(self.y, self.frame)

    @property
    def lat(self) -> float:
        return self.x

    @property
    def lon(self) -> float:
        return self.y

    @property
    def params(self) -> tuple[float, float, float, float, float, float, float]:
        """param1..param7 in the order QGC's ``params`` array and the devguide list them."""
        return (self.param1, self.param2, self.param3, self.param4, self.x, self.y, self.z)

    def replace(self, **changes: Any) -> "MissionItem":
        return dataclasses.replace(self, **changes)

    def close_to(self, other: "MissionItem", deg_tol: float = 1.5e-7, tol: float = 1e-4) -> bool:
        """Same item up to a file format's precision (degE7 rounding, float32 params)."""
        if (self.seq, self.command, self.current, self.autocontinue, self.mission_type) != \
                (other.seq, other.command, other.current, other.autocontinue, other.mission_type):
            return False
        if FRAME_SYNONYMS.get(self.frame, self.frame) != FRAME_SYNONYMS.get(other.frame, other.frame):
            return False
        if is_global(self.frame):
            if not (_same(self.x, other.x, deg_tol) and _same(self.y, other.y, deg_tol)):
                return False
        elif not (_same(self.x, other.x, tol * max(1.0, abs(other.x)))
                  and _same(self.y, other.y, tol * max(1.0, abs(other.y)))):
            return False
        pairs = [(self.param1, other.param1), (self.param2, other.param2), (self.param3, other.param3),
                 (self.param4, other.param4), (self.z, other.z)]
        # params are float32 on the wire: compare relative to their size
        return all(_same(a, b, tol * max(1.0, abs(b) if math.isfinite(b) else 1.0)) for a, b in pairs)

    # --- pymavlink messages
    def to_mavlink(self, target_system: int = 0, target_component: int = 0, dialect: Any = None):
        """A pymavlink MISSION_ITEM_INT message (with mission_type when the dialect is MAVLink 2)."""
        mav = dialect or MAV
        cls = mav.MAVLink_mission_item_int_message
        args = [target_system, target_component, self.seq, self.frame, self.command, self.current,
                self.autocontinue, self.param1, self.param2, self.param3, self.param4,
                self.x_int, self.y_int, self.z]
        if "mission_type" in cls.fieldnames:
            args.append(self.mission_type)
        elif self.mission_type != MISSION:
            raise MissionError("", "fence and rally items need MAVLink 2 (the mission_type field); "
                                   "use a MAVLink 2 dialect")
        return cls(*args)

    @classmethod
    def from_mavlink(cls, msg: Any) -> "MissionItem":
        """From a MISSION_ITEM_INT (degE7) or the float MISSION_ITEM message."""
        kind = msg.get_type()
        if kind == "MISSION_ITEM_INT":
            x: float = _from_int(msg.x, msg.frame)
            y: float = _from_int(msg.y, msg.frame)
        elif kind == "MISSION_ITEM":
            x, y = float(msg.x), float(msg.y)
        else:
            raise MissionError("", f"expected MISSION_ITEM_INT or MISSION_ITEM, got {kind}")
        return cls(seq=int(msg.seq), frame=int(msg.frame), command=int(msg.command), current=int(msg.current),
                   autocontinue=int(msg.autocontinue), param1=float(msg.param1), param2=float(msg.param2),
                   param3=float(msg.param3), param4=float(msg.param4), x=x, y=y, z=float(msg.z),
                   mission_type=int(getattr(msg, "mission_type", MISSION)))

    def describe(self) -> str:
        return f"{MISSION_TYPE_NAMES.get(self.mission_type, 'item')} item {self.seq} ({command_name(self.command)})"


def _to_int(value: float, frame: int) -> int:
    out = int(round(value * xy_scale(frame)))
    if not INT32_MIN <= out <= INT32_MAX:
        raise MissionError("", f"{value!r} does not fit the int32 field of MISSION_ITEM_INT")
    return out


def _from_int(value: int, frame: int) -> float:
    if is_global(frame):
        return value / 1e7
    if frame == MAV.MAV_FRAME_MISSION:
        return float(value)
    return value / 1e4


def renumber(items: Iterable[MissionItem], mission_type: int, current_at: int = 0) -> list[MissionItem]:
    """Sequence numbers 0..n-1, one ``current`` item and one mission_type, as uploads need.

    MAVSDK's uploader refuses a plan without exactly one current item or with mixed mission
    types (the reference notes, section 3); its .plan importer marks the first item of each
    part current, which mavplan follows so that imported and built items compare equal.
    """
    out = []
    for i, it in enumerate(items):
        out.append(it.replace(seq=i, current=1 if i == current_at else 0, mission_type=mission_type))
    return out


# --------------------------------------------------------------------------- the mission


def home_item(home: GeoPoint) -> MissionItem:
    """The placeholder ArduPilot keeps at mission seq 0 (NAV_WAYPOINT at home, AMSL).

    ArduPilot reserves command 0 for home: ``AP_MISSION_FIRST_REAL_COMMAND 1 // command #0
    reserved to hold home position`` (libraries/AP_Mission/AP_Mission.h), ``num_commands()``
    "includes offset 0, the home location", ``AP_Mission::read_cmd_from_storage`` answers
    index 0 with ``AP::ahrs().get_home()`` whatever was uploaded, and
    ``MissionItemProtocol_Waypoints::get_item`` "always allow[s] HOME to be read"
    (libraries/GCS_MAVLink). An upload must therefore start with a dummy item 0 that the
    vehicle overwrites; MAVSDK's importer adds the same NAV_WAYPOINT from plannedHomePosition
    for ArduPilot only (MAVSDK src/mavsdk/plugins/mission_raw/mission_import.cpp).
    """
    return MissionItem(seq=0, frame=MAV.MAV_FRAME_GLOBAL, command=MAV.MAV_CMD_NAV_WAYPOINT,
                       x=home.lat, y=home.lon, z=home.alt)


@dataclass
class Mission:
    """Mission, fence and rally item lists for one vehicle, ready for files or an upload."""

    autopilot: str  # "ardupilot" | "px4"
    home: GeoPoint  # planned home, altitude AMSL
    mission: list[MissionItem] = field(default_factory=list)
    fence: list[MissionItem] = field(default_factory=list)
    rally: list[MissionItem] = field(default_factory=list)
    cruise_speed: float | None = None
    hover_speed: float | None = None
    vehicle_type: int = DEFAULT_VEHICLE_TYPE
    # How build_mission fitted the fence (mavplan.mission.fence_fit.FittedFence): what was simplified or
    # left out. None for missions read from files.
    fence_report: Any = field(default=None, compare=False, repr=False)
    # What every fence edge keeps from the route, m (ArduPilot's FENCE_MARGIN must be no more):
    # from the fitting, or from a .plan that records it; None when unknown or without a fence.
    fence_margin: float | None = field(default=None, compare=False)
    # mission seq of each planned path point's item (-1: not flown to, e.g. a plane's climb-out),
    # and the vertical profile (mavplan.planning.profile) it was built with; None for missions from files
    point_seq: Any = field(default=None, compare=False, repr=False)
    profile: Any = field(default=None, compare=False, repr=False)
    end_note: str | None = field(default=None, compare=False, repr=False)  # a plane's default end, moved
    # where each item stands in the file it was read from (mavplan.mission.item_checks.ItemPlaces), so
    # that checks made for the vehicle name the file's field; None for built missions
    places: Any = field(default=None, compare=False, repr=False)

    @property
    def firmware_type(self) -> int:
        return MISSION_AUTOPILOTS[self.autopilot].mav_autopilot

    @property
    def has_home_item(self) -> bool:
        """ArduPilot missions carry home at seq 0; PX4 missions start with the first real item."""
        return autopilot_rules(self.autopilot).home_at_seq0

    def items(self, mission_type: int) -> list[MissionItem]:
        return {MISSION: self.mission, FENCE: self.fence, RALLY: self.rally}[mission_type]

    def planned_items(self) -> list[MissionItem]:
        """The mission items a user planned: without ArduPilot's home placeholder."""
        return self.mission[1:] if self.has_home_item and self.mission else list(self.mission)

    def to_mavlink(self, mission_type: int, target_system: int = 0, target_component: int = 0,
                   dialect: Any = None) -> list:
        """MISSION_ITEM_INT messages for one list, in sequence order."""
        return [it.to_mavlink(target_system, target_component, dialect) for it in self.items(mission_type)]

    @classmethod
    def assemble(cls, autopilot: str, home: GeoPoint, planned: Sequence[MissionItem],
                 fence: Sequence[MissionItem] = (), rally: Sequence[MissionItem] = (), **kw: Any) -> "Mission":
        """Number the lists for the autopilot, adding ArduPilot's home item at mission seq 0."""
        if autopilot not in MISSION_AUTOPILOTS:
            raise MissionError("", f"unknown autopilot {autopilot!r} (expected {' or '.join(MISSION_AUTOPILOTS)})")
        if autopilot_rules(autopilot).home_at_seq0:
            items = renumber([home_item(home), *planned], MISSION, current_at=1)
        else:
            items = renumber(planned, MISSION)
        return cls(autopilot, home, items, renumber(fence, FENCE), renumber(rally, RALLY), **kw)


__all__ = ["MissionItem", "Mission", "MissionError", "home_item", "renumber", "frame_name", "is_global",
           "MISSION", "FENCE", "RALLY", "MISSION_TYPE_NAMES", "ALT_FRAMES", "ENDS", "FENCE_MODES",
           "LOCATION_COMMANDS", "FRAME_SYNONYMS", "POLYGON_COMMANDS", "CIRCLE_COMMANDS", "DEFAULT_VEHICLE_TYPE"]
