"""Broken mission, fence and rally items sent as they are, for holding the simulated vehicle to
real autopilots: each case uploads a short list whose item 1 is broken in one field, with
mavplan's own checks off, and records what the vehicle answered.

``python tests/item_refusals.py URL`` prints the answers of the vehicle at URL as a table.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass
from typing import Callable

from mavplan.frame import GeoPoint
from mavplan.mavlink import operations as ops
from mavplan.dialect import MAV, message, result_name
from mavplan.mavlink.transfer import Timing
from mavplan.mission.model import FENCE, MISSION, RALLY, Mission, MissionItem

HOME = GeoPoint(-35.363262, 149.165237, 584.0)
REL, MSN = MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV.MAV_FRAME_MISSION


def _wp(i: int) -> MissionItem:
    return MissionItem(0, REL, MAV.MAV_CMD_NAV_WAYPOINT, x=HOME.lat + i * 1e-5, y=HOME.lon, z=20.0)


def _vertex(i: int) -> MissionItem:
    corner = ((0.0, 0.0), (1e-4, 0.0), (0.0, 1e-4))[i]
    return MissionItem(0, MAV.MAV_FRAME_GLOBAL, MAV.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, autocontinue=0,
                       param1=3, x=HOME.lat + corner[0], y=HOME.lon + corner[1], mission_type=FENCE)


def _rally(i: int) -> MissionItem:
    return MissionItem(0, REL, MAV.MAV_CMD_NAV_RALLY_POINT, autocontinue=0, x=HOME.lat + i * 1e-5, y=HOME.lon,
                       z=30.0, mission_type=RALLY)


@dataclass(frozen=True)
class Case:
    """One broken item, and what ArduCopter 4.6.2 SITL and PX4 1.15.4 SIH answered it with
    (measured with this file; "at N" is the mission seq, ArduPilot's home being seq 0;
    LINK_LOST: SITL aborted)."""

    name: str
    mission_type: int
    broken: Callable[[MissionItem], MissionItem]  # item 1 of the list, broken
    ardupilot: str
    px4: str = "accepted"

    @property
    def stops_ardupilot(self) -> bool:
        return self.ardupilot == "LINK_LOST"  # ArduCopter 4.6.2 SITL aborts (a floating-point exception)

    def items(self) -> list[MissionItem]:
        make = {MISSION: _wp, FENCE: _vertex, RALLY: _rally}[self.mission_type]
        items = [make(i) for i in range(3)]
        items[1] = self.broken(items[1])
        return items


def _speed(it: MissionItem, **kw) -> MissionItem:
    fields = dict(frame=MSN, command=MAV.MAV_CMD_DO_CHANGE_SPEED, param1=1, param2=5, param3=-1, x=0, y=0, z=0)
    return it.replace(**{**fields, **kw})


def _set(**kw) -> Callable[[MissionItem], MissionItem]:
    return lambda it: it.replace(**kw)


NAN = math.nan
CASES = [
    Case("command 60000 (no MAV_CMD)", MISSION, _set(command=60000), "UNSUPPORTED at 2", "UNSUPPORTED at 1"),
    Case("command 0", MISSION, _set(command=0), "INVALID at 2", "UNSUPPORTED at 1"),
    Case("command MAV_CMD_NAV_PATHPLANNING (81)", MISSION, _set(command=81), "UNSUPPORTED at 2", "UNSUPPORTED at 1"),
    Case("frame 77 (no MAV_FRAME), NAV_WAYPOINT", MISSION, _set(frame=77), "UNSUPPORTED_FRAME at 2",
         "UNSUPPORTED_FRAME at 1"),
    Case("frame 77, DO_CHANGE_SPEED", MISSION, lambda it: _speed(it, frame=77), "accepted", "UNSUPPORTED_FRAME at 1"),
    Case("frame LOCAL_NED, NAV_WAYPOINT", MISSION, _set(frame=MAV.MAV_FRAME_LOCAL_NED), "UNSUPPORTED_FRAME at 2",
         "UNSUPPORTED_FRAME at 1"),
    Case("frame MISSION, NAV_WAYPOINT", MISSION, _set(frame=MSN), "accepted", "UNSUPPORTED at 1"),
    Case("frame GLOBAL_RELATIVE_ALT, DO_CHANGE_SPEED", MISSION, lambda it: _speed(it, frame=REL), "accepted",
         "UNSUPPORTED at 1"),
    Case("latitude 123", MISSION, _set(x=123.0), "INVALID_PARAM5_X at 2"),
    Case("longitude 200", MISSION, _set(y=200.0), "INVALID_PARAM6_Y at 2"),
    Case("altitude NaN", MISSION, _set(z=NAN), "INVALID_PARAM7 at 2"),
    Case("altitude 90000 m", MISSION, _set(z=90_000.0), "INVALID_PARAM7 at 2"),
    Case("param1 NaN, NAV_WAYPOINT", MISSION, _set(param1=NAN), "INVALID_PARAM1 at 2"),
    Case("param4 NaN, NAV_WAYPOINT", MISSION, _set(param4=NAN), "accepted"),
    Case("param3 NaN, NAV_LAND", MISSION, _set(command=MAV.MAV_CMD_NAV_LAND, param3=NAN), "INVALID_PARAM3 at 2"),
    Case("param2 NaN, DO_CHANGE_SPEED", MISSION, lambda it: _speed(it, param2=NAN), "INVALID_PARAM2 at 2"),
    Case("param4 NaN, DO_CHANGE_SPEED", MISSION, lambda it: _speed(it, param4=NAN), "INVALID_PARAM4 at 2"),
    Case("param4 NaN, NAV_LOITER_UNLIM", MISSION, _set(command=MAV.MAV_CMD_NAV_LOITER_UNLIM, param4=NAN), "accepted"),
    Case("param1 inf, NAV_WAYPOINT", MISSION, _set(param1=math.inf), "INVALID_PARAM1 at 2"),
    Case("current 2", MISSION, _set(current=2), "accepted"),
    Case("autocontinue 2", MISSION, _set(autocontinue=2), "accepted"),
    Case("fence vertex frame 77", FENCE, _set(frame=77), "UNSUPPORTED_FRAME at 1", "UNSUPPORTED_FRAME at 1"),
    Case("fence vertex latitude 123", FENCE, _set(x=123.0), "ERROR at 2"),
    Case("fence vertex param1 NaN", FENCE, _set(param1=NAN), "LINK_LOST", "ERROR at 1"),
    Case("fence command NAV_WAYPOINT", FENCE, _set(command=MAV.MAV_CMD_NAV_WAYPOINT), "UNSUPPORTED at 1"),
    Case("rally frame 77", RALLY, _set(frame=77), "UNSUPPORTED_FRAME at 1", "UNSUPPORTED_FRAME at 1"),
    Case("rally latitude 123", RALLY, _set(x=123.0), "INVALID_PARAM5_X at 1"),
    Case("rally command NAV_WAYPOINT", RALLY, _set(command=MAV.MAV_CMD_NAV_WAYPOINT), "UNSUPPORTED at 1"),
    Case("rally altitude NaN", RALLY, _set(z=NAN), "LINK_LOST"),
]


def outcome(link, case: Case, timing: Timing = Timing()) -> str:
    """``accepted``, or the MAV_MISSION_RESULT name and the item it came at (or how it failed)."""
    autopilot = "ardupilot" if link.vehicle.flavour == "ardupilot" else "px4"
    items = case.items()
    lists = {MISSION: (items, (), ()), FENCE: ([], items, ()), RALLY: ([], (), items)}[case.mission_type]
    mission = Mission.assemble(autopilot, HOME, *lists)
    r = ops.upload(link, mission, [case.mission_type], verify=False, timing=timing, check=False)[0]
    if r.ok:
        return "accepted"
    if r.result_code is None:
        return r.failure.name
    return f"{_short(r.result_code)} at {r.at_item}"


def _short(result: int) -> str:
    return result_name(result).removeprefix("MAV_MISSION_")


def count_outcome(link, mission_type: int, count: int) -> str:
    """What the vehicle answers a MISSION_COUNT of ``count`` with (then the transfer is cancelled).
    What is still on its way from the previous upload (PX4 acks a repeated last item again) is
    let arrive first, and only an answer for this list counts."""
    end = time.monotonic() + 0.3
    while time.monotonic() < end:
        link.receive(0.05)
    t = link.vehicle.target
    link.send(message("MISSION_COUNT", target_system=t[0], target_component=t[1], count=count,
                      mission_type=mission_type))
    answer = "no answer"
    for _ in range(40):
        for m in link.receive(0.05):
            if m.get_type() not in ("MISSION_ACK", "MISSION_REQUEST", "MISSION_REQUEST_INT") \
                    or m.mission_type != mission_type or answer != "no answer":
                continue
            answer = _short(m.type) if m.get_type() == "MISSION_ACK" else f"{m.get_type()} {m.seq}"
        if answer != "no answer":
            break
    link.send(message("MISSION_ACK", target_system=t[0], target_component=t[1],
                      type=MAV.MAV_MISSION_OPERATION_CANCELLED, mission_type=mission_type))
    return answer


COUNTS = [("mission count 65535", MISSION, 65535), ("fence count 256", FENCE, 256), ("rally count 256", RALLY, 256)]
# The recorded answers by autopilot: each case's, and NO_SPACE from both to each count.
MEASURED = {autopilot: {**{c.name: getattr(c, autopilot) for c in CASES}, **{n: "NO_SPACE" for n, _, _ in COUNTS}}
            for autopilot in ("ardupilot", "px4")}


def answers(link, stopping: bool = False) -> dict[str, str]:
    """The vehicle's answer to every case (and count); ``stopping`` includes the cases that stop
    an ArduPilot vehicle."""
    ardupilot = link.vehicle.flavour == "ardupilot"
    out = {case.name: outcome(link, case) for case in CASES if stopping or not (ardupilot and case.stops_ardupilot)}
    for name, mtype, count in COUNTS:
        out[name] = count_outcome(link, mtype, count)
        ops.clear(link, [mtype])
    return out


if __name__ == "__main__":  # pragma: no cover - a tool for writing the docs' table
    from mavplan.mavlink.link import connect

    link = connect(sys.argv[1])
    link.wait_vehicle(30)
    ops.upload(link, Mission.assemble("ardupilot" if link.vehicle.flavour == "ardupilot" else "px4", HOME,
                                      [_wp(0)]), [MISSION], check=False)
    for name, answer in answers(link).items():
        print(f"| {name} | {answer} |")
    link.close()
