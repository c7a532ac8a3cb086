"""What a mission, fence or rally item must be to become a MISSION_ITEM_INT: the one checker
that every file reader, the mission builder and the uploader use, so each rule is written once.

It needs only pymavlink's dialect enums and the standard library: checking a file costs no
numpy or pyproj. :func:`item_problem` names the first field of an item that cannot be sent as
a :class:`~mavplan.mission.model.MissionItem` attribute and a problem that reads after the field's
name; each reader turns the attribute into its own field name (:class:`Place`), so a message
names the JSON path or the line and column of the file, and the mission builder names the
item (:func:`mavplan.mission.checks.check_item`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import TYPE_CHECKING, Mapping

from mavplan.humanize import degrees, number
from mavplan.dialect import MAV

if TYPE_CHECKING:  # pragma: no cover
    from mavplan.mission.model import Mission, MissionItem

# Frames whose x/y are latitude/longitude (degE7 in MISSION_ITEM_INT). The *_INT frames are
# synonyms of the plain ones since MAVLink 2024-03 (common.xml, MAV_FRAME "superseded").
GLOBAL_FRAMES = frozenset({
    MAV.MAV_FRAME_GLOBAL, MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV.MAV_FRAME_GLOBAL_TERRAIN_ALT,
    MAV.MAV_FRAME_GLOBAL_INT, MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, MAV.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
})
INT32_MAX = 2**31 - 1
INT32_MIN = -(2**31)
# MISSION_ITEM_INT's param1..4 and z are float32: a larger finite double becomes inf on the wire.
FLOAT32_MAX = 3.4028234663852886e38
# ArduPilot answers a location item with |z| >= 83000 m with MAV_MISSION_INVALID_PARAM7
# (AP_Mission::mavlink_int_to_mission_cmd, LOCATION_ALT_MAX_M in libraries/AP_Common/Location.h);
# PX4 stores the float, but no vehicle flies there: the bound holds for both.
MAX_ITEM_ALTITUDE_M = 83_000.0
# MISSION_COUNT.count and MISSION_ITEM_INT.seq are uint16: a list holds at most 65535 items.
MAX_LIST_ITEMS = 65535
BINARY_FIELDS = ("current", "autocontinue")  # uint8 fields that MAVLink defines as 0 or 1
PARAMS = ("param1", "param2", "param3", "param4")


def xy_scale(frame: int) -> float:
    """What MISSION_ITEM_INT multiplies x and y by: degE7 for global frames, the raw integer
    for frame MISSION, metres * 1e4 for local frames (MISSION_ITEM_INT field doc)."""
    if frame in GLOBAL_FRAMES:
        return 1e7
    return 1.0 if frame == MAV.MAV_FRAME_MISSION else 1e4


def fits_int32(value: float, frame: int) -> bool:
    return math.isfinite(value) and INT32_MIN <= round(value * xy_scale(frame)) <= INT32_MAX


def enum_name(enum: str, value: int) -> str | None:
    """The name of ``value`` in a MAVLink enum (MAV_CMD, MAV_FRAME, ...), None if it has none."""
    entry = MAV.enums[enum].get(value)
    return None if entry is None or entry.name.endswith("_ENUM_END") else entry.name


@lru_cache(maxsize=None)
def nan_allowed(command: int, index: int) -> bool:
    """Whether MAVLink lets param ``index`` (1-4) of ``command`` be NaN: where the command does
    not use it ("Empty", "Reserved", no description) or its description gives NaN a meaning
    ("NaN to use the current system yaw heading mode")."""
    entry = MAV.enums["MAV_CMD"].get(command)
    text = (entry.param.get(index, "") if entry is not None else "").strip().lower()
    return not text or text.startswith(("empty", "reserved")) or "nan" in text


def name_of(it: "MissionItem", attr: str) -> str:
    """The attribute's name in words: x and y are latitude and longitude in global frames."""
    if attr == "z":
        return "altitude"
    if attr in ("x", "y") and it.frame in GLOBAL_FRAMES:
        return "latitude" if attr == "x" else "longitude"
    return attr


def item_problem(it: "MissionItem") -> tuple[str, str] | None:
    """(attribute, problem) for the first field of ``it`` that MISSION_ITEM_INT cannot carry
    as MAVLink defines it, or None. The problem starts with the value: "77 is not a MAV_FRAME"."""
    if enum_name("MAV_CMD", it.command) is None:
        return "command", f"{number(it.command)} is not a MAV_CMD"
    if enum_name("MAV_FRAME", it.frame) is None:
        return "frame", f"{number(it.frame)} is not a MAV_FRAME"
    for attr in BINARY_FIELDS:
        if getattr(it, attr) not in (0, 1):
            return attr, f"{number(getattr(it, attr))} is neither 0 nor 1"
    for k, attr in enumerate(PARAMS, start=1):
        value = getattr(it, attr)
        if math.isinf(value):
            return attr, f"{number(value)} is infinite"
        if math.isnan(value) and not nan_allowed(it.command, k):
            return attr, f"NaN (null) where {enum_name('MAV_CMD', it.command)} needs a number"
        if abs(value) > FLOAT32_MAX:
            return attr, f"{number(value)} does not fit MAVLink's float32 field"
    glob = it.frame in GLOBAL_FRAMES
    for attr, bound in (("x", 90.0), ("y", 180.0)):
        value = getattr(it, attr)
        if not math.isfinite(value):
            return attr, f"{number(value)} is not a finite number"
        if glob and abs(value) > bound:
            return attr, f"{degrees(value)} is outside +-{bound:g} degrees"
        if not fits_int32(value, it.frame):  # after the bound check only a local frame gets here
            return attr, f"{number(value)} does not fit the int32 field (x {number(xy_scale(it.frame))})"
    if not math.isfinite(it.z):
        return "z", f"{number(it.z)} is not a finite number"
    if glob and abs(it.z) >= MAX_ITEM_ALTITUDE_M:
        return "z", (f"{number(it.z)} m is beyond the +-{number(MAX_ITEM_ALTITUDE_M)} m ArduPilot accepts "
                     "(MAV_MISSION_INVALID_PARAM7)")
    if abs(it.z) > FLOAT32_MAX:
        return "z", f"{number(it.z)} does not fit MAVLink's float32 field"
    return None


def count_problem(n: int, home_item: bool = False) -> str | None:
    """Why a list of ``n`` items (ArduPilot's home item included) cannot be numbered, or None."""
    if n <= MAX_LIST_ITEMS:
        return None
    with_home = " with the home item ArduPilot keeps at seq 0" if home_item else ""
    return (f"{n} items{with_home}: more than the {MAX_LIST_ITEMS} that MAVLink's 16-bit sequence numbers "
            "can number")


# --------------------------------------------------------------------------- where an item is in its file


@dataclass(frozen=True)
class Place:
    """Where an item stands in its file: ``prefix`` (``mission.items[2]``, ``line 4``) and the
    file's name for each attribute, joined to the prefix (``.frame``, ``: frame``)."""

    prefix: str
    names: Mapping[str, str]

    def field(self, attr: str) -> str:
        return self.prefix + self.names.get(attr, "")


@dataclass
class ItemPlaces:
    """Where each item of a mission read from a file stands in that file, so that a check made
    later (for the vehicle) names the file's own field. ``mission`` holds the planned items
    (without ArduPilot's home item, whose place is ``home``)."""

    label: str
    home: Place | None = None
    lists: dict[int, list[Place]] = field(default_factory=dict)
    count_field: dict[int, str] = field(default_factory=dict)  # mission type -> the field holding the list

    def place(self, mission: "Mission", mission_type: int, seq: int) -> Place | None:
        index = seq
        if mission_type == MAV.MAV_MISSION_TYPE_MISSION and mission.has_home_item:
            if seq == 0:
                return self.home
            index = seq - 1
        places = self.lists.get(mission_type, [])
        return places[index] if 0 <= index < len(places) else None


__all__ = ["item_problem", "count_problem", "nan_allowed", "name_of", "enum_name", "xy_scale", "fits_int32",
           "Place", "ItemPlaces", "GLOBAL_FRAMES", "MAX_LIST_ITEMS", "FLOAT32_MAX", "MAX_ITEM_ALTITUDE_M",
           "INT32_MIN", "INT32_MAX"]
