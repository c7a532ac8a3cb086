"""The MAVLink 2 dialect every mavplan link speaks, and small helpers to build messages.

pymavlink picks MAVLink 1 unless told otherwise (``mavutil`` loads ``dialects.v10`` when the
MAVLINK20 environment variable is unset), and MAVLink 1 has no ``mission_type`` field: fence
and rally transfers need MAVLink 2 (ArduPilot answers them over MAVLink 1 with "Need mavlink2
for item transfer", MissionItemProtocol::mavlink2_requirement_met). So mavplan always uses
the MAVLink 2 ``ardupilotmega`` dialect (a superset of ``common``), from pymavlink directly.
"""

from __future__ import annotations

import os
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as DIALECT

MAV = DIALECT
DIALECT_NAME = "ardupilotmega"

# A ground station's identity, as QGroundControl's: system 255, MAV_COMP_ID_MISSIONPLANNER.
GCS_SYSTEM = 255
GCS_COMPONENT = MAV.MAV_COMP_ID_MISSIONPLANNER

MISSION_MESSAGES = frozenset({
    "MISSION_COUNT", "MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ITEM", "MISSION_ITEM_INT",
    "MISSION_ACK", "MISSION_REQUEST_LIST", "MISSION_CLEAR_ALL",
})


def use_mavlink2() -> None:
    """Make ``pymavlink.mavutil`` connections speak MAVLink 2 with this dialect.

    mavutil chooses the wire protocol from the MAVLINK20 environment variable when a dialect
    is set (``mavutil.set_dialect``); connections made afterwards build their parser from it.
    """
    os.environ["MAVLINK20"] = "1"
    from pymavlink import mavutil

    if mavutil.mavlink is not DIALECT:
        mavutil.set_dialect(DIALECT_NAME)


def message(name: str, src: tuple[int, int] | None = None, **fields: Any):
    """A pymavlink message by name (``message("MISSION_ACK", type=0, ...)``), with fields that
    are not given set to 0. ``src`` stamps a header as if the message had been received from
    (system, component), which the sans-I/O protocol tests use."""
    cls = getattr(MAV, f"MAVLink_{name.lower()}_message")
    values = [fields.pop(f, 0) for f in cls.fieldnames]
    if fields:
        raise TypeError(f"{name} has no field(s) {', '.join(fields)}")
    msg = cls(*values)
    if src is not None:
        stamp(msg, *src)
    return msg


def stamp(msg, system: int, component: int):
    """Give a message a header from (system, component): what decoding a received one does."""
    msg._header = MAV.MAVLink_header(msg.id, srcSystem=system, srcComponent=component)
    return msg


def source(msg) -> tuple[int, int]:
    return msg.get_srcSystem(), msg.get_srcComponent()


def result_name(result: int) -> str:
    """``MAV_MISSION_NO_SPACE`` for 4 (or the number if unknown)."""
    entry = MAV.enums["MAV_MISSION_RESULT"].get(result)
    return entry.name if entry is not None and not entry.name.endswith("ENUM_END") else f"result {result}"


def command_name(command: int) -> str:
    """``MAV_CMD_NAV_WAYPOINT`` for 16, or ``command 99999`` if pymavlink does not know it."""
    entry = MAV.enums["MAV_CMD"].get(command)
    return entry.name if entry is not None and not entry.name.endswith("_ENUM_END") else f"command {command}"
