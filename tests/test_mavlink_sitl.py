"""Upload, download, clear and verify against real ArduCopter 4.6 SITL; and the simulated vehicle's
ArduPilot flavour held to what the real one does on the wire, message by message."""

from __future__ import annotations

import math
import subprocess
import sys
import time
from pathlib import Path

import pytest

from mavplan.mavlink import operations as ops
from mavplan.dialect import MAV, message
from mavplan.mavlink.results import Failure
from mavplan.mavlink.sim import SimConfig
from mavplan.mission.model import FENCE, MISSION, Mission, MissionItem

from mavlink_helpers import (autopilot_link, check_clear_every_list, check_plan_round_trip, paper_mission, running_sim,
                             vehicle_link, wps)

MISSIONS = Path(__file__).resolve().parent.parent / "missions"
PROTOCOL = {"MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK", "MISSION_COUNT", "MISSION_ITEM",
            "MISSION_ITEM_INT"}


@pytest.fixture
def sitl_link(arducopter):
    with autopilot_link(arducopter.url, "ardupilot", wait=20) as link:
        yield link


def test_paper_plan_uploads_verifies_and_comes_back_through_a_plan_file(sitl_link, tmp_path):
    check_plan_round_trip(sitl_link, "ardupilot", tmp_path)


def test_what_arducopter_keeps_of_each_kind_of_item_is_what_verify_expects(sitl_link):
    home = paper_mission("ardupilot").home
    nan = math.nan
    rel, msn = MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV.MAV_FRAME_MISSION
    planned = [
        MissionItem(0, rel, MAV.MAV_CMD_NAV_TAKEOFF, param1=15, param4=nan, x=-35.3630, y=149.1652, z=12.34),
        MissionItem(0, msn, MAV.MAV_CMD_DO_CHANGE_SPEED, param1=1, param2=4.5, param3=-1),
        MissionItem(0, rel, MAV.MAV_CMD_NAV_WAYPOINT, param1=3.5, param2=2.5, param3=1.25, param4=45,
                    x=-35.3629, y=149.1653, z=20.0),
        MissionItem(0, rel, MAV.MAV_CMD_NAV_LOITER_TIME, param1=5, param3=-1, param4=1, x=-35.3628, y=149.1654, z=21),
        MissionItem(0, MAV.MAV_FRAME_GLOBAL, MAV.MAV_CMD_NAV_WAYPOINT, x=-35.3627, y=149.1655, z=604.5),
        MissionItem(0, rel, MAV.MAV_CMD_NAV_LAND, param4=nan, x=-35.3626, y=149.1656, z=0),
        MissionItem(0, msn, MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH),
    ]
    mission = Mission.assemble("ardupilot", home, planned)
    r = ops.upload(sitl_link, mission, [MISSION])[0]
    assert r.ok, r.error


def test_too_many_items_is_refused_with_the_vehicles_capacity(sitl_link):
    mission = Mission.assemble("ardupilot", paper_mission().home, wps(1000))
    r = ops.upload(sitl_link, mission, [MISSION], method="mission")[0]
    assert r.failure is Failure.REFUSED and r.result_code == MAV.MAV_MISSION_NO_SPACE
    assert "at most" in r.error and "keeps its previous mission" in r.error
    # By FTP ArduCopter loads the file as far as it can hold it, and says nothing: the read-back
    # shows it, the mission protocol then says why, and the error what the file left.
    r = ops.upload(sitl_link, mission, [MISSION])[0]
    assert r.failure is Failure.REFUSED and r.result_code == MAV.MAV_MISSION_NO_SPACE and r.method == "mission"
    assert "at most 650" in r.error and "holds a partial mission: the 650 items it loaded of the mission file" \
        in r.error


def test_a_refused_item_leaves_a_partial_mission_and_on_fail_clear_clears_it(sitl_link):
    home = paper_mission().home
    assert ops.upload(sitl_link, Mission.assemble("ardupilot", home, wps(12, -35.3630)), [MISSION])[0].ok
    bad = wps(8, -35.3620)
    bad[5] = bad[5].replace(x=95.0)  # ArduPilot: MAV_MISSION_INVALID_PARAM5_X
    # how the mission protocol leaves it (by FTP see test_mavlink_ftp_sitl.py); its own answer, unchecked
    r = ops.upload(sitl_link, Mission.assemble("ardupilot", home, bad), [MISSION], check=False, method="mission")[0]
    assert r.failure is Failure.REFUSED and r.result_code == MAV.MAV_MISSION_INVALID_PARAM5_X and r.at_item == 6
    assert "partial mission" in r.error
    held, _ = ops.download(sitl_link, [MISSION])
    lats = [it.x for it in held.mission[1:]]
    assert len(lats) == 8 and lats[0] == pytest.approx(-35.3620) and lats[6] == pytest.approx(-35.3630 + 6e-6)
    r = ops.upload(sitl_link, Mission.assemble("ardupilot", home, bad), [MISSION], on_fail="clear", check=False)[0]
    assert "was cleared" in r.error and r.method == "mission"  # auto: the file did not load whole
    held, _ = ops.download(sitl_link, [MISSION])
    assert held.planned_items() == []


def test_clear_every_list(sitl_link):
    check_clear_every_list(sitl_link, "ardupilot")


def test_mavplan_upload_command_against_sitl(arducopter, tmp_path):
    r = subprocess.run([sys.executable, "-m", "mavplan", "upload", MISSIONS / "paper.yaml", "--planner", "visibility",
                        "--connect", arducopter.url, "--json"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert len(r.stdout.splitlines()) == 3
    r = subprocess.run([sys.executable, "-m", "mavplan", "download", "--connect", arducopter.url, "-o",
                        tmp_path / "d.waypoints"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr


def test_upload_with_no_file_sends_the_built_in_scenario_and_holds_fence_margin(arducopter, tmp_path):
    """`mavplan upload --connect URL`: the built-in scenario, planned and verified. A scenario
    whose fence keeps less than ArduCopter's FENCE_MARGIN from the route is warned about, and
    --set-params sets the parameter (ArduCopter's PARAM_VALUE confirms it)."""
    import yaml

    r = subprocess.run([sys.executable, "-m", "mavplan", "upload", "--connect", arducopter.url], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "from <builtin>/paper.yaml" in r.stderr and "fence: FENCE_MARGIN is 2 m, within" in r.stderr
    doc = yaml.safe_load((MISSIONS / "paper.yaml").read_text())
    doc["vehicle"]["wingspan"] = 1.5
    narrow = tmp_path / "narrow.yaml"
    narrow.write_text(yaml.safe_dump(doc))
    base = [sys.executable, "-m", "mavplan", "upload", narrow, "--connect", arducopter.url]
    r = subprocess.run(base, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "warning: FENCE_MARGIN is 2 m, more than the 1.51 m the fence keeps" in r.stderr
    r = subprocess.run([*base, "--set-params"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "set FENCE_MARGIN = 1.51 (was 2)" in r.stderr, r.stderr
    r = subprocess.run(base, capture_output=True, text=True, timeout=120)
    assert "FENCE_MARGIN is 1.51 m, within the fence's margin of 1.51 m" in r.stderr, r.stderr
    with vehicle_link(arducopter.url, wait=20) as link:  # leave the session's SITL as it was
        from mavplan.mavlink.params import read_param, write_param

        write_param(link, "FENCE_MARGIN", 2.0)
        assert read_param(link, "FENCE_MARGIN") == 2.0
        assert read_param(link, "NO_SUCH_PARAM", timeout=0.3, retries=1) is None


# ---------------------------------------------------------------------------- the sim against the real thing

def _drain(link, quiet: float = 0.03) -> None:
    """Let what is still on its way from the previous step arrive and be dropped."""
    end = time.monotonic() + quiet
    while time.monotonic() < end:
        link.receive(0.02)


def _first_reply(link, msg, wait: float, src: int | None = None, crossed=None):
    """Send ``msg`` and return the first mission-protocol message addressed to us, summarised.

    ``crossed``: the vehicle's last request. Sent again by its own timer (ArduPilot re-requests
    after 1 s of its time, 0.1 s at speedup 10), it can cross ``msg`` on the wire; it is then
    not the answer to ``msg``, and what comes next within ``wait`` is (else ``crossed`` again)."""
    _drain(link)
    if src is not None:
        own = link.mav.srcSystem
        link.mav.srcSystem = src
    link.send(msg)
    if src is not None:
        link.mav.srcSystem = own
    end = time.monotonic() + wait
    seen = None
    while time.monotonic() < end:
        for m in link.receive(0.05):
            kind = m.get_type()
            if kind not in PROTOCOL or getattr(m, "target_system", 255) not in (0, src or 255):
                continue
            reply = _summary(m)
            if crossed is None or reply != crossed:
                return reply
            seen = reply
    return seen


def _summary(m) -> tuple:
    kind = m.get_type()
    if kind == "MISSION_ACK":
        return kind, int(m.type), int(m.mission_type)
    if kind == "MISSION_COUNT":
        return kind, int(m.count), int(m.mission_type)
    if kind in ("MISSION_ITEM", "MISSION_ITEM_INT"):
        return kind, int(m.seq), int(m.frame), int(m.command)
    return kind, int(m.seq), int(m.mission_type)


def _script(link) -> list:
    """One fixed exchange: out-of-sequence and repeated items, a second ground station, downloads
    past the end, float requests, clears. Returns the vehicle's first reply to each step."""
    t = link.vehicle.target
    it = [w.replace(seq=i) for i, w in enumerate(wps(3))]
    item = lambda i, mtype=MISSION, **kw: it[i].replace(mission_type=mtype, **kw).to_mavlink(t[0], t[1], MAV)
    fence = [MissionItem(i, MAV.MAV_FRAME_GLOBAL, MAV.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, param1=3,
                         x=-35.3630 + (i == 1) * 1e-4, y=149.1652 + (i == 2) * 1e-4, mission_type=FENCE)
             for i in range(3)]
    m = lambda name, **kw: message(name, target_system=t[0], target_component=t[1], **kw)
    steps = [
        (m("MISSION_CLEAR_ALL", mission_type=MISSION), 0.5, None),
        (m("MISSION_COUNT", count=3, mission_type=MISSION), 0.5, None),
        (item(1), 0.5, None),  # out of sequence
        (item(0), 0.5, None),
        (m("MISSION_COUNT", count=3, mission_type=MISSION), 0.5, 254),  # another ground station
        (item(1), 0.5, None),
        (m("MISSION_REQUEST_LIST", mission_type=MISSION), 0.5, None),  # during an upload
        (item(2), 0.5, None),
        (item(2), 0.15, None),  # repeated after completion
        (m("MISSION_REQUEST_LIST", mission_type=MISSION), 0.5, None),
        (m("MISSION_REQUEST_INT", seq=0, mission_type=MISSION), 0.5, None),  # home
        (m("MISSION_REQUEST", seq=2, mission_type=MISSION), 0.5, None),  # float request
        (m("MISSION_REQUEST_INT", seq=9, mission_type=MISSION), 0.5, None),  # past the end
        (m("MISSION_COUNT", count=3, mission_type=FENCE), 0.5, None),
        (fence[0].to_mavlink(t[0], t[1], MAV), 0.5, None),
        (fence[1].to_mavlink(t[0], t[1], MAV), 0.5, None),
        (fence[2].to_mavlink(t[0], t[1], MAV), 0.5, None),
        (m("MISSION_REQUEST_LIST", mission_type=FENCE), 0.5, None),
        (m("MISSION_CLEAR_ALL", mission_type=FENCE), 0.5, None),
        (m("MISSION_CLEAR_ALL", mission_type=MISSION), 0.5, None),
    ]
    replies, last_request = [], None
    for msg, wait, src in steps:
        sends_item = msg.get_type() in ("MISSION_ITEM_INT", "MISSION_ITEM")
        reply = _first_reply(link, msg, wait, src, crossed=last_request if sends_item else None)
        replies.append(reply)
        if src is None and reply is not None:
            last_request = reply if reply[0] in ("MISSION_REQUEST", "MISSION_REQUEST_INT") else None
    return replies


def test_the_simulated_ardupilot_answers_as_arducopter_does(sitl_link):
    # past the boot-time NO_SPACE first (mavplan's upload waits it out)
    assert ops.upload(sitl_link, Mission.assemble("ardupilot", paper_mission().home, wps(1)), [MISSION])[0].ok
    real = _script(sitl_link)
    with running_sim(SimConfig(autopilot="ardupilot", boot_not_ready_s=0, speedup=10)) as (sim, url), \
            vehicle_link(url) as link:
        simulated = _script(link)
    assert all(r is not None for i, r in enumerate(real) if i != 8), real
    for i, (a, b) in enumerate(zip(real, simulated)):
        if a is not None and a[0] in ("MISSION_ITEM_INT", "MISSION_ITEM") and i == 10:
            a, b = a[:2], b[:2]  # home: the frame and command of the vehicle's own home item
        assert a == b, f"step {i}: ArduCopter answered {a}, the sim {b}"
