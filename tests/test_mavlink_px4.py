"""Upload, download, clear and verify against real PX4 1.15 SITL (SIH), its refusals, and the
simulated vehicle's PX4 flavour held to what PX4 does on the wire, step by step."""

from __future__ import annotations

import math
import time

import pytest

from mavplan.mavlink import operations as ops
from mavplan.dialect import MAV, message
from mavplan.mavlink.results import Failure
from mavplan.mavlink.sim import SimConfig
from mavplan.mavlink.verify import compare
from mavplan.mission.model import FENCE, MISSION, Mission, MissionItem

from mavlink_helpers import (autopilot_link, check_clear_every_list, check_plan_round_trip, paper_mission, running_sim,
                             vehicle_link)
from sitl_support import start_px4
from mavlink_helpers import wps
from test_mavlink_sitl import PROTOCOL


@pytest.fixture
def px4_link(px4):
    with autopilot_link(px4.url, "px4", wait=30) as link:
        yield link


def test_paper_plan_uploads_verifies_and_comes_back_through_a_plan_file(px4_link, tmp_path):
    check_plan_round_trip(px4_link, "px4", tmp_path)


def test_what_px4_keeps_of_each_kind_of_item_is_what_verify_expects(px4_link):
    home = paper_mission("px4").home
    rel, msn = MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV.MAV_FRAME_MISSION
    planned = [
        MissionItem(0, rel, MAV.MAV_CMD_NAV_TAKEOFF, param1=15, param4=math.nan, x=-35.3630, y=149.1652, z=12.34),
        MissionItem(0, msn, MAV.MAV_CMD_DO_CHANGE_SPEED, param1=1, param2=4.5, param3=-1),
        MissionItem(0, rel, MAV.MAV_CMD_NAV_WAYPOINT, param1=3.5, param2=2.5, param3=1.25, param4=-90,
                    x=-35.3629, y=149.1653, z=20.0),
        MissionItem(0, rel, MAV.MAV_CMD_NAV_LOITER_TIME, param1=5, param3=10, param4=1, x=-35.3628, y=149.1654, z=21),
        MissionItem(0, MAV.MAV_FRAME_GLOBAL, MAV.MAV_CMD_NAV_WAYPOINT, x=-35.3627, y=149.1655, z=604.5),
        MissionItem(0, rel, MAV.MAV_CMD_NAV_LAND, param4=math.nan, x=-35.3626, y=149.1656, z=0),
        MissionItem(0, msn, MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH),
    ]
    r = ops.upload(px4_link, Mission.assemble("px4", home, planned), [MISSION])[0]
    assert r.ok, r.error


def test_px4_refuses_rtl_in_a_global_frame_and_keeps_its_mission(px4_link):
    home = paper_mission("px4").home
    good = Mission.assemble("px4", home, wps(5))
    assert ops.upload(px4_link, good, [MISSION])[0].ok
    bad = wps(4) + [MissionItem(0, MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH)]
    r = ops.upload(px4_link, Mission.assemble("px4", home, bad), [MISSION], check=False)[0]  # PX4's own answer
    assert r.failure is Failure.REFUSED and r.result_code == MAV.MAV_MISSION_UNSUPPORTED and r.at_item == 4
    assert "keeps its previous mission" in r.error
    held, _ = ops.download(px4_link, [MISSION])
    assert compare(good.mission, held.mission, "px4") is None


def test_px4_refuses_terrain_frames(px4_link):
    items = [it.replace(frame=MAV.MAV_FRAME_GLOBAL_TERRAIN_ALT) for it in wps(3)]
    r = ops.upload(px4_link, Mission.assemble("px4", paper_mission().home, items), [MISSION], check=False)[0]
    assert r.failure is Failure.REFUSED and r.result_code == MAV.MAV_MISSION_UNSUPPORTED_FRAME and r.at_item == 0


def test_px4_refuses_a_fence_larger_than_it_stores(px4_link):
    fence = [MissionItem(0, MAV.MAV_FRAME_GLOBAL, MAV.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, param1=5,
                         x=-35.3630 + i * 1e-4, y=149.1652, mission_type=FENCE) for i in range(300)]
    r = ops.upload(px4_link, Mission.assemble("px4", paper_mission().home, [], fence=fence), [FENCE], check=False)[0]
    assert r.failure is Failure.REFUSED and r.result_code == MAV.MAV_MISSION_NO_SPACE


def test_clear_every_list(px4_link):
    check_clear_every_list(px4_link, "px4")


def _drain(link, quiet: float = 0.03) -> None:
    """Let what is still on its way from the previous step arrive and be dropped."""
    end = time.monotonic() + quiet
    while time.monotonic() < end:
        link.receive(0.02)


def _reply(link, msg, wait: float):
    """The first answer to ``msg``."""
    _drain(link)
    link.send(msg)
    end = time.monotonic() + wait
    while time.monotonic() < end:
        for m in link.receive(0.05):
            kind = m.get_type()
            if kind not in PROTOCOL or getattr(m, "target_system", 255) not in (0, 255):
                continue
            if kind == "MISSION_ACK":
                return kind, int(m.type), int(m.mission_type)
            if kind == "MISSION_COUNT":
                return kind, int(m.count), int(m.mission_type)
            if kind in ("MISSION_ITEM", "MISSION_ITEM_INT"):
                return kind, int(m.seq), int(m.command)
            return kind, int(m.seq), int(m.mission_type)
    return None


def _script(link) -> list:
    t = link.vehicle.target
    it = [w.replace(seq=i) for i, w in enumerate(wps(3))]
    m = lambda name, **kw: message(name, target_system=t[0], target_component=t[1], **kw)
    item = lambda i: it[i].to_mavlink(t[0], t[1], MAV)
    steps = [
        (m("MISSION_CLEAR_ALL", mission_type=MISSION), 0.5),
        (m("MISSION_COUNT", count=3, mission_type=MISSION), 0.5),
        (m("MISSION_COUNT", count=3, mission_type=MISSION), 0.5),  # again at item 0
        (item(1), 0.15),  # out of sequence: ignored
        (item(0), 0.5),
        (m("MISSION_COUNT", count=3, mission_type=MISSION), 0.5),  # mid-transfer
        (m("MISSION_COUNT", count=3, mission_type=MISSION), 0.5),
        (item(0), 0.5),
        (item(1), 0.5),
        (item(2), 0.5),
        (item(2), 0.5),  # repeated after completion: acked again
        (m("MISSION_REQUEST_LIST", mission_type=MISSION), 0.5),
        (m("MISSION_REQUEST_INT", seq=0, mission_type=MISSION), 0.5),
        (m("MISSION_REQUEST_INT", seq=0, mission_type=MISSION), 0.5),  # again
        (m("MISSION_REQUEST_INT", seq=2, mission_type=MISSION), 0.5),  # skipping 1: aborts
        (m("MISSION_REQUEST_INT", seq=1, mission_type=MISSION), 0.15),  # no transfer: ignored
        (m("MISSION_COUNT", count=60000, mission_type=MISSION), 0.5),  # beyond capacity
        (m("MISSION_CLEAR_ALL", mission_type=MISSION), 0.5),
    ]
    return [_reply(link, msg, wait) for msg, wait in steps]


def test_the_simulated_px4_answers_as_px4_does():
    # At speedup 1 (PX4 re-requests every 250 ms and gives up after 5 s, as on a real vehicle)
    # each step's first answer is its answer, not a re-request racing it. The protocol needs
    # no arming, so this PX4 is used as soon as it heartbeats.
    sitl = start_px4(speedup=1)
    try:
        with vehicle_link(sitl.url, wait=30) as link:
            warm_up = Mission.assemble("px4", paper_mission().home, wps(2))  # both in MISSION_ITEM_INT mode
            assert ops.upload(link, warm_up, [MISSION])[0].ok
            real = _script(link)
    finally:
        sitl.stop()
    with running_sim(SimConfig(autopilot="px4", speedup=1)) as (sim, url), vehicle_link(url) as link:
        assert ops.upload(link, warm_up, [MISSION])[0].ok
        simulated = _script(link)
    differences = [f"step {i}: PX4 answered {a}, the sim {b}" for i, (a, b) in enumerate(zip(real, simulated))
                   if a != b]
    assert not differences, differences


def test_px4_answers_to_out_of_range_items(px4_link):
    """What PX4 does with items a ground station should never send; mavplan's own checks
    (mavplan.mission.item_checks, and mavplan.mavlink.refusals before MISSION_COUNT) refuse these."""
    home = paper_mission("px4").home
    bad_lat = [w.replace(x=95.0) if i == 1 else w for i, w in enumerate(wps(3))]
    r = ops.upload(px4_link, Mission.assemble("px4", home, bad_lat), [MISSION], check=False)[0]
    outcome_lat = "accepted" if r.ok else (r.result_code, r.at_item)
    bad_cmd = [w.replace(command=60000) if i == 1 else w for i, w in enumerate(wps(3))]
    r2 = ops.upload(px4_link, Mission.assemble("px4", home, bad_cmd), [MISSION], check=False)[0]
    assert r2.failure is Failure.REFUSED and r2.result_code == MAV.MAV_MISSION_UNSUPPORTED and r2.at_item == 1
    # PX4 1.15 does not range-check latitude on upload (parse_mavlink_mission_item copies it);
    # the upload is then either refused or, when accepted, verified as stored.
    assert outcome_lat == "accepted" or outcome_lat[1] == 1
