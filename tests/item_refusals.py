"""Broken mission, fence and rally items sent as they are, for holding the simulated vehicle to
real autopilots: each case uploads a short list whose item 1 is broken in one field, with
mavplan's own checks off, and records what the vehicle answered.

``python tests/item_refusals.py URL`` prints the answers of the vehicle at URL as a table.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from typing import Callable

from mavplan.frame import GeoPoint
from mavplan.mavlink import operations as ops
from mavplan.mavlink.dialect import MAV, message, result_name
from mavplan.mavlink.transfer import Timing
from mavplan.mission import FENCE, MISSION, RALLY, Mission, MissionItem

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
    name: str
    mission_type: int
    broken: Callable[[MissionItem], MissionItem]  # item 1 of the list, broken
    stops_ardupilot: bool = False  # ArduCopter 4.6.2 SITL aborts on it (a floating-point exception)

    def items(self) -> list[MissionItem]:
        make = {MISSION: _wp, FENCE: _vertex, RALLY: _rally}[self.mission_type]
        items = [make(i) for i in range(3)]
        items[1] = self.broken(items[1])
        return items


def _speed(it: MissionItem, **kw) -> MissionItem:
    fields = dict(frame=MSN, command=MAV.MAV_CMD_DO_CHANGE_SPEED, param1=1, param2=5, param3=-1, x=0, y=0, z=0)
    return it.replace(**{**fields, **kw})


CASES = [
    Case("command 60000 (no MAV_CMD)", MISSION, lambda it: it.replace(command=60000)),
    Case("command 0", MISSION, lambda it: it.replace(command=0)),
    Case("command MAV_CMD_NAV_PATHPLANNING (81)", MISSION, lambda it: it.replace(command=81)),
    Case("frame 77 (no MAV_FRAME), NAV_WAYPOINT", MISSION, lambda it: it.replace(frame=77)),
    Case("frame 77, DO_CHANGE_SPEED", MISSION, lambda it: _speed(it, frame=77)),
    Case("frame LOCAL_NED, NAV_WAYPOINT", MISSION, lambda it: it.replace(frame=MAV.MAV_FRAME_LOCAL_NED)),
    Case("frame MISSION, NAV_WAYPOINT", MISSION, lambda it: it.replace(frame=MSN)),
    Case("frame GLOBAL_RELATIVE_ALT, DO_CHANGE_SPEED", MISSION, lambda it: _speed(it, frame=REL)),
    Case("latitude 123", MISSION, lambda it: it.replace(x=123.0)),
    Case("longitude 200", MISSION, lambda it: it.replace(y=200.0)),
    Case("altitude NaN", MISSION, lambda it: it.replace(z=math.nan)),
    Case("altitude 90000 m", MISSION, lambda it: it.replace(z=90_000.0)),
    Case("param1 NaN, NAV_WAYPOINT", MISSION, lambda it: it.replace(param1=math.nan)),
    Case("param4 NaN, NAV_WAYPOINT", MISSION, lambda it: it.replace(param4=math.nan)),
    Case("param3 NaN, NAV_LAND", MISSION, lambda it: it.replace(command=MAV.MAV_CMD_NAV_LAND, param3=math.nan)),
    Case("param2 NaN, DO_CHANGE_SPEED", MISSION, lambda it: _speed(it, param2=math.nan)),
    Case("param4 NaN, DO_CHANGE_SPEED", MISSION, lambda it: _speed(it, param4=math.nan)),
    Case("param4 NaN, NAV_LOITER_UNLIM", MISSION,
         lambda it: it.replace(command=MAV.MAV_CMD_NAV_LOITER_UNLIM, param4=math.nan)),
    Case("param1 inf, NAV_WAYPOINT", MISSION, lambda it: it.replace(param1=math.inf)),
    Case("current 2", MISSION, lambda it: it.replace(current=2)),
    Case("autocontinue 2", MISSION, lambda it: it.replace(autocontinue=2)),
    Case("fence vertex frame 77", FENCE, lambda it: it.replace(frame=77)),
    Case("fence vertex latitude 123", FENCE, lambda it: it.replace(x=123.0)),
    Case("fence vertex param1 NaN", FENCE, lambda it: it.replace(param1=math.nan), stops_ardupilot=True),
    Case("fence command NAV_WAYPOINT", FENCE, lambda it: it.replace(command=MAV.MAV_CMD_NAV_WAYPOINT)),
    Case("rally frame 77", RALLY, lambda it: it.replace(frame=77)),
    Case("rally latitude 123", RALLY, lambda it: it.replace(x=123.0)),
    Case("rally command NAV_WAYPOINT", RALLY, lambda it: it.replace(command=MAV.MAV_CMD_NAV_WAYPOINT)),
    Case("rally altitude NaN", RALLY, lambda it: it.replace(z=math.nan), stops_ardupilot=True),
]


# What ArduCopter 4.6.2 SITL and PX4 1.15.4 SIH answered, case by case (measured with this
# file; "at N" is the mission seq, ArduPilot's home being seq 0). LINK_LOST: SITL aborted.
_AP = {
    "command 60000 (no MAV_CMD)": "MAV_MISSION_UNSUPPORTED at 2", "command 0": "MAV_MISSION_INVALID at 2",
    "command MAV_CMD_NAV_PATHPLANNING (81)": "MAV_MISSION_UNSUPPORTED at 2",
    "frame 77 (no MAV_FRAME), NAV_WAYPOINT": "MAV_MISSION_UNSUPPORTED_FRAME at 2",
    "frame 77, DO_CHANGE_SPEED": "accepted", "frame LOCAL_NED, NAV_WAYPOINT": "MAV_MISSION_UNSUPPORTED_FRAME at 2",
    "frame MISSION, NAV_WAYPOINT": "accepted", "frame GLOBAL_RELATIVE_ALT, DO_CHANGE_SPEED": "accepted",
    "latitude 123": "MAV_MISSION_INVALID_PARAM5_X at 2", "longitude 200": "MAV_MISSION_INVALID_PARAM6_Y at 2",
    "altitude NaN": "MAV_MISSION_INVALID_PARAM7 at 2", "altitude 90000 m": "MAV_MISSION_INVALID_PARAM7 at 2",
    "param1 NaN, NAV_WAYPOINT": "MAV_MISSION_INVALID_PARAM1 at 2", "param4 NaN, NAV_WAYPOINT": "accepted",
    "param3 NaN, NAV_LAND": "MAV_MISSION_INVALID_PARAM3 at 2",
    "param2 NaN, DO_CHANGE_SPEED": "MAV_MISSION_INVALID_PARAM2 at 2",
    "param4 NaN, DO_CHANGE_SPEED": "MAV_MISSION_INVALID_PARAM4 at 2", "param4 NaN, NAV_LOITER_UNLIM": "accepted",
    "param1 inf, NAV_WAYPOINT": "MAV_MISSION_INVALID_PARAM1 at 2", "current 2": "accepted",
    "autocontinue 2": "accepted", "fence vertex frame 77": "MAV_MISSION_UNSUPPORTED_FRAME at 1",
    "fence vertex latitude 123": "MAV_MISSION_ERROR at 2", "fence vertex param1 NaN": "LINK_LOST",
    "fence command NAV_WAYPOINT": "MAV_MISSION_UNSUPPORTED at 1", "rally frame 77": "MAV_MISSION_UNSUPPORTED_FRAME at 1",
    "rally latitude 123": "MAV_MISSION_INVALID_PARAM5_X at 1", "rally command NAV_WAYPOINT": "MAV_MISSION_UNSUPPORTED at 1",
    "rally altitude NaN": "LINK_LOST",
}
_PX4 = {
    "command 60000 (no MAV_CMD)": "MAV_MISSION_UNSUPPORTED at 1", "command 0": "MAV_MISSION_UNSUPPORTED at 1",
    "command MAV_CMD_NAV_PATHPLANNING (81)": "MAV_MISSION_UNSUPPORTED at 1",
    "frame 77 (no MAV_FRAME), NAV_WAYPOINT": "MAV_MISSION_UNSUPPORTED_FRAME at 1",
    "frame 77, DO_CHANGE_SPEED": "MAV_MISSION_UNSUPPORTED_FRAME at 1",
    "frame LOCAL_NED, NAV_WAYPOINT": "MAV_MISSION_UNSUPPORTED_FRAME at 1",
    "frame MISSION, NAV_WAYPOINT": "MAV_MISSION_UNSUPPORTED at 1",
    "frame GLOBAL_RELATIVE_ALT, DO_CHANGE_SPEED": "MAV_MISSION_UNSUPPORTED at 1",
    "fence vertex frame 77": "MAV_MISSION_UNSUPPORTED_FRAME at 1", "fence vertex param1 NaN": "MAV_MISSION_ERROR at 1",
    "rally frame 77": "MAV_MISSION_UNSUPPORTED_FRAME at 1",
}
MEASURED = {"ardupilot": _AP}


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
    return f"{result_name(r.result_code)} at {r.at_item}"


def count_outcome(link, mission_type: int, count: int) -> str:
    """What the vehicle answers a MISSION_COUNT of ``count`` with (then the transfer is cancelled)."""
    t = link.vehicle.target
    link.send(message("MISSION_COUNT", target_system=t[0], target_component=t[1], count=count,
                      mission_type=mission_type))
    answer = "no answer"
    for _ in range(40):
        for m in link.receive(0.05):
            if m.get_type() == "MISSION_ACK":
                answer = result_name(m.type)
            elif m.get_type() in ("MISSION_REQUEST", "MISSION_REQUEST_INT") and answer == "no answer":
                answer = f"{m.get_type()} {m.seq}"
        if answer != "no answer":
            break
    link.send(message("MISSION_ACK", target_system=t[0], target_component=t[1],
                      type=MAV.MAV_MISSION_OPERATION_CANCELLED, mission_type=mission_type))
    return answer


COUNTS = [("mission count 65535", MISSION, 65535), ("fence count 256", FENCE, 256), ("rally count 256", RALLY, 256)]
MEASURED["px4"] = {case.name: _PX4.get(case.name, "accepted") for case in CASES}
for _name, _, _ in COUNTS:
    MEASURED["ardupilot"][_name] = MEASURED["px4"][_name] = "MAV_MISSION_NO_SPACE"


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
