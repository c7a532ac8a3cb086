"""The simulated vehicle's side of the mission protocol, flavour by flavour, without sockets: the
rules each test checks are cited from PX4's mavlink_mission.cpp and ArduPilot's
MissionItemProtocol*.cpp in mavplan/mavlink/server.py, and the SITL tests check them on the
real autopilots."""

from __future__ import annotations

import math

import pytest

from mavplan.frame import GeoPoint
from mavplan.dialect import MAV, message
from mavplan.mavlink.server import ARDUPILOT, PX4, MissionServer, MissionStore, TransferFaults
from mavplan.mavlink.storage import ardupilot_form, px4_form
from mavplan.mission.model import FENCE, MISSION, RALLY, MissionItem

GCS = (255, 190)
HOME = GeoPoint(-35.363262, 149.165237, 584.0)


def server(flavour, **kw) -> MissionServer:
    return MissionServer(flavour, MissionStore(flavour, HOME), booted_at=-100.0, **kw)


def wp(seq: int, lat: float = -35.36, mission_type: int = MISSION, **kw) -> MissionItem:
    return MissionItem(seq=seq, frame=MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT, command=MAV.MAV_CMD_NAV_WAYPOINT,
                       x=lat + seq * 1e-4, y=149.16, z=20.0, mission_type=mission_type, **kw)


def count(n: int, mission_type: int = MISSION, src=GCS):
    return message("MISSION_COUNT", src=src, target_system=1, target_component=1, count=n, mission_type=mission_type)


def item(it: MissionItem, src=GCS):
    m = it.to_mavlink(1, 1, MAV)
    m._header = MAV.MAVLink_header(m.id, srcSystem=src[0], srcComponent=src[1])
    return m


def ack_from_gcs(code=0, mission_type=MISSION):
    return message("MISSION_ACK", src=GCS, target_system=1, target_component=1, type=code, mission_type=mission_type)


def proto(msgs) -> list:
    """The protocol messages (STATUSTEXTs left out)."""
    return [m for m in msgs if m.get_type() != "STATUSTEXT"]


def kinds(msgs) -> list[str]:
    return [m.get_type() for m in proto(msgs)]


def upload_all(s: MissionServer, its: list[MissionItem], t: float = 0.0, mission_type: int = MISSION) -> list:
    out = s.handle(count(len(its), mission_type), t)
    for it in its:
        t += 0.001
        out = s.handle(item(it), t)
    return out


def download(s: MissionServer, mission_type: int = MISSION, t: float = 10.0) -> list[MissionItem]:
    out = proto(s.handle(message("MISSION_REQUEST_LIST", src=GCS, target_system=1, target_component=1,
                                 mission_type=mission_type), t))
    n = out[0].count
    got = []
    for i in range(n):
        reply = proto(s.handle(message("MISSION_REQUEST_INT", src=GCS, target_system=1, target_component=1, seq=i,
                                       mission_type=mission_type), t))
        got.append(MissionItem.from_mavlink(reply[0]))
    s.handle(ack_from_gcs(0, mission_type), t)
    return got


# ---------------------------------------------------------------------------- PX4


def test_px4_asks_with_mission_request_until_an_item_comes_as_mission_item_int():
    s = server(PX4)
    assert kinds(s.handle(count(3), 0.0)) == ["MISSION_REQUEST"]
    assert kinds(s.handle(item(wp(0)), 0.01)) == ["MISSION_REQUEST_INT"]


def test_px4_stores_a_new_plan_only_when_complete_and_keeps_the_old_one_on_failure():
    s = server(PX4)
    upload_all(s, [wp(i) for i in range(3)])
    old = s.store.items(MISSION)
    assert len(old) == 3
    s.handle(count(5), 1.0)
    s.handle(item(wp(0, lat=10)), 1.01)
    out = s.handle(item(wp(1, lat=10).replace(command=MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH)), 1.02)
    assert proto(out)[0].type == MAV.MAV_MISSION_UNSUPPORTED  # RTL needs frame MISSION on PX4
    assert s.store.items(MISSION) == old and s.upload is None


def test_px4_ignores_items_out_of_sequence_and_reacks_a_repeated_last_item():
    s = server(PX4)
    s.handle(count(2), 0.0)
    assert s.handle(item(wp(1)), 0.01) == []
    s.handle(item(wp(0)), 0.02)
    assert proto(s.handle(item(wp(1)), 0.03))[0].type == MAV.MAV_MISSION_ACCEPTED
    again = proto(s.handle(item(wp(1)), 0.04))
    assert again[0].get_type() == "MISSION_ACK" and again[0].type == MAV.MAV_MISSION_ACCEPTED


def test_px4_count_mid_transfer_is_an_error_but_a_repeat_at_item_0_asks_again():
    s = server(PX4)
    s.handle(count(3), 0.0)
    assert kinds(s.handle(count(3), 0.01)) == ["MISSION_REQUEST"]  # our request was lost
    s.handle(item(wp(0)), 0.02)
    out = proto(s.handle(count(3), 0.03))
    assert out[0].get_type() == "MISSION_ACK" and out[0].type == MAV.MAV_MISSION_ERROR


def test_px4_asks_again_every_250_ms_and_gives_up_after_5_s_without_an_ack():
    s = server(PX4)
    s.handle(count(3), 0.0)
    assert s.deadline == pytest.approx(0.25)
    assert kinds(s.poll(0.25)) == ["MISSION_REQUEST"]
    out = s.poll(5.01)
    assert proto(out) == [] and s.upload is None and "Operation timeout" in s.log


def test_px4_download_serves_the_expected_item_or_the_one_before_and_aborts_otherwise():
    s = server(PX4)
    upload_all(s, [wp(i) for i in range(3)])
    s.handle(message("MISSION_REQUEST_LIST", src=GCS, target_system=1, target_component=1, mission_type=0), 1.0)
    rq = lambda seq: message("MISSION_REQUEST_INT", src=GCS, target_system=1, target_component=1, seq=seq)
    assert kinds(s.handle(rq(0), 1.0)) == ["MISSION_ITEM_INT"]
    assert kinds(s.handle(rq(0), 1.0)) == ["MISSION_ITEM_INT"]  # again
    out = proto(s.handle(rq(2), 1.0))  # skipping 1
    assert out[0].get_type() == "MISSION_ACK" and out[0].type == MAV.MAV_MISSION_ERROR and s.download is None


def test_px4_rejects_what_its_parser_rejects():
    s = server(PX4)
    terrain = wp(0).replace(frame=MAV.MAV_FRAME_GLOBAL_TERRAIN_ALT)
    s.handle(count(1), 0.0)
    assert proto(s.handle(item(terrain), 0.01))[0].type == MAV.MAV_MISSION_UNSUPPORTED_FRAME
    fence2 = MissionItem(0, MAV.MAV_FRAME_GLOBAL, MAV.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, param1=2,
                         x=-35.0, y=149.0, mission_type=FENCE)
    s.handle(count(1, FENCE), 1.0)
    assert proto(s.handle(item(fence2), 1.01))[0].type == MAV.MAV_MISSION_ERROR  # "too few vertices"


def test_px4_clear_during_a_transfer_is_ignored():
    s = server(PX4)
    s.handle(count(3), 0.0)
    clear = message("MISSION_CLEAR_ALL", src=GCS, target_system=1, target_component=1, mission_type=0)
    assert proto(s.handle(clear, 0.01)) == [] and "WPM: IGN CLEAR CMD: Busy" in s.log


def test_px4_switches_request_kind_when_the_ground_station_says_unsupported():
    s = server(PX4)
    s.handle(count(2), 0.0)
    out = s.handle(ack_from_gcs(MAV.MAV_MISSION_UNSUPPORTED), 0.01)  # MAVSDK's answer to MISSION_REQUEST
    assert kinds(out) == ["MISSION_REQUEST_INT"]


def test_px4_checks_the_target_system():
    s = server(PX4)
    wrong = message("MISSION_COUNT", src=GCS, target_system=7, target_component=1, count=1, mission_type=0)
    assert s.handle(wrong, 0.0) == []


def test_capacity_gives_no_space():
    s = server(PX4, capacity=2)
    out = proto(s.handle(count(3), 0.0))
    assert out[0].type == MAV.MAV_MISSION_NO_SPACE


# ---------------------------------------------------------------------------- ArduPilot


def test_ardupilot_always_asks_with_mission_request():
    s = server(ARDUPILOT)
    assert kinds(s.handle(count(2), 0.0)) == ["MISSION_REQUEST"]
    assert kinds(s.handle(item(wp(0)), 0.01)) == ["MISSION_REQUEST"]


def test_ardupilot_cuts_its_mission_at_count_and_a_failed_upload_leaves_a_mix():
    s = server(ARDUPILOT)
    old = [wp(i, lat=-35.0) for i in range(5)]
    upload_all(s, old)
    s.handle(count(4), 1.0)
    s.handle(item(wp(0, lat=-34.0)), 1.01)
    s.handle(item(wp(1, lat=-34.0)), 1.02)
    out = proto(s.handle(item(wp(2, lat=-34.0).replace(command=MAV.MAV_CMD_NAV_RALLY_POINT)), 1.03))
    assert out[0].get_type() == "MISSION_ACK" and out[0].type != MAV.MAV_MISSION_ACCEPTED
    held = s.store.lists[MISSION]
    assert len(held) == 4  # truncated to the new count
    assert held[1].x == pytest.approx(-34.0 + 1e-4) and held[3].x == pytest.approx(-35.0 + 3e-4)  # new, then old


def test_ardupilot_fence_upload_is_swapped_in_only_when_complete():
    s = server(ARDUPILOT)
    f = [MissionItem(i, MAV.MAV_FRAME_GLOBAL, MAV.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, param1=3,
                     x=-35 + i * 1e-3, y=149.0, mission_type=FENCE) for i in range(3)]
    upload_all(s, f, mission_type=FENCE)
    s.handle(count(3, FENCE), 1.0)
    s.handle(item(f[0].replace(x=-30.0)), 1.01)
    assert s.store.lists[FENCE][0].x == pytest.approx(-35.0)


def test_ardupilot_answers_items_out_of_sequence_with_invalid_sequence_and_goes_on():
    s = server(ARDUPILOT)
    s.handle(count(2), 0.0)
    out = proto(s.handle(item(wp(1)), 0.01))
    assert out[0].get_type() == "MISSION_ACK" and out[0].type == MAV.MAV_MISSION_INVALID_SEQUENCE
    assert s.upload is not None
    s.handle(item(wp(0)), 0.02)
    assert proto(s.handle(item(wp(1)), 0.03))[0].type == MAV.MAV_MISSION_ACCEPTED


def test_ardupilot_denies_a_second_ground_station_and_restarts_for_the_same_one():
    s = server(ARDUPILOT)
    s.handle(count(3), 0.0)
    s.handle(item(wp(0)), 0.01)
    out = proto(s.handle(count(2, src=(254, 190)), 0.02))
    assert out[0].type == MAV.MAV_MISSION_DENIED
    out = s.handle(count(2), 0.03)
    assert kinds(out) == ["MISSION_REQUEST"] and proto(out)[0].seq == 0


def test_ardupilot_asks_again_after_1_s_and_cancels_after_8_s():
    s = server(ARDUPILOT)
    s.handle(count(2), 0.0)
    assert s.deadline == pytest.approx(1.0)
    assert kinds(s.poll(1.0)) == ["MISSION_REQUEST"]
    out = proto(s.poll(8.01))
    assert out[0].type == MAV.MAV_MISSION_OPERATION_CANCELLED and "Mission upload timeout" in s.log


def test_ardupilot_downloads_home_at_seq_0():
    s = server(ARDUPILOT)
    upload_all(s, [wp(0, lat=0.0)] + [wp(i) for i in range(1, 3)])
    got = download(s)
    assert len(got) == 3
    assert (got[0].x, got[0].y, got[0].z) == pytest.approx((HOME.lat, HOME.lon, HOME.alt))
    assert got[0].frame == MAV.MAV_FRAME_GLOBAL


def test_ardupilot_answers_a_request_past_its_count_with_the_count_and_an_error():
    s = server(ARDUPILOT)
    upload_all(s, [wp(0), wp(1)])
    out = s.handle(message("MISSION_REQUEST_INT", src=GCS, target_system=1, target_component=1, seq=5), 1.0)
    assert kinds(out) == ["MISSION_COUNT", "MISSION_ACK"] and proto(out)[1].type == MAV.MAV_MISSION_ERROR


def test_ardupilot_says_no_space_with_zero_capacity_just_after_boot():
    s = MissionServer(ARDUPILOT, MissionStore(ARDUPILOT, HOME), booted_at=0.0)
    out = s.handle(count(2), 0.5)
    assert proto(out)[0].type == MAV.MAV_MISSION_NO_SPACE
    assert out[-1].get_type() == "STATUSTEXT" and "Only 0 items" in out[-1].text  # after the ack
    assert kinds(s.handle(count(2), 2.5)) == ["MISSION_REQUEST"]


def test_ardupilot_rally_points_need_a_relative_frame():
    s = server(ARDUPILOT)
    r = MissionItem(0, MAV.MAV_FRAME_GLOBAL, MAV.MAV_CMD_NAV_RALLY_POINT, x=-35.0, y=149.0, z=30, mission_type=RALLY)
    s.handle(count(1, RALLY), 0.0)
    assert proto(s.handle(item(r), 0.01))[0].type == MAV.MAV_MISSION_UNSUPPORTED_FRAME


def test_faults_reject_stall_and_vanish():
    s = server(PX4, faults=TransferFaults(reject={1: MAV.MAV_MISSION_INVALID_PARAM1}))
    s.handle(count(3), 0.0)
    s.handle(item(wp(0)), 0.01)
    assert proto(s.handle(item(wp(1)), 0.02))[0].type == MAV.MAV_MISSION_INVALID_PARAM1
    s = server(PX4, faults=TransferFaults(stall_at=1))
    s.handle(count(3), 0.0)
    s.handle(item(wp(0)), 0.01)
    assert s.handle(item(wp(1)), 0.02) == [] and s.poll(1.0) == []
    s = server(PX4, faults=TransferFaults(vanish_at=2))
    s.handle(count(3), 0.0)
    s.handle(item(wp(0)), 0.01)
    s.handle(item(wp(1)), 0.02)
    s.handle(item(wp(2)), 0.03)
    assert s.vanished and s.handle(count(1), 0.04) == []


# ---------------------------------------------------------------------------- what is kept


def test_ardupilot_keeps_what_arducopter_4_6_2_returned_on_download():
    # Values as ArduCopter 4.6.2 SITL returned them for these uploads (measured).
    w = MissionItem(3, 3, MAV.MAV_CMD_NAV_WAYPOINT, param1=3.5, param2=2.5, param3=1.25, param4=45.0,
                    x=-35.3624508, y=149.165347, z=20.0)
    k = ardupilot_form(w)
    assert (k.param1, k.param2, k.param3, k.param4, k.frame, k.z) == (3.0, 0.0, 0.0, 0.0, 3, 20.0)
    speed = MissionItem(2, MAV.MAV_FRAME_MISSION, MAV.MAV_CMD_DO_CHANGE_SPEED, param1=1, param2=5, param3=-1)
    k = ardupilot_form(speed)
    assert (k.frame, k.param1, k.param2, k.param3) == (MAV.MAV_FRAME_GLOBAL, 1.0, 5.0, -1.0)
    rally = MissionItem(0, 3, MAV.MAV_CMD_NAV_RALLY_POINT, current=1, x=-35.363, y=149.165, z=23.4, mission_type=RALLY)
    k = ardupilot_form(rally)
    assert (k.z, k.current, k.autocontinue) == (23.0, 0, 0)
    nan_yaw = w.replace(param4=math.nan, param1=0)
    assert ardupilot_form(nan_yaw).param4 == 0.0
    assert ardupilot_form(w, plane=True).param2 == 2.0  # ArduPlane keeps the acceptance radius, whole metres


def test_px4_keeps_yaw_wrapped_and_drops_what_mission_item_s_does_not_hold():
    w = MissionItem(0, 3, MAV.MAV_CMD_NAV_WAYPOINT, param1=1, param2=2, param3=3, param4=-90, x=-35, y=149, z=20)
    k = px4_form(w)
    assert (k.param1, k.param2, k.param3) == (1.0, 2.0, 0.0) and k.param4 == pytest.approx(270.0)
    assert k.frame == MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    t = MissionItem(0, 3, MAV.MAV_CMD_NAV_TAKEOFF, param1=15, param4=math.nan, x=-35, y=149, z=20)
    k = px4_form(t)
    assert k.param1 == 0.0 and math.isnan(k.param4)
