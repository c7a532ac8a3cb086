"""What the simulated vehicle says it is: AUTOPILOT_VERSION, as the real autopilots send it.

Measured on the SITLs the sim copies (MAV_CMD_REQUEST_MESSAGE for AUTOPILOT_VERSION):
ArduCopter 4.6.2 answers COMMAND_ACK, then AUTOPILOT_VERSION with capabilities 0xfbef and
flight_sw_version 0x040602ff; PX4 1.15.4 answers AUTOPILOT_VERSION (capabilities 0xe8ff), then
the ACK. Both set MAV_PROTOCOL_CAPABILITY_FTP (0x20).
"""

from __future__ import annotations

from mavplan.dialect import MAV, message

VERSIONS = {"ardupilot": (0xFBEF, 0x040602FF), "px4": (0xE8FF, 0x010F0400)}


def answers_request(msg) -> bool:
    """A COMMAND_LONG asking for AUTOPILOT_VERSION."""
    return int(msg.command) == MAV.MAV_CMD_REQUEST_MESSAGE and int(msg.param1) == MAV.MAVLINK_MSG_ID_AUTOPILOT_VERSION


def version_reply(flavour: str, partner: tuple[int, int]) -> list:
    capabilities, sw = VERSIONS[flavour]
    blank = [0] * 8
    version = message("AUTOPILOT_VERSION", capabilities=capabilities, flight_sw_version=sw, middleware_sw_version=sw,
                      flight_custom_version=blank, middleware_custom_version=blank, os_custom_version=blank,
                      uid2=[0] * 18)
    ack = message("COMMAND_ACK", command=MAV.MAV_CMD_REQUEST_MESSAGE, result=MAV.MAV_RESULT_ACCEPTED,
                  target_system=partner[0], target_component=partner[1])
    return [ack, version] if flavour == "ardupilot" else [version, ack]


__all__ = ["version_reply", "answers_request", "VERSIONS"]
