"""What a vehicle can do: its AUTOPILOT_VERSION, asked for with MAV_CMD_REQUEST_MESSAGE.

``capabilities`` holds the MAV_PROTOCOL_CAPABILITY bits; MAVLink FTP is
MAV_PROTOCOL_CAPABILITY_FTP. ArduCopter 4.6.2 SITL answers with COMMAND_ACK, then
AUTOPILOT_VERSION (capabilities 0xfbef, FTP among them); PX4 1.15.4 SITL with
AUTOPILOT_VERSION, then the ACK (0xe8ff: FTP too, but no ``@MISSION`` files). The request is a
sans-I/O :class:`~mavplan.mavlink.transfer.Transfer`, so the link drives it with the same early
re-sends as a mission transfer; the answer is kept on the link's
:class:`~mavplan.mavlink.link.Vehicle`, asked for once.
"""

from __future__ import annotations

from mavplan.dialect import MAV, message
from mavplan.mavlink.results import Failure
from mavplan.mavlink.transfer import Timing, Transfer

FTP = MAV.MAV_PROTOCOL_CAPABILITY_FTP


class Identify(Transfer):
    """Ask for AUTOPILOT_VERSION; ``capabilities`` once it comes."""

    operation = "identify"

    def __init__(self, target: tuple[int, int], timing: Timing = Timing()):
        super().__init__(0, target, timing)
        self.capabilities: int | None = None
        self.flight_sw_version = 0

    def start(self, now: float) -> list:
        self.started_at = now
        return self._expect(now, [message("COMMAND_LONG", target_system=self.target_system,
                                           target_component=self.target_component,
                                           command=MAV.MAV_CMD_REQUEST_MESSAGE,
                                           param1=MAV.MAVLINK_MSG_ID_AUTOPILOT_VERSION)])

    def _handle(self, kind: str, msg, now: float) -> list:
        if kind == "AUTOPILOT_VERSION":
            self._answered(now)
            self.capabilities = int(msg.capabilities)
            self.flight_sw_version = int(msg.flight_sw_version)
            self._finish(now, True, 0)
        elif kind == "COMMAND_ACK" and int(msg.command) == MAV.MAV_CMD_REQUEST_MESSAGE \
                and int(msg.result) not in (MAV.MAV_RESULT_ACCEPTED, MAV.MAV_RESULT_IN_PROGRESS):
            self._finish(now, False, 0, Failure.REFUSED, "the vehicle does not send AUTOPILOT_VERSION")
        return []

    def _give_up(self, now: float) -> None:
        self._finish(now, False, 0, Failure.TIMEOUT, f"no AUTOPILOT_VERSION after {self._silence()}")


def capabilities(link, timing: Timing = Timing()) -> int:
    """The vehicle's MAV_PROTOCOL_CAPABILITY bits (0 when it does not say), asked for once per link."""
    vehicle = link.vehicle
    if vehicle.capabilities is None:
        machine = Identify(vehicle.target, Timing(timing.timeout_s, min(timing.retries, 2)))
        result = link.run(machine)
        vehicle.capabilities = machine.capabilities if result.ok else 0
    return vehicle.capabilities


__all__ = ["Identify", "capabilities", "FTP"]
