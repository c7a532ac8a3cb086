"""The autopilots mavplan writes missions for and talks to, as a ground station sees them: their
names, and the rules of theirs that a mission, a file or a transfer must follow. The vehicle
side of the same rules (what the simulated vehicle does) is mavplan.mavlink.server's Flavour.

Each rule cites the firmware source it comes from. A vehicle whose HEARTBEAT names another
autopilot (or MAVSDK's mission server) is "generic": it stores items as sent and keeps no home.
Importing it costs nothing: the MAV_AUTOPILOT numbers are spelled out (the tests check them
against pymavlink's), so that the scenario stage can name the autopilots without pymavlink.
"""

from __future__ import annotations

from dataclasses import dataclass

MAV_AUTOPILOT_ARDUPILOTMEGA = 3  # common.xml MAV_AUTOPILOT
MAV_AUTOPILOT_PX4 = 12


@dataclass(frozen=True)
class Autopilot:
    name: str  # "ardupilot" | "px4" | "generic": what scenarios, flags and messages call it
    title: str  # "ArduPilot" | "PX4": how sentences name it
    mav_autopilot: int | None  # HEARTBEAT.autopilot and a .plan's firmwareType (MAV_AUTOPILOT)
    # ArduPilot reserves mission seq 0 for home: AP_MISSION_FIRST_REAL_COMMAND 1 "command #0
    # reserved to hold home position" (libraries/AP_Mission/AP_Mission.h); an upload starts with
    # a placeholder there, a download returns home there, and an empty mission still holds it.
    # PX4 keeps every item as a real one from seq 0 (src/modules/mavlink/mavlink_mission.cpp).
    home_at_seq0: bool
    # PX4 answers a repeated last item of an upload with a fresh MISSION_ACK
    # (MavlinkMissionManager::handle_mission_item_int after the transfer): the ack of a re-sent
    # last item is not a second answer. ArduPilot answers it with an ERROR ack instead.
    reacks_last_item: bool
    # ArduPilot answers MISSION_COUNT with MAV_MISSION_NO_SPACE for about two seconds after boot
    # (its storage is not ready: AP_Mission::init); from other autopilots NO_SPACE is final.
    no_space_after_boot: bool
    # PX4 accepts only GLOBAL, GLOBAL_RELATIVE_ALT (and their _INT forms) and MISSION frames;
    # terrain-relative items are MAV_MISSION_UNSUPPORTED_FRAME (parse_mavlink_mission_item).
    terrain_frames: bool
    # ArduPilot keeps FENCE_MARGIN from a fence's edge (AC_Fence); PX4 has no such parameter.
    fence_margin_param: str | None


ARDUPILOT = Autopilot("ardupilot", "ArduPilot", MAV_AUTOPILOT_ARDUPILOTMEGA, home_at_seq0=True,
                      reacks_last_item=False, no_space_after_boot=True, terrain_frames=True,
                      fence_margin_param="FENCE_MARGIN")
PX4 = Autopilot("px4", "PX4", MAV_AUTOPILOT_PX4, home_at_seq0=False, reacks_last_item=True,
                no_space_after_boot=False, terrain_frames=False, fence_margin_param=None)
GENERIC = Autopilot("generic", "a generic autopilot", None, home_at_seq0=False, reacks_last_item=True,
                    no_space_after_boot=False, terrain_frames=True, fence_margin_param=None)

# The autopilots a mission can be written for (a scenario's vehicle.autopilot, a .plan's firmware).
MISSION_AUTOPILOTS = {a.name: a for a in (ARDUPILOT, PX4)}
AUTOPILOTS = {**MISSION_AUTOPILOTS, GENERIC.name: GENERIC}
BY_MAV_AUTOPILOT = {a.mav_autopilot: a for a in MISSION_AUTOPILOTS.values()}


def autopilot(name: str) -> Autopilot:
    """The rules of the autopilot called ``name``; an unknown name gets the generic ones."""
    return AUTOPILOTS.get(name, GENERIC)


def from_heartbeat(mav_autopilot: int) -> Autopilot:
    """The autopilot a HEARTBEAT's MAV_AUTOPILOT names (generic for any other)."""
    return BY_MAV_AUTOPILOT.get(mav_autopilot, GENERIC)


__all__ = ["Autopilot", "ARDUPILOT", "PX4", "GENERIC", "AUTOPILOTS", "MISSION_AUTOPILOTS", "BY_MAV_AUTOPILOT",
           "autopilot", "from_heartbeat"]
