"""Upload, download, verify and clear missions, fences and rally points: the library API.

Each function takes a :class:`~mavplan.mavlink.link.Link` whose vehicle has been found
(:meth:`Link.wait_vehicle`) and returns :class:`~mavplan.mavlink.results.TransferResult`s;
the commands (`mavplan upload`, `download`, `clear`) and `mavplan fly` are thin layers over
them::

    link = connect("udpin:127.0.0.1:14540")
    link.wait_vehicle(timeout=10)
    results = upload(link, mission)          # mission, fence and rally, each verified
    held = download(link)                    # a Mission as the vehicle holds it

An upload is only a success after the vehicle's MISSION_ACK ACCEPTED and, when verifying, a
download that matches it. An empty list is never sent as MISSION_COUNT 0 (MAVSDK's server
hangs on it, and it is what MISSION_CLEAR_ALL is for): it is cleared instead.
"""

from __future__ import annotations

import dataclasses
from typing import Callable, Iterable, Sequence

from mavplan.frame import GeoPoint
from mavplan.mavlink.link import Link
from mavplan.mavlink.refusals import check_for_vehicle
from mavplan.mavlink.results import Failure, MavlinkError, TYPE_NAMES, TransferResult
from mavplan.mavlink.transfer import Clear, Download, Timing, Upload
from mavplan.mavlink.verify import compare
from mavplan.mission.model import FENCE, MISSION, RALLY, Mission, MissionItem

ALL_TYPES = (MISSION, FENCE, RALLY)
METHODS = ("auto", "ftp", "mission")  # see upload(); the FTP modules load only where FTP is used
Progress = Callable[[object], None]


def upload(link: Link, mission: Mission, types: Sequence[int] = ALL_TYPES, verify: bool = True,
           timing: Timing = Timing(), on_fail: str = "keep", progress: Progress | None = None,
           check: bool = True, method: str = "auto") -> list[TransferResult]:
    """Upload the chosen lists in turn (mission, fence, rally), stopping at the first failure.

    ``on_fail="clear"`` clears a list whose upload failed, so that an ArduPilot vehicle is not
    left with part of a new mission mixed with its old one. ``check`` first refuses (exit 2,
    nothing sent) what the vehicle's autopilot would refuse (mavplan.mavlink.refusals).
    ``method``: "mission" (the mission protocol), "ftp" (ArduPilot's mission file; fence and
    rally, which ArduPilot takes only by the mission protocol, go that way) or "auto" (FTP where
    the vehicle serves it, the mission protocol where it does not or where FTP fails); see
    :mod:`mavplan.mavlink.ftp_missions`.
    """
    vehicle = _vehicle(link)
    if check:
        check_for_vehicle(mission, vehicle.flavour, types)
    use_ftp = _use_ftp(link, method, timing)
    results = []
    for mtype in types:
        items = mission.items(mtype)
        if items and mtype == MISSION and use_ftp:
            fallback = None if method == "ftp" else \
                (lambda why, left, items=items, mtype=mtype: _fell_back(
                    _mission_upload(link, items, mtype, verify, timing, progress, use_ftp, method), why, left))
            from mavplan.mavlink.ftp_missions import upload_mission

            result = upload_mission(link, items, timing, progress, fallback)
        elif items:
            result = _mission_upload(link, items, mtype, verify, timing, progress, use_ftp, method)
        else:
            result = _as_upload(clear_one(link, mtype, timing))
            if result.ok and verify:
                _verify(link, result, items, mtype, timing, progress, use_ftp, method)
        if not result.ok:
            _after_failure(link, result, mtype, on_fail, timing)
            results.append(result)
            break
        results.append(result)
    return results


def _use_ftp(link: Link, method: str, timing: Timing) -> bool:
    """Whether lists go by FTP: never with "mission"; with "auto" where the vehicle serves its
    lists as files; with "ftp" always (a vehicle that does not is an error, exit 5)."""
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    if method == "mission" or (method == "auto" and _vehicle(link).flavour != "ardupilot"):
        return False
    from mavplan.mavlink.ftp_missions import ftp_unusable

    why = ftp_unusable(link, timing)
    if why is not None and method == "ftp":
        raise MavlinkError(f"--method ftp: {why}", Failure.REFUSED)
    return why is None


def _mission_upload(link: Link, items: Sequence[MissionItem], mtype: int, verify: bool, timing: Timing,
                    progress: Progress | None, use_ftp: bool, method: str) -> TransferResult:
    """One list by the mission protocol, verified by a download (or a read of its file)."""
    vehicle = _vehicle(link)
    # Only ArduPilot answers NO_SPACE while it boots; from others NO_SPACE is final at once.
    seen = vehicle.first_seen if vehicle.flavour == "ardupilot" else None
    result = link.run(Upload(items, mtype, vehicle.target, timing, vehicle_seen_at=seen,
                             reacks_last_item=vehicle.flavour != "ardupilot"), progress)
    result.method = "mission"
    if result.ok and verify:
        _verify(link, result, items, mtype, timing, progress, use_ftp, method)
    elif result.unacknowledged and verify:
        _check_unacknowledged(link, result, items, mtype, timing, progress, use_ftp, method)
    return result


def _fell_back(result: TransferResult, why: str, left: str | None) -> TransferResult:
    """The mission protocol's result after FTP did not do; ``left``: what the FTP attempt left on
    the vehicle, when the mission protocol then failed before changing anything itself."""
    result.notes.insert(0, f"sent with the mission protocol: {why}")
    if not result.ok and left is not None and result.at_item is None and result.failure is Failure.REFUSED:
        result.held = left
    return result


def _as_upload(cleared: TransferResult) -> TransferResult:
    out = dataclasses.replace(cleared, operation="upload", items=0)
    out.notes = [*cleared.notes, "nothing to send: the vehicle's list was cleared"]
    return out


def _read_back(link: Link, mtype: int, timing: Timing, progress: Progress | None, use_ftp: bool, method: str,
               operation: str = "download") -> TransferResult:
    """One list as the vehicle holds it: its file (with FTP; by the mission protocol when that
    fails and the method is "auto"), or a mission-protocol download."""
    if use_ftp:
        from mavplan.mavlink.ftp_missions import read_list

        read = read_list(link, mtype, timing, progress, operation)
        if read.ok or method == "ftp":
            return read
        why = read.error
    down = link.run(Download(mtype, _vehicle(link).target, timing), progress)
    down.method = "mission"
    if use_ftp:
        down.notes.append(f"read with the mission protocol: the FTP read failed: {why}")
    return down


def _verify(link: Link, result: TransferResult, items: Sequence[MissionItem], mtype: int, timing: Timing,
            progress: Progress | None, use_ftp: bool = False, method: str = "mission") -> None:
    vehicle = _vehicle(link)
    down = _read_back(link, mtype, timing, progress, use_ftp, method, "verify")
    result.verify_s, result.verify_method = down.elapsed_s, down.method
    result.notes += down.notes
    result.retries += down.retries
    if not down.ok:
        result.ok, result.failure = False, down.failure
        first = "the upload was accepted, but " if result.operation == "upload" else ""
        result.error = f"{first}the verifying download failed: {down.error}"
        return
    held = down.received
    expected = list(items)
    if not expected and vehicle.flavour == "ardupilot" and mtype == MISSION:
        held = held[1:]  # an empty ArduPilot mission still holds home at seq 0
    mismatch = compare(expected, held, vehicle.flavour, vehicle.is_plane, mtype)
    if mismatch is not None:
        result.ok, result.failure = False, Failure.MISMATCH
        result.error = mismatch.describe(TYPE_NAMES[mtype])


def _check_unacknowledged(link: Link, result: TransferResult, items: Sequence[MissionItem], mtype: int,
                          timing: Timing, progress: Progress | None, use_ftp: bool = False,
                          method: str = "mission") -> None:
    """Every item went out but the final ACK did not come (ArduPilot never repeats it): a
    download decides. Only a download that matches item for item turns this into success."""
    unverified = dataclasses.replace(result, ok=True, failure=None, error=None, notes=list(result.notes))
    _verify(link, unverified, items, mtype, timing, progress, use_ftp, method)
    result.verify_s, result.retries = unverified.verify_s, unverified.retries
    result.verify_method = unverified.verify_method
    if unverified.ok:
        result.ok, result.failure, result.error = True, None, None
        result.notes.append("the vehicle's final MISSION_ACK did not come (lost, or a generic ERROR in its place); "
                            f"the verifying download shows it holds the whole {TYPE_NAMES[mtype]}")
    elif unverified.failure is Failure.MISMATCH:
        result.failure, result.error = Failure.MISMATCH, f"{result.error}; {unverified.error}"


def _after_failure(link: Link, result: TransferResult, mtype: int, on_fail: str, timing: Timing) -> None:
    """Say what the vehicle holds now, and clear it when asked to."""
    vehicle = _vehicle(link)
    name = TYPE_NAMES[mtype]
    if result.held is not None:
        held = result.held
    elif result.failure is Failure.MISMATCH:
        held = f"the vehicle holds a {name} that differs from the one sent"
    elif result.failure is Failure.REFUSED and result.at_item is None and result.operation == "upload":
        held = f"the vehicle keeps its previous {name} (it refused before changing anything)"
    elif vehicle.flavour == "px4" or (vehicle.flavour == "ardupilot" and mtype == FENCE):
        held = f"the vehicle keeps its previous {name} (it stores a new one only when the upload completes)"
    elif vehicle.flavour == "ardupilot":
        started = result.at_item is not None
        held = (f"the vehicle now {'holds' if started else 'may hold'} a partial {name}: ArduPilot cuts its {name} "
                "to the new length at MISSION_COUNT and writes each item as it arrives")
    else:
        held = f"what the vehicle holds of the {name} is not known"
    if on_fail == "clear" and result.failure is not Failure.LINK_LOST:
        cleared = clear_one(link, mtype, timing)
        held = f"the {name} was cleared (--on-fail clear)" if cleared.ok else \
            f"{held}; clearing it failed too: {cleared.error}"
    elif on_fail != "clear" and "partial" in held:
        held += "; --on-fail clear clears it"
    result.error = f"{result.error}; {held}"


def download(link: Link, types: Sequence[int] = ALL_TYPES, timing: Timing = Timing(),
             progress: Progress | None = None, method: str = "auto") -> tuple[Mission, list[TransferResult]]:
    """The vehicle's lists as a Mission (in its flavour), and one result per list. ``method`` as
    for :func:`upload`: with FTP each list is a burst read of its file."""
    vehicle = _vehicle(link)
    use_ftp = _use_ftp(link, method, timing)
    results = []
    lists: dict[int, list[MissionItem]] = {MISSION: [], FENCE: [], RALLY: []}
    for mtype in types:
        result = _read_back(link, mtype, timing, progress, use_ftp, method)
        results.append(result)
        if not result.ok:
            break
        lists[mtype] = list(result.received)
    return mission_from_download(vehicle.flavour, lists), results


def verify(link: Link, mission: Mission, types: Sequence[int] = ALL_TYPES, timing: Timing = Timing(),
           progress: Progress | None = None, method: str = "auto") -> list[TransferResult]:
    """Whether the vehicle holds ``mission``'s lists: each read back and compared item by item,
    stopping at the first that differs."""
    _vehicle(link)
    use_ftp = _use_ftp(link, method, timing)
    results = []
    for mtype in types:
        items = mission.items(mtype)
        result = TransferResult("verify", mtype, True, items=len(items))
        _verify(link, result, items, mtype, timing, progress, use_ftp, method)
        result.elapsed_s, result.verify_s, result.method = result.verify_s, None, result.verify_method
        result.verify_method = None
        results.append(result)
        if not result.ok:
            break
    return results


def mission_from_download(flavour: str, lists: dict[int, list[MissionItem]]) -> Mission:
    """A Mission from downloaded lists; ArduPilot's seq 0 gives the home position."""
    autopilot = "px4" if flavour == "px4" else "ardupilot" if flavour == "ardupilot" else "px4"
    items = lists.get(MISSION, [])
    if flavour == "ardupilot" and items:
        h = items[0]
        home = GeoPoint(h.x, h.y, h.z)
    else:
        first = next((it for it in items if it.x or it.y), None)
        home = GeoPoint(first.x, first.y, 0.0) if first is not None else GeoPoint(0.0, 0.0, 0.0)
    return Mission(autopilot, home, list(items), list(lists.get(FENCE, [])), list(lists.get(RALLY, [])))


def clear_one(link: Link, mtype: int, timing: Timing = Timing()) -> TransferResult:
    return link.run(Clear(mtype, _vehicle(link).target, timing))


def clear(link: Link, types: Iterable[int] = ALL_TYPES, timing: Timing = Timing()) -> list[TransferResult]:
    """Clear each list in turn, stopping at the first failure."""
    results = []
    for mtype in types:
        result = clear_one(link, mtype, timing)
        results.append(result)
        if not result.ok:
            break
    return results


def _vehicle(link: Link):
    if link.vehicle is None:
        raise MavlinkError("no vehicle: call wait_vehicle() first", Failure.NO_VEHICLE)
    return link.vehicle


__all__ = ["upload", "download", "verify", "clear", "clear_one", "mission_from_download", "ALL_TYPES", "METHODS"]
