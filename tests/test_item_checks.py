"""Mission files are checked before anything is sent: each broken field of a .plan, a .waypoints
file or a fence/rally file is one line naming the file's field (exit 2), before any connection;
what depends on the vehicle is checked after its heartbeat and before MISSION_COUNT; and the
simulated vehicle answers broken items as ArduCopter 4.6.2 and PX4 1.15.4 did."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time

import pytest

from mavplan.cli import main
from mavplan.errors import MavplanError
from mavplan.formats.base import FormatError
from mavplan.formats.qgc_plan import dumps_plan, loads_plan
from mavplan.formats.waypoints import dumps_waypoints, loads_items, loads_waypoints
from mavplan.mission.item_checks import MAX_LIST_ITEMS, count_problem, nan_allowed
from mavplan.dialect import MAV
from mavplan.mavlink.refusals import check_for_vehicle
from mavplan.mavlink.sim import SimConfig
from mavplan.mavlink.transfer import Timing
from mavplan.mission.model import FENCE, MISSION, RALLY, Mission, MissionItem

import item_refusals as cases
from mavlink_helpers import free_udp_port, running_sim, vehicle_link

HOME = cases.HOME
REL = MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT


def small_mission(autopilot: str = "ardupilot") -> Mission:
    planned = [MissionItem(0, REL, MAV.MAV_CMD_NAV_TAKEOFF, param4=math.nan, x=HOME.lat, y=HOME.lon, z=10),
               *[MissionItem(0, REL, MAV.MAV_CMD_NAV_WAYPOINT, x=HOME.lat + i * 1e-5, y=HOME.lon, z=20)
                 for i in range(1, 4)],
               MissionItem(0, MAV.MAV_FRAME_MISSION, MAV.MAV_CMD_DO_JUMP, param1=2, param2=1),
               MissionItem(0, MAV.MAV_FRAME_MISSION, MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH)]
    fence = [MissionItem(0, MAV.MAV_FRAME_GLOBAL, MAV.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, param1=3,
                         x=HOME.lat + dx, y=HOME.lon + dy) for dx, dy in ((-1e-3, -1e-3), (1e-3, 0), (0, 1e-3))]
    fence.append(MissionItem(0, MAV.MAV_FRAME_GLOBAL, MAV.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, param1=5,
                             x=HOME.lat, y=HOME.lon + 2e-4))
    rally = [MissionItem(0, REL, MAV.MAV_CMD_NAV_RALLY_POINT, x=HOME.lat + 5e-4, y=HOME.lon, z=30)]
    return Mission.assemble(autopilot, HOME, planned, fence, rally)


def plan_doc(autopilot: str = "ardupilot") -> dict:
    return json.loads(dumps_plan(small_mission(autopilot)))


def plan_error(doc: dict | str) -> str:
    text = doc if isinstance(doc, str) else json.dumps(doc).replace('"BIG"', "1e400")
    with pytest.raises(FormatError) as exc:
        loads_plan(text, "m.plan")
    message = str(exc.value)
    assert "\n" not in message
    return message


# --------------------------------------------------------------------------- .plan


def test_a_good_plan_reads_back():
    m = loads_plan(dumps_plan(small_mission()), "m.plan")
    assert len(m.mission) == 7 and len(m.fence) == 4 and len(m.rally) == 1
    assert m.places.place(m, MISSION, 3).field("x") == "mission.items[2].params[4]"
    assert m.places.place(m, MISSION, 0).field("y") == "mission.plannedHomePosition[1]"
    assert m.places.place(m, FENCE, 3).field("param1") == "geoFence.circles[0].circle.radius"


@pytest.mark.parametrize("change, message", [
    (lambda d: d["mission"]["items"][2].update(command=99999), "mission.items[2].command: 99999 is not a MAV_CMD"),
    (lambda d: d["mission"]["items"][2].update(frame=77), "mission.items[2].frame: 77 is not a MAV_FRAME"),
    (lambda d: d["mission"]["items"][2]["params"].__setitem__(4, 123),
     "mission.items[2].params[4]: 123.0000000 is outside +-90 degrees"),
    (lambda d: d["mission"]["items"][1]["params"].__setitem__(5, -400),
     "mission.items[1].params[5]: -400.0000000 is outside +-180 degrees"),
    (lambda d: d["mission"]["items"][1]["params"].__setitem__(6, "BIG"),
     "mission.items[1].params[6]: inf is not a finite number"),
    (lambda d: d["mission"]["items"][1]["params"].__setitem__(0, None),
     "mission.items[1].params[0]: NaN (null) where MAV_CMD_NAV_WAYPOINT needs a number"),
    (lambda d: d["mission"]["items"][4]["params"].__setitem__(0, None),
     "mission.items[4].params[0]: NaN (null) where MAV_CMD_DO_JUMP needs a number"),
    (lambda d: d["mission"]["items"][4]["params"].__setitem__(0, "BIG"),
     "mission.items[4].params[0]: inf is infinite"),
    (lambda d: d["mission"]["items"][1]["params"].__setitem__(1, 1e39),
     "mission.items[1].params[1]: 1e+39 does not fit MAVLink's float32 field"),
    (lambda d: d["mission"].update(firmwareType=99), "mission.firmwareType: 99 is not a MAV_AUTOPILOT"),
    (lambda d: d["mission"].update(vehicleType=999), "mission.vehicleType: 999 is not a MAV_TYPE"),
    (lambda d: d["mission"]["plannedHomePosition"].__setitem__(0, 91),
     "mission.plannedHomePosition[0]: 91.0000000 is outside +-90 degrees"),
    (lambda d: d["geoFence"]["polygons"][0]["polygon"][1].__setitem__(0, 123),
     "geoFence.polygons[0].polygon[1][0]: 123.0000000 is outside +-90 degrees"),
    (lambda d: d["geoFence"]["circles"][0]["circle"].update(radius="BIG"),
     "geoFence.circles[0].circle.radius: inf is infinite"),
    (lambda d: d["rallyPoints"]["points"][0].__setitem__(2, 1e39),
     "rallyPoints.points[0][2]: 1e+39 m is beyond the +-83000 m ArduPilot accepts"),
])
def test_each_broken_plan_field_is_named(change, message):
    doc = plan_doc()
    change(doc)
    assert plan_error(doc).startswith(f"m.plan: {message}")


def test_a_plan_with_more_items_than_16_bit_sequence_numbers_is_refused_at_once():
    doc = plan_doc()
    item = doc["mission"]["items"][1]
    doc["mission"]["items"] = [item] * 77_000
    assert plan_error(doc) == ("m.plan: mission.items: 77001 items with the home item ArduPilot keeps at seq 0: "
                               "more than the 65535 that MAVLink's 16-bit sequence numbers can number")
    assert count_problem(MAX_LIST_ITEMS) is None and count_problem(MAX_LIST_ITEMS + 1) is not None


def test_a_truncated_plan_is_malformed_json():
    text = dumps_plan(small_mission())
    assert "malformed JSON" in plan_error(text[: len(text) // 2])


def test_a_broken_item_in_a_survey_is_named_by_its_path():
    doc = plan_doc()
    sub = [dict(doc["mission"]["items"][1]), dict(doc["mission"]["items"][2], frame=99)]
    doc["mission"]["items"].append({"type": "ComplexItem", "complexItemType": "survey",
                                    "TransectStyleComplexItem": {"Items": sub}})
    assert plan_error(doc).startswith("m.plan: mission.items[6].TransectStyleComplexItem.Items[1].frame: 99 is not")


def test_nan_is_allowed_where_mavlink_gives_it_a_meaning():
    assert nan_allowed(MAV.MAV_CMD_NAV_WAYPOINT, 4) and not nan_allowed(MAV.MAV_CMD_NAV_WAYPOINT, 1)
    assert nan_allowed(MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH, 1)  # "Empty"
    assert nan_allowed(MAV.MAV_CMD_DO_CHANGE_SPEED, 4) and not nan_allowed(MAV.MAV_CMD_DO_CHANGE_SPEED, 2)


# --------------------------------------------------------------------------- .waypoints, fence and rally files


def waypoints_error(text: str, read=lambda t: loads_waypoints(t, "m.waypoints")) -> str:
    with pytest.raises(FormatError) as exc:
        read(text)
    assert "\n" not in str(exc.value)
    return str(exc.value)


def with_cell(text: str, line: int, column: int, value: str) -> str:
    """``text`` with the cell of (1-based) ``line`` and 0-based ``column`` replaced."""
    lines = text.splitlines()
    cells = lines[line - 1].split("\t")
    cells[column] = value
    lines[line - 1] = "\t".join(cells)
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("line, column, value, message", [
    (4, 3, "70000", "line 4: command: 70000 is not a MAV_CMD"),
    (4, 8, "95", "line 4: latitude: 95.0000000 is outside +-90 degrees"),
    (4, 9, "-400", "line 4: longitude: -400.0000000 is outside +-180 degrees"),
    (4, 2, "99", "line 4: frame: 99 is not a MAV_FRAME"),
    (4, 0, "7", "line 4: index: 7 where 2 belongs (the indices run 0, 1, 2, ... in the order of the lines)"),
    (4, 10, "nan", "line 4: altitude: nan is not a finite number"),
    (4, 1, "2", "line 4: current: 2 is neither 0 nor 1"),
    (4, 11, "5", "line 4: autocontinue: 5 is neither 0 nor 1"),
    (4, 4, "inf", "line 4: param1: inf is infinite"),
    (4, 4, "nan", "line 4: param1: NaN (null) where MAV_CMD_NAV_WAYPOINT needs a number"),
    (2, 8, "-95", "line 2: latitude: -95.0000000 is outside +-90 degrees"),  # home
    (4, 3, "x", "line 4: command: must be an integer, got 'x'"),
])
def test_each_broken_waypoints_field_is_named(line, column, value, message):
    text = dumps_waypoints(small_mission())
    assert waypoints_error(with_cell(text, line, column, value)) == f"m.waypoints: {message}"


def test_home_written_with_command_0_is_read():
    text = with_cell(dumps_waypoints(small_mission()), 2, 3, "0")  # as Mission Planner writes it
    assert loads_waypoints(text, "m.waypoints").home.lat == pytest.approx(HOME.lat)
    assert "command: 0 is not a MAV_CMD" in waypoints_error(with_cell(text, 3, 3, "0"))


def test_fence_and_rally_files_are_checked_line_by_line():
    from mavplan.formats.waypoints import dumps_items

    m = small_mission()
    fence = dumps_items(m.fence)
    assert len(loads_items(fence, "f.fence.txt", FENCE)) == 4
    read = lambda t: loads_items(t, "f.fence.txt", FENCE)  # noqa: E731
    assert waypoints_error(with_cell(fence, 3, 4, "nan"), read) == \
        "f.fence.txt: line 3: param1: NaN (null) where MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION needs a number"
    assert waypoints_error(with_cell(fence, 5, 0, "4"), read).startswith("f.fence.txt: line 5: index: 4 where 3")
    rally = dumps_items(m.rally)
    assert waypoints_error(with_cell(rally, 2, 10, "nan"), lambda t: loads_items(t, "r.rally.txt", RALLY)) == \
        "r.rally.txt: line 2: altitude: nan is not a finite number"


# --------------------------------------------------------------------------- for the vehicle, before MISSION_COUNT


def vehicle_error(mission: Mission, flavour: str, types=(MISSION, FENCE, RALLY)) -> str:
    with pytest.raises(MavplanError) as exc:
        check_for_vehicle(mission, flavour, types)
    assert "\n" not in str(exc.value) and exc.value.exit_code == 2
    return str(exc.value)


def test_what_the_autopilot_refuses_is_named_in_the_file():
    text = with_cell(dumps_waypoints(small_mission()), 4, 2, str(MAV.MAV_FRAME_LOCAL_NED))
    m = loads_waypoints(text, "m.waypoints")
    assert vehicle_error(m, "ardupilot") == ("m.waypoints: line 4: frame: 1 (MAV_FRAME_LOCAL_NED): ArduPilot answers "
                                             "MAV_MISSION_UNSUPPORTED_FRAME for this in a MAV_CMD_NAV_WAYPOINT item")
    # the same file for a PX4 vehicle: its items one seq lower, the same line
    px4 = Mission.assemble("px4", m.home, m.planned_items(), places=m.places)
    assert vehicle_error(px4, "px4").startswith("m.waypoints: line 4: frame: 1 (MAV_FRAME_LOCAL_NED): PX4 answers "
                                                "MAV_MISSION_UNSUPPORTED_FRAME")
    check_for_vehicle(m, "generic", (MISSION,))  # another autopilot: its rules are not known


def test_nan_that_mavlink_allows_but_ardupilot_refuses():
    doc = plan_doc()
    land = dict(doc["mission"]["items"][1], command=MAV.MAV_CMD_NAV_LAND)
    land["params"] = [0, 0, None, None, HOME.lat, HOME.lon, 0]  # param3 "Empty.", param4 yaw: NaN allowed
    doc["mission"]["items"][1] = land
    m = loads_plan(json.dumps(doc), "m.plan")
    assert vehicle_error(m, "ardupilot").startswith("m.plan: mission.items[1].params[2]: nan: ArduPilot answers "
                                                    "MAV_MISSION_INVALID_PARAM3")
    check_for_vehicle(Mission.assemble("px4", m.home, m.planned_items()), "px4", (MISSION,))


def test_a_fence_larger_than_any_such_vehicle_stores():
    doc = plan_doc()
    doc["geoFence"]["circles"] = [doc["geoFence"]["circles"][0]] * 300
    m = loads_plan(json.dumps(doc), "m.plan")
    assert vehicle_error(m, "ardupilot", (FENCE,)) == ("m.plan: geoFence: 303 fence items: more than the 255 any "
                                                       "ArduPilot vehicle stores (it would answer MAV_MISSION_NO_SPACE)")
    check_for_vehicle(m, "ardupilot", (MISSION,))  # the fence is not sent


def test_a_built_mission_is_named_by_its_item():
    m = small_mission()
    m.mission[3] = m.mission[3].replace(frame=MAV.MAV_FRAME_LOCAL_NED)
    assert vehicle_error(m, "ardupilot", (MISSION,)).startswith("mission item 3 (MAV_CMD_NAV_WAYPOINT): frame 1 "
                                                                "(MAV_FRAME_LOCAL_NED): ArduPilot answers")


def test_upload_refuses_before_mission_count_and_sends_nothing(tmp_path, capsys):
    path = tmp_path / "m.waypoints"
    path.write_text(with_cell(dumps_waypoints(small_mission()), 4, 2, str(MAV.MAV_FRAME_LOCAL_NED)))
    with running_sim(autopilot="ardupilot") as (sim, url):
        before = sim.store.changes
        assert main(["upload", str(path), "--connect", url, "-q"]) == 2
        assert sim.store.changes == before and sim.server.upload is None
    err = capsys.readouterr().err
    assert "uploading" not in err and err.splitlines()[-1] == (
        f"mavplan: error: {path}: line 4: frame: 1 (MAV_FRAME_LOCAL_NED): ArduPilot answers "
        "MAV_MISSION_UNSUPPORTED_FRAME for this in a MAV_CMD_NAV_WAYPOINT item")


# --------------------------------------------------------------------------- the sim answers as SITL did


def sim_answers(autopilot: str) -> dict[str, str]:
    timing = Timing(timeout_s=0.5, retries=2)
    with running_sim(SimConfig(autopilot=autopilot, boot_not_ready_s=0, speedup=10)) as (sim, url), \
            vehicle_link(url) as link:
        out = cases.answers(link)
    for case in cases.CASES:
        if case.stops_ardupilot and autopilot == "ardupilot":
            with running_sim(SimConfig(autopilot=autopilot, boot_not_ready_s=0, speedup=10)) as (sim, url), \
                    vehicle_link(url) as link:
                end = time.monotonic() + 0.5
                while time.monotonic() < end:  # its heartbeat rate, by which a silent vehicle is a lost link
                    link.receive(0.1)
                out[case.name] = cases.outcome(link, case, timing)
    return out


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_the_sim_answers_broken_items_as_the_real_autopilot_did(autopilot):
    simulated = sim_answers(autopilot)
    differences = [f"{name}: {autopilot} answered {real}, the sim {simulated.get(name)}"
                   for name, real in cases.MEASURED[autopilot].items() if simulated.get(name) != real]
    assert not differences, differences


# --------------------------------------------------------------------------- the command, before connecting


def test_broken_files_fail_before_any_connection(tmp_path):
    """As a user runs it, to a port nothing listens on: exit 2 and one line, not "no heartbeat"."""
    plan = tmp_path / "m.plan"
    doc = plan_doc()
    doc["mission"]["items"][2]["frame"] = 77
    plan.write_text(json.dumps(doc))
    wp = tmp_path / "m.waypoints"
    wp.write_text(with_cell(dumps_waypoints(small_mission()), 4, 3, "70000"))
    for path, words in ((plan, "mission.items[2].frame: 77 is not a MAV_FRAME"),
                        (wp, "line 4: command: 70000 is not a MAV_CMD")):
        r = subprocess.run([sys.executable, "-m", "mavplan", "upload", str(path), "--connect",
                            f"udpout:127.0.0.1:{free_udp_port()}"], capture_output=True, text=True, timeout=60)
        assert r.returncode == 2 and r.stderr == f"mavplan: error: {path}: {words}\n"
