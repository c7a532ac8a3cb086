"""Missions, fences and rally points over MAVLink FTP: ArduPilot's ``@MISSION`` files.

Over a telemetry radio the mission protocol is slow by design: the vehicle asks for every
item, so N items cost 2N + 2 one-way trips. ArduPilot also serves its lists as files
(:mod:`mavplan.mavlink.mission_files`): an FTP write carries six items a message with five
writes in flight, and a burst read streams the whole list without a request per item.

- **Which vehicles:** ArduPilot that reports MAV_PROTOCOL_CAPABILITY_FTP in AUTOPILOT_VERSION
  (:func:`ftp_unusable` says why not, for any other). PX4 reports FTP too but has no
  ``@MISSION`` files (1.15.4 SITL answers NAK FileNotFound); MAVSDK's mission server has no FTP.
- **Which lists:** the mission is written as ``mission.dat``; fence and rally are only read.
  ArduPilot opens ``fence.dat`` and ``rally.dat`` for writing, but closing one loads it as the
  *mission* (AP_Filesystem_Mission::finish_upload), so they go up by the mission protocol.
- **An upload is a write and a read-back.** ArduPilot 4.6 checks the file when it is closed,
  and acknowledges the close (TerminateSession) whether it took the file or dropped it
  (measured on ArduCopter 4.6.2 SITL: a file whose count did not match was dropped and the
  close was ACKed). Only reading the mission back tells, so an FTP upload always ends with a
  burst read compared item by item (:func:`mavplan.mavlink.verify.compare`, by meaning:
  ArduPilot normalises what it stores), also without ``--verify``.
- **A file that goes wrong changes nothing:** ArduPilot sizes its buffer from the header and
  drops a file with an all-zero item, so an upload cut part-way leaves the old mission; only a
  whole file that fails on an item part-way (the mission cleared, then cut there) leaves a
  partial one, and the read-back finds it. The caller may then send the list again with the
  mission protocol (``fallback``), which names the item the vehicle refuses.
"""

from __future__ import annotations

from typing import Callable, Sequence

from mavplan.mavlink.ftp_client import FtpWrite
from mavplan.mavlink.ftp_read import FtpRead
from mavplan.mavlink.identify import FTP, capabilities
from mavplan.mavlink.mission_files import FILE_NAMES, ITEM_SIZE, MissionFileError, decode, encode
from mavplan.mavlink.results import Failure, TYPE_NAMES, TransferResult
from mavplan.mavlink.transfer import Timing
from mavplan.mavlink.verify import compare
from mavplan.mission.model import MISSION, MissionItem

Progress = Callable[[object], None]


def ftp_unusable(link, timing: Timing = Timing()) -> str | None:
    """Why this vehicle's lists cannot go by FTP, or None when they can (asks for AUTOPILOT_VERSION
    once, and only of an ArduPilot vehicle)."""
    vehicle = link.vehicle
    if vehicle.flavour != "ardupilot":
        return f"{vehicle.describe()} has no @MISSION files (ArduPilot serves them, not PX4 or other autopilots)"
    if not capabilities(link, timing) & FTP:
        return "the vehicle does not report MAVLink FTP (MAV_PROTOCOL_CAPABILITY_FTP) in AUTOPILOT_VERSION"
    return None


def read_list(link, mission_type: int, timing: Timing = Timing(), progress: Progress | None = None,
              operation: str = "download") -> TransferResult:
    """One list, read from its ``@MISSION`` file (a burst, then the gaps); ``received`` holds it."""
    name = TYPE_NAMES[mission_type]
    machine = FtpRead(link.vehicle.target, FILE_NAMES[mission_type], item_size=ITEM_SIZE, timing=timing,
                      mission_type=mission_type, type_name=FILE_NAMES[mission_type])
    machine.operation = operation
    result = link.run(machine, progress)
    result.operation, result.method = operation, "ftp"
    if result.ok:
        try:
            result.received = decode(machine.data, mission_type)
        except MissionFileError as exc:
            result.ok, result.failure = False, Failure.REFUSED
            result.error = f"the vehicle's {FILE_NAMES[mission_type]} is not a {name} file: {exc}"
        result.items = len(result.received)
    return result


def upload_mission(link, items: Sequence[MissionItem], timing: Timing = Timing(), progress: Progress | None = None,
                   fallback: Callable[[str, str | None], TransferResult] | None = None) -> TransferResult:
    """Write ``mission.dat`` and read it back. ``fallback(why, left)``, when given, sends the list
    by the mission protocol instead after anything but a match (``left``: what the vehicle holds
    now, when the attempt changed it)."""
    vehicle = link.vehicle
    machine = FtpWrite(vehicle.target, FILE_NAMES[MISSION], encode(items), item_size=ITEM_SIZE, timing=timing,
                       mission_type=MISSION, type_name=FILE_NAMES[MISSION])
    machine.operation = "upload"
    result = link.run(machine, progress)
    result.operation, result.method, result.items = "upload", "ftp", len(items)
    closed_unacknowledged = not result.ok and machine.stage == "close" and result.failure is Failure.TIMEOUT
    if closed_unacknowledged:
        # Every byte was written and acknowledged, the close was not: the read-back tells.
        result.ok, result.failure, result.unacknowledged = True, None, True
        result.notes.append(f"the vehicle did not acknowledge closing {FILE_NAMES[MISSION]}: {result.error}")
        result.error = None
    if not result.ok:
        where = "before anything was written" if machine.stage == "open" else f"at the {machine.stage}"
        result.error = f"the FTP upload of {FILE_NAMES[MISSION]} failed {where}: {result.error}"
        if machine.stage != "close":
            result.held = ("the vehicle keeps its previous mission (ArduPilot loads a mission file only when it is "
                           "closed whole)")
        return fallback(result.error, None) if fallback is not None else result
    back = read_list(link, MISSION, timing, progress, operation="verify")
    result.verify_s, result.verify_method = back.elapsed_s, "ftp"
    result.retries += back.retries
    if not back.ok:
        why = f"{FILE_NAMES[MISSION]} was written, but reading it back failed: {back.error}"
        if fallback is not None:
            return fallback(why, "what the vehicle holds is not known (the mission file was written, and could not "
                                 "be read back)")
        result.ok, result.failure, result.error = False, back.failure, why
        result.held = "what the vehicle holds is not known (the mission file was written, and could not be read back)"
        return result
    mismatch = compare(items, back.received, "ardupilot", vehicle.is_plane, MISSION)
    if mismatch is not None:
        why = (f"the vehicle did not load {FILE_NAMES[MISSION]} whole (ArduPilot acknowledges closing a mission "
               f"file it drops, or cuts at an item it cannot load); read back: {mismatch.describe('mission')}")
        if fallback is not None:
            return fallback(why, f"the vehicle holds a partial mission: the {len(back.received)} items it loaded of "
                                 "the mission file (read back)")
        result.ok, result.failure, result.error = False, Failure.MISMATCH, why
    return result


__all__ = ["ftp_unusable", "read_list", "upload_mission"]
