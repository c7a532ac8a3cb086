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
dialect, :mod:`mavplan.mavlink.dialect`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Iterable, Sequence

from mavplan.errors import MavplanError
from mavplan.frame import GeoPoint
from mavplan.mavlink.dialect import MAV

if TYPE_CHECKING:  # pragma: no cover - typing only
    import numpy as np

    from mavplan.scenario import Scenario
    from mavplan.world import World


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
# raw: the fitted fence round the raw obstacles (see mavplan.fence); none: no fence. The
# obstacles grown by the wingspan ("inflated") are gone: the path runs along them, so such a
# fence could never keep a margin from it.
FENCE_MODES = ("raw", "none")

FIRMWARE_TYPES = {"ardupilot": MAV.MAV_AUTOPILOT_ARDUPILOTMEGA, "px4": MAV.MAV_AUTOPILOT_PX4}

# Frames whose x/y are latitude/longitude (degE7 in MISSION_ITEM_INT). The *_INT frames are
# synonyms of the plain ones since MAVLink 2024-03 (common.xml, MAV_FRAME "superseded").
GLOBAL_FRAMES = frozenset({
    MAV.MAV_FRAME_GLOBAL, MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV.MAV_FRAME_GLOBAL_TERRAIN_ALT,
    MAV.MAV_FRAME_GLOBAL_INT, MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, MAV.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
})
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

INT32_MAX = 2**31 - 1
INT32_MIN = -(2**31)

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


def command_name(command: int) -> str:
    """``MAV_CMD_NAV_WAYPOINT`` for 16, or the number if pymavlink does not know it."""
    entry = MAV.enums["MAV_CMD"].get(command)
    return entry.name if entry is not None and not entry.name.endswith("_ENUM_END") else str(command)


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
    if is_global(frame):
        out = int(round(value * 1e7))
    elif frame == MAV.MAV_FRAME_MISSION:
        out = int(round(value))
    else:  # local frames: metres * 1e4 (MISSION_ITEM_INT field doc)
        out = int(round(value * 1e4))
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
    # How build_mission fitted the fence (mavplan.fence.FittedFence): what was simplified or
    # left out. None for missions read from files.
    fence_report: Any = field(default=None, compare=False, repr=False)
    # mission seq of each planned path point's item (-1: not flown to, e.g. a plane's climb-out),
    # and the vertical profile (mavplan.profile) it was built with; None for missions from files
    point_seq: Any = field(default=None, compare=False, repr=False)
    profile: Any = field(default=None, compare=False, repr=False)

    @property
    def firmware_type(self) -> int:
        return FIRMWARE_TYPES[self.autopilot]

    @property
    def has_home_item(self) -> bool:
        """ArduPilot missions carry home at seq 0; PX4 missions start with the first real item."""
        return self.autopilot == "ardupilot"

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
        if autopilot not in FIRMWARE_TYPES:
            raise MissionError("", f"unknown autopilot {autopilot!r} (expected ardupilot or px4)")
        if autopilot == "ardupilot":
            items = renumber([home_item(home), *planned], MISSION, current_at=1)
        else:
            # PX4 keeps every item as a real one from seq 0: MavlinkMissionManager stores and
            # serves item ``seq`` at dataman index ``seq`` with no home entry
            # (src/modules/mavlink/mavlink_mission.cpp, send_mission_item / handle_mission_item).
            items = renumber(planned, MISSION)
        return cls(autopilot, home, items, renumber(fence, FENCE), renumber(rally, RALLY), **kw)


# --------------------------------------------------------------------------- options and limits


@dataclass(frozen=True)
class Limits:
    """How many items an autopilot stores; every one is checked before a file is written."""

    max_mission_items: int
    max_fence_items: int
    max_polygon_vertices: int
    max_rally_items: int


# Defaults per autopilot, from the firmware sources (override on the command line):
# - PX4 mission: Kconfig NUM_MISSION_ITEMS_SUPPORTED "default 500" (src/modules/dataman/Kconfig).
#   PX4 fence: DM_KEY_FENCE_POINTS_MAX = 64 and rally DM_KEY_SAFE_POINTS_MAX = 8
#   (src/modules/dataman/dataman.h, non-constrained boards).
# - ArduPilot mission: AP_Mission::num_commands_max() is storage/15 bytes, board dependent,
#   and counts home; 500 is a conservative default. ArduPilot fence:
#   AC_PolyFence_loader::max_items() = MIN(255, storage / 8) and AC_PolyFenceItem::vertex_count
#   is a uint8_t (libraries/AC_Fence/AC_PolyFence_loader.*): 255 is the firmware's hard cap
#   for both; smaller boards store fewer (the source notes "84 items on PixHawk"), which
#   --max-fence-items 84 checks. ArduPilot rally storage is board dependent too.
DEFAULT_LIMITS = {
    "px4": Limits(max_mission_items=500, max_fence_items=64, max_polygon_vertices=64, max_rally_items=8),
    "ardupilot": Limits(max_mission_items=500, max_fence_items=255, max_polygon_vertices=255, max_rally_items=10),
}
MAX_FENCE_MARGIN_M = 100.0  # ArduPilot's FENCE_MARGIN @Range 1 10; beyond 100 m no street fits
MIN_POLYGON_VERTICES = 3  # common.xml MAV_CMD_NAV_FENCE_POLYGON_VERTEX_*: "Minimum of 3 vertices"


@dataclass(frozen=True)
class MissionOptions:
    """What `--end`, `--alt-frame`, `--fence`, `--speed-item` and the `--max-*` flags chose."""

    end: str | None = None  # None: the query's, the scenario's or the vehicle's default (mavplan.legs)
    loiter_radius: float = 0.0  # end="loiter": circle radius, m (0: the autopilot's default)
    alt_frame: str = "relative"
    fence: str = "raw"
    speed_item: bool = True
    max_items: int | None = None
    max_fence_items: int | None = None
    max_polygon_vertices: int | None = None
    max_rally_items: int | None = None
    fence_margin: float = 2.0  # m every fence edge keeps from the route (ArduPilot FENCE_MARGIN default)

    def __post_init__(self) -> None:
        for name, value, allowed in (("end", self.end or "rtl", ENDS), ("alt_frame", self.alt_frame, tuple(ALT_FRAMES)),
                                     ("fence", self.fence, FENCE_MODES)):
            if value not in allowed:
                raise MissionError("options", f"{name} must be one of {', '.join(allowed)}, got {value!r}")
        for name in ("max_items", "max_fence_items", "max_polygon_vertices", "max_rally_items"):
            value = getattr(self, name)
            if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 0):
                raise MissionError("options", f"{name} must be a non-negative integer, got {value!r}")
        if isinstance(self.fence_margin, bool) or not isinstance(self.fence_margin, (int, float)) \
                or not 0 <= self.fence_margin <= MAX_FENCE_MARGIN_M:
            raise MissionError("options", f"--fence-margin must be 0 to {MAX_FENCE_MARGIN_M:g} m, "
                                          f"got {self.fence_margin!r}")

    def limits(self, autopilot: str) -> Limits:
        base = DEFAULT_LIMITS[autopilot]
        return Limits(
            self.max_items if self.max_items is not None else base.max_mission_items,
            self.max_fence_items if self.max_fence_items is not None else base.max_fence_items,
            self.max_polygon_vertices if self.max_polygon_vertices is not None else base.max_polygon_vertices,
            self.max_rally_items if self.max_rally_items is not None else base.max_rally_items,
        )


def check_mission(mission: Mission, limits: Limits | None = None, where: str = "mission") -> None:
    """Everything an autopilot would refuse, as one clear error, before anything is written."""
    limits = limits or DEFAULT_LIMITS[mission.autopilot]
    for items, limit, flag, kind, hint in (
            (mission.mission, limits.max_mission_items, "--max-items", "mission", ""),
            (mission.fence, limits.max_fence_items, "--max-fence-items", "fence",
             "; --fence none leaves the fence out"),
            (mission.rally, limits.max_rally_items, "--max-rally-items", "rally", "")):
        if len(items) > limit:
            raise MissionError(where, f"the {kind} has {len(items)} items, more than the limit of {limit} for "
                                      f"{mission.autopilot} ({flag} N if this vehicle stores more{hint})")
    for it in (*mission.mission, *mission.fence, *mission.rally):
        check_item(it, where)
    for shape in fence_shapes(mission.fence, where):
        if shape.kind == "polygon":
            check_polygon_size(len(shape.points), limits, where, f"fence polygon at item {shape.first_seq}")
    if mission.autopilot == "px4":
        for it in mission.mission:
            if FRAME_SYNONYMS.get(it.frame, it.frame) == MAV.MAV_FRAME_GLOBAL_TERRAIN_ALT:
                # PX4 MavlinkMissionManager::parse_mavlink_mission_item accepts only GLOBAL,
                # GLOBAL_RELATIVE_ALT (and their _INT forms) and MISSION; anything else is
                # MAV_MISSION_UNSUPPORTED_FRAME (src/modules/mavlink/mavlink_mission.cpp).
                raise MissionError(where, f"{it.describe()}: PX4 rejects terrain-relative frames "
                                          "(MAV_MISSION_UNSUPPORTED_FRAME); use --alt-frame relative or amsl")


def check_polygon_size(n: int, limits: Limits, where: str, what: str) -> None:
    if n < MIN_POLYGON_VERTICES:
        raise MissionError(where, f"{what} has {n} vertices; a fence polygon needs at least {MIN_POLYGON_VERTICES}")
    if n > limits.max_polygon_vertices:
        raise MissionError(where, f"{what} has {n} vertices, more than the {limits.max_polygon_vertices} a fence "
                                  "polygon may have (--max-fence-vertices N if this vehicle takes more)")


# MISSION_ITEM_INT's param1..4 and z are float32: a larger finite double becomes inf on the wire.
FLOAT32_MAX = 3.4028234663852886e38
# ArduPilot answers a location item with |z| >= 83000 m with MAV_MISSION_INVALID_PARAM7
# (AP_Mission::mavlink_int_to_mission_cmd, LOCATION_ALT_MAX_M in libraries/AP_Common/Location.h);
# PX4 stores the float, but no vehicle flies there: the bound holds for both.
MAX_ITEM_ALTITUDE_M = 83_000.0


def check_item(it: MissionItem, where: str = "mission") -> None:
    """Finite values that fit their MAVLink fields: params and altitude in float32, an
    altitude ArduPilot accepts, latitude/longitude on the globe and x/y that fit int32 degE7."""
    from mavplan.humanize import degrees, number

    for name in ("param1", "param2", "param3", "param4"):
        value = getattr(it, name)
        if math.isinf(value):
            raise MissionError(where, f"{it.describe()}: {name} is infinite")
        if abs(value) > FLOAT32_MAX:
            raise MissionError(where, f"{it.describe()}: {name} {number(value)} does not fit MAVLink's float32 field")
    if not math.isfinite(it.z):
        raise MissionError(where, f"{it.describe()}: altitude {number(it.z)} is not a finite number")
    if is_global(it.frame) and abs(it.z) >= MAX_ITEM_ALTITUDE_M:
        raise MissionError(where, f"{it.describe()}: altitude {number(it.z)} m is beyond the +-{number(MAX_ITEM_ALTITUDE_M)}"
                                  " m ArduPilot accepts (MAV_MISSION_INVALID_PARAM7)")
    if abs(it.z) > FLOAT32_MAX:
        raise MissionError(where, f"{it.describe()}: z {number(it.z)} does not fit MAVLink's float32 field")
    if is_global(it.frame):
        for name, value, bound in (("latitude", it.x, 90.0), ("longitude", it.y, 180.0)):
            if not math.isfinite(value):
                raise MissionError(where, f"{it.describe()}: {name} {number(value)} is not a finite number")
            if abs(value) > bound:
                raise MissionError(where, f"{it.describe()}: {name} {degrees(value)} is outside +-{bound:g} degrees")
            e7 = round(value * 1e7)
            if not INT32_MIN <= e7 <= INT32_MAX:  # unreachable after the bound check; kept as the real contract
                raise MissionError(where, f"{it.describe()}: {name} {number(value)} does not fit int32 degE7")
    else:
        for name, value in (("x", it.x), ("y", it.y)):
            if not math.isfinite(value):
                raise MissionError(where, f"{it.describe()}: {name} {number(value)} is not a finite number")
            try:
                _to_int(value, it.frame)
            except MissionError:
                raise MissionError(where, f"{it.describe()}: {name} {number(value)} does not fit the int32 field") from None


# --------------------------------------------------------------------------- fence shapes


@dataclass(frozen=True)
class FenceShape:
    """A fence polygon (vertices lat/lon) or circle, read back from consecutive fence items."""

    kind: str  # "polygon" | "circle"
    inclusion: bool
    points: tuple[tuple[float, float], ...] = ()  # (lat, lon), polygon only
    center: tuple[float, float] | None = None  # (lat, lon), circle only
    radius: float | None = None
    first_seq: int = 0


def fence_shapes(items: Sequence[MissionItem], where: str = "fence") -> list[FenceShape]:
    """Group fence items into polygons and circles, checking vertex counts as autopilots do.

    Polygon vertices "must be sent sequentially, each with param1 set to the total number of
    vertices" (common.xml); ArduPilot's AC_PolyFence_loader::validate_fence refuses anything else.
    Return points and unknown commands are skipped, not shapes.
    """
    out: list[FenceShape] = []
    i = 0
    while i < len(items):
        it = items[i]
        if it.command in POLYGON_COMMANDS:
            n = int(round(it.param1))
            if n < MIN_POLYGON_VERTICES:
                raise MissionError(where, f"{it.describe()}: polygon vertex count {it.param1:g} is below "
                                          f"{MIN_POLYGON_VERTICES}")
            group = items[i:i + n]
            if len(group) < n or any(g.command != it.command or int(round(g.param1)) != n for g in group):
                raise MissionError(where, f"{it.describe()}: expected {n} consecutive vertices of the same "
                                          "polygon with param1 = vertex count")
            out.append(FenceShape("polygon", it.command == MAV.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                                  points=tuple((g.x, g.y) for g in group), first_seq=it.seq))
            i += n
        elif it.command in CIRCLE_COMMANDS:
            out.append(FenceShape("circle", it.command == MAV.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
                                  center=(it.x, it.y), radius=float(it.param1), first_seq=it.seq))
            i += 1
        else:
            i += 1
    return out


def fence_items_from_shapes(shapes: Iterable[FenceShape]) -> list[MissionItem]:
    """Fence items for polygons and circles.

    Frame GLOBAL and autocontinue 0, as MAVSDK's .plan importer makes them: a fence item is
    not flown, so there is nothing to continue to (the same holds for rally points).
    """
    out: list[MissionItem] = []
    for s in shapes:
        if s.kind == "polygon":
            cmd = POLYGON_COMMANDS[0] if s.inclusion else POLYGON_COMMANDS[1]
            n = len(s.points)
            out.extend(MissionItem(seq=0, frame=MAV.MAV_FRAME_GLOBAL, command=cmd, autocontinue=0,
                                   param1=float(n), x=lat, y=lon, mission_type=FENCE) for lat, lon in s.points)
        else:
            cmd = CIRCLE_COMMANDS[0] if s.inclusion else CIRCLE_COMMANDS[1]
            assert s.center is not None and s.radius is not None
            out.append(MissionItem(seq=0, frame=MAV.MAV_FRAME_GLOBAL, command=cmd, autocontinue=0,
                                   param1=float(s.radius), x=s.center[0], y=s.center[1], mission_type=FENCE))
    return out


# --------------------------------------------------------------------------- builders


def build_mission(scenario: Scenario, path_xy: np.ndarray, options: MissionOptions = MissionOptions(),
                  world: "World | None" = None, query: int | None = None,
                  legs: Sequence[tuple[int, Any]] | None = None, check_flight: bool = True) -> Mission:
    """Mission, fence and rally for a smoothed path (local metres), checked against the limits.

    Home is the path's first point. The waypoints fly with the settings of ``query``
    (mavplan.legs: its altitude, speed, hold, acceptance radius, yaw and end), or, for a path
    made of several legs (`mavplan fly`), with ``legs``: (first path index, LegSettings) pairs.
    ``world`` (built from the scenario at the query's altitude when not given) supplies free
    space, the obstacles that block there (only those are fenced) and the ones flown over;
    ``check_flight`` checks that what the vehicle flies beyond the path - a plane's climb-out
    and its loiter circle, the way home - is free, and that no climb or descent passes too low
    over an obstacle (mavplan.profile); off only for the size checks that commands make before
    planning.
    """
    import numpy as np

    from mavplan.flight_items import flight_items
    from mavplan.legs import leg_settings
    from mavplan.profile import vertical_profile
    from mavplan.vehicles import MAV_TYPES

    where = f"{scenario.file}: mission"
    path = _check_path(path_xy, where)
    frame = ALT_FRAMES[options.alt_frame]
    vehicle = scenario.vehicle
    autopilot = vehicle.autopilot
    if autopilot == "px4" and options.alt_frame == "terrain":
        # See check_mission: PX4 answers terrain frames with MAV_MISSION_UNSUPPORTED_FRAME.
        raise MissionError(where, "PX4 does not accept terrain-relative mission items "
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

    limits = options.limits(autopilot)
    route_path = profile.track if vehicle.type == "plane" else path
    fitted = fit_mission_fence(scenario, route_path, options, limits, world, where, end=last.end,
                               loiter=_loiter_ring(path, last, vehicle))
    fence = fence_items(scenario, fitted)
    rally = build_rally(scenario)
    mission = Mission.assemble(autopilot, home, built.items, fence, rally, cruise_speed=float(point_legs[0].speed),
                               hover_speed=float(point_legs[0].speed), vehicle_type=MAV_TYPES[vehicle.type])
    mission.fence_report = fitted
    offset_seq = 1 if mission.has_home_item else 0
    mission.point_seq = np.where(built.point_item >= 0, built.point_item + offset_seq, -1)
    mission.profile = profile
    check_mission(mission, limits, where)
    return mission


def _loiter_ring(path: np.ndarray, leg, vehicle) -> np.ndarray | None:
    """The circle a vehicle ending with a loiter flies round the goal (None: no loiter, or the
    autopilot's own radius, which mavplan cannot know)."""
    import numpy as np

    if leg.end != "loiter" or not leg.loiter_radius:
        return None
    t = np.linspace(0.0, 2 * np.pi, 73)
    return path[-1] + leg.loiter_radius * np.c_[np.cos(t), np.sin(t)]


def _check_turns(vehicle, profile, last, where: str) -> None:
    """A plane or VTOL cannot turn tighter than its turn radius at the leg's speed: a mission
    that asks it to is refused (it would overshoot the corner, towards whatever is there)."""
    from mavplan.humanize import metres, number, point
    from mavplan.vehicles import flyable_radius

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
    import numpy as np

    from mavplan.humanize import metres, point
    from mavplan.profile import conflicts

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
        raise MissionError(where, f"the {metres(last.loiter_radius)} loiter circle round the goal {point(path[-1])} is "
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
    import numpy as np

    from mavplan.fence import route_geometry

    lines = [path]
    if end == "rtl" and len(path) > 1 and _straight_return_free(scenario, _world(scenario, world), path):
        lines += [np.stack([path[-1], target]) for target in _return_targets(scenario, path)]
    if loiter is not None:
        lines.append(loiter)
    return route_geometry(lines, list(scenario.rally))


def fit_mission_fence(scenario: Scenario, path: np.ndarray | None, options: MissionOptions, limits: Limits,
                      world: "World | None" = None, where: str = "fence", end: str | None = None,
                      loiter: np.ndarray | None = None):
    """The fence fitted to the autopilot's limits round the route (mavplan.fence), or None
    with --fence none. Without a path, only the limits and the area are considered. Only the
    obstacles that block in ``world`` are fenced: those flown over are left out."""
    if options.fence == "none":
        return None
    from mavplan.fence import fit_fence, route_geometry

    end = end or options.end or "rtl"
    route = mission_route(scenario, world, path, end, loiter) if path is not None else route_geometry([])
    return fit_fence(fenced_scenario(scenario, world), route, limits.max_fence_items, limits.max_polygon_vertices,
                     options.fence_margin, where)


def fenced_scenario(scenario: Scenario, world: "World | None") -> Scenario:
    """The scenario with only the obstacles that block in ``world``: what the fence holds."""
    if world is None or not world.overflown:
        return scenario
    return dataclasses.replace(scenario, obstacles=tuple(world.obstacles))


def fence_items(scenario: Scenario, fitted) -> list[MissionItem]:
    """Fence items for a fitted fence: the area as inclusion polygon, then the exclusion
    polygons, then the exclusion circles (the order a .plan file stores and MAVSDK's importer
    returns them, so both give the same sequence numbers)."""
    import numpy as np

    if fitted is None:
        return []
    frame = scenario.frame
    shapes: list[FenceShape] = []

    def polygon(ring: np.ndarray, inclusion: bool) -> FenceShape:
        lat, lon = frame.to_geodetic(np.asarray(ring, float))
        return FenceShape("polygon", inclusion, points=tuple((float(a), float(b)) for a, b in zip(lat, lon)))

    shapes.append(polygon(fitted.inclusion, True))
    for s in fitted.shapes:
        if s.kind == "polygon":
            shapes.append(polygon(s.ring, False))
        else:
            lat, lon = frame.to_geodetic(np.asarray(s.center, float))
            shapes.append(FenceShape("circle", False, center=(float(lat), float(lon)), radius=float(s.radius)))
    return fence_items_from_shapes(shapes)


def _return_targets(scenario: Scenario, path: np.ndarray) -> np.ndarray:
    """Where RTL from the path's end may go: ArduPilot and PX4 return to the nearest of home
    and the rally points, so home and every rally point nearer than home."""
    import numpy as np

    end, home = path[-1], path[0]
    targets = [home]
    if scenario.rally:
        rally = np.asarray(scenario.rally, float).reshape(-1, 2)
        targets += list(rally[np.linalg.norm(rally - end, axis=1) <= np.linalg.norm(home - end)])
    return np.asarray(targets, float)


def _straight_return_free(scenario: Scenario, world: "World", path: np.ndarray) -> bool:
    """Whether RTL from the path's end flies a free straight line to every target it may choose."""
    import numpy as np

    end = path[-1]
    to = _return_targets(scenario, path)
    return bool(world.segments_free(np.repeat(end[None], len(to), 0), to).all())


def _world(scenario: Scenario, world: "World | None", altitude: float | None = None) -> "World":
    if world is not None:
        return world
    from mavplan.world import World  # local: world imports scenario, not the other way round

    return World.from_scenario(scenario, altitude=altitude)


def _check_path(path_xy: Any, where: str) -> np.ndarray:
    import numpy as np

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
    circles, fitted to ``limits`` round the planned path (mavplan.fence: every shape contains
    its raw obstacles and keeps ``options.fence_margin`` from the route). Without a path the
    fence is fitted to the limits alone."""
    path = None if path_xy is None else _check_path(path_xy, where)
    return fence_items(scenario, fit_mission_fence(scenario, path, options, limits, world, where))


def rally_item(lat: float, lon: float, alt: float) -> MissionItem:
    """A rally point; altitude above home (frame GLOBAL_RELATIVE_ALT, as QGC and MAVSDK send it)."""
    return MissionItem(seq=0, frame=MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT, command=MAV.MAV_CMD_NAV_RALLY_POINT,
                       autocontinue=0, x=lat, y=lon, z=alt, mission_type=RALLY)


def build_rally(scenario: Scenario) -> list[MissionItem]:
    """Rally points at the vehicle altitude above home (frame GLOBAL_RELATIVE_ALT, as QGC/MAVSDK)."""
    import numpy as np

    if not scenario.rally:
        return []
    lat, lon = scenario.frame.to_geodetic(np.asarray(scenario.rally, float).reshape(-1, 2))
    return [rally_item(float(a), float(b), float(scenario.vehicle.altitude))
            for a, b in zip(np.atleast_1d(lat), np.atleast_1d(lon))]


__all__ = [
    "MissionItem", "Mission", "MissionOptions", "MissionError", "Limits", "DEFAULT_LIMITS", "FenceShape",
    "build_mission", "build_fence", "build_rally", "fit_mission_fence", "fence_items", "mission_route", "rally_item", "check_mission", "check_item", "fence_shapes",
    "fence_items_from_shapes", "home_item", "renumber", "command_name", "frame_name", "is_global",
    "MISSION", "FENCE", "RALLY", "ALT_FRAMES", "ENDS", "FENCE_MODES", "FIRMWARE_TYPES", "LOCATION_COMMANDS",
]
