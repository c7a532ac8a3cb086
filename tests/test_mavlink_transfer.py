"""The ground-station protocol machines, driven message by message with a fake clock: no sockets,
no sleeps. Each test plays the vehicle's side of one exchange."""

from __future__ import annotations

import math

import pytest

from mavplan.dialect import MAV, message
from mavplan.mavlink.results import Failure
from mavplan.mavlink.transfer import Clear, Download, RetryTimer, Timing, Upload
from mavplan.mission.model import FENCE, MISSION, MissionItem

from transfer_helpers import GCS, V, ack, all_items_sent, items, kinds, req, run_upload, text, upload

# ---------------------------------------------------------------------------- upload


def test_upload_sends_count_then_each_requested_item_and_succeeds_on_accepted_ack():
    u = upload(3)
    out = u.start(0.0)
    assert kinds(out) == ["MISSION_COUNT"] and out[0].count == 3 and out[0].target_system == 1
    end = run_upload(u)
    assert u.done and u.result.ok and u.result.items == 3 and u.result.retries == 0
    assert u.result.elapsed_s == pytest.approx(end)


def test_items_go_out_as_mission_item_int_with_the_items_values():
    u = upload(2)
    u.start(0.0)
    out = u.handle(req(1 - 1), 0.01)[0]
    it = items(2)[0]
    assert (out.x, out.y, out.z, out.command, out.frame) == (it.x_int, it.y_int, it.z, it.command, it.frame)


def test_deprecated_mission_request_is_answered_with_mission_item_int():
    u = upload(2)
    u.start(0.0)
    assert kinds(u.handle(req(0, float_request=True), 0.01)) == ["MISSION_ITEM_INT"]


def test_a_request_for_an_item_already_sent_is_answered_again_and_counted():
    u = upload(3)
    u.start(0.0)
    u.handle(req(0), 0.01)
    u.handle(req(1), 0.02)
    again = u.handle(req(1), 0.03)
    assert kinds(again) == ["MISSION_ITEM_INT"] and again[0].seq == 1
    u.handle(req(2), 0.04)
    u.handle(ack(), 0.05)
    assert u.result.ok and u.result.retries == 1


def test_requests_that_skip_ahead_or_go_past_the_count_are_ignored():
    u = upload(3)
    u.start(0.0)
    assert u.handle(req(2), 0.01) == []  # skipping ahead: not ours to answer
    assert u.handle(req(7), 0.01) == []
    assert kinds(u.handle(req(0), 0.02)) == ["MISSION_ITEM_INT"]


def test_invalid_sequence_ack_does_not_end_the_upload():
    u = upload(2)
    u.start(0.0)
    u.handle(req(0), 0.01)
    assert u.handle(ack(MAV.MAV_MISSION_INVALID_SEQUENCE), 0.02) == []  # ArduPilot on a stale duplicate
    assert not u.done
    u.handle(req(1), 0.03)
    u.handle(ack(), 0.04)
    assert u.result.ok


def test_an_accepted_ack_before_the_last_item_is_not_success():
    u = upload(3)
    u.start(0.0)
    u.handle(req(0), 0.01)
    u.handle(ack(), 0.02)  # stale: from an earlier transfer
    assert not u.done
    u.handle(req(1), 0.03)
    u.handle(req(2), 0.04)
    u.handle(ack(), 0.05)
    assert u.result.ok


def test_an_error_ack_is_a_refusal_that_names_the_result_and_the_item():
    u = upload(5)
    u.start(0.0)
    for s in range(3):
        u.handle(req(s), 0.01 * (s + 1))
    u.handle(ack(MAV.MAV_MISSION_INVALID_PARAM5_X), 0.05)
    r = u.result
    assert not r.ok and r.failure is Failure.REFUSED and r.exit_code == 5
    assert r.result_code == MAV.MAV_MISSION_INVALID_PARAM5_X and r.at_item == 2
    assert "item 2 of 5" in r.error and "MAV_MISSION_INVALID_PARAM5_X" in r.error and "latitude" in r.error


def test_no_request_after_count_resends_count_then_gives_up_with_a_timeout():
    timing = Timing(timeout_s=1.0, retries=2, first_retry_s=0.25)
    u = upload(3, timing)
    u.start(0.0)
    sent = []
    t = 0.0
    while not u.done and t < 10:
        t = u.deadline
        sent += u.poll(t)
    assert u.done and u.result.failure is Failure.TIMEOUT and u.result.exit_code == 4
    assert set(kinds(sent)) == {"MISSION_COUNT"}
    # gives up after 1 + retries waits of timeout_s
    assert t == pytest.approx(3.0)
    assert "no answer to MISSION_COUNT" in u.result.error and "2 retries" in u.result.error


def test_silence_mid_upload_is_a_timeout_at_the_next_item():
    timing = Timing(timeout_s=0.5, retries=1)
    u = upload(4, timing)
    u.start(0.0)
    u.handle(req(0), 0.01)
    u.handle(req(1), 0.02)
    while not u.done:
        u.poll(u.deadline)
    assert u.result.failure is Failure.TIMEOUT and u.result.at_item == 1
    assert "timeout at mission item 1 of 4" in u.result.error and "items 0 to 1" in u.result.error


def test_the_last_item_is_resent_while_waiting_for_the_ack():
    u = upload(2)
    u.start(0.0)
    u.handle(req(0), 0.01)
    u.handle(req(1), 0.02)
    out = u.poll(u.deadline)
    assert kinds(out) == ["MISSION_ITEM_INT"] and out[0].seq == 1
    u.handle(ack(), u.deadline)  # PX4 re-acks a repeated last item
    assert u.result.ok and u.result.retries == 1


def test_no_space_from_a_vehicle_that_just_booted_is_retried():
    u = upload(2, seen_at=0.0)
    u.start(0.1)
    assert u.handle(ack(MAV.MAV_MISSION_NO_SPACE), 0.11) == []
    assert not u.done
    out = u.poll(u.deadline)
    assert kinds(out) == ["MISSION_COUNT"]
    run_upload(u, u.deadline)
    assert u.result.ok


def test_no_space_from_a_vehicle_heard_long_ago_is_final():
    u = upload(2, seen_at=-60.0)
    u.start(0.0)
    u.handle(ack(MAV.MAV_MISSION_NO_SPACE), 0.01)
    assert u.result.failure is Failure.REFUSED and u.result.result_code == MAV.MAV_MISSION_NO_SPACE
    assert u.result.at_item is None and "at MISSION_COUNT" in u.result.error


def test_no_space_with_the_vehicles_capacity_is_final_even_just_after_boot():
    u = upload(700, seen_at=0.0)
    u.start(0.1)
    u.handle(ack(MAV.MAV_MISSION_NO_SPACE), 0.11)
    u.handle(text("Only 650 items are supported"), 0.12)  # ArduPilot sends it after the ack
    assert u.result.failure is Failure.REFUSED and "at most 650" in u.result.error and "has 700" in u.result.error


def test_zero_capacity_text_means_not_ready_yet():
    u = upload(2, seen_at=-60.0)  # heard long ago, but it says it stores 0 items: still booting
    u.start(0.0)
    u.handle(text("Only 0 items are supported"), 0.01)
    u.handle(ack(MAV.MAV_MISSION_NO_SPACE), 0.02)
    assert not u.done


def test_error_at_count_is_retried_as_busy():
    u = upload(2)
    u.start(0.0)
    u.handle(ack(MAV.MAV_MISSION_ERROR), 0.01)  # PX4: another transfer still open
    assert not u.done
    assert kinds(u.poll(u.deadline)) == ["MISSION_COUNT"]
    run_upload(u, u.deadline)
    assert u.result.ok


def test_error_at_count_fails_once_the_retries_are_used():
    u = upload(2, Timing(retries=2))
    u.start(0.0)
    t = 0.0
    while not u.done:
        t = max(t, u.deadline) + 0.001
        for m in u.poll(t):
            if m.get_type() == "MISSION_COUNT":
                u.handle(ack(MAV.MAV_MISSION_ERROR), t)
        if not u.done and u.deadline == math.inf:
            break
        u.handle(ack(MAV.MAV_MISSION_ERROR), t)
    assert u.result.failure is Failure.REFUSED and u.result.result_code == MAV.MAV_MISSION_ERROR


def test_messages_from_others_or_for_other_lists_or_other_ground_stations_are_ignored():
    u = upload(2)
    u.start(0.0)
    assert u.handle(req(0, src=(2, 1)), 0.01) == []  # another vehicle
    assert u.handle(req(0, src=(1, 154)), 0.01) == []  # a gimbal of this one
    assert u.handle(req(0, mission_type=FENCE), 0.01) == []
    other_gcs = message("MISSION_REQUEST_INT", src=V, target_system=42, target_component=190, seq=0, mission_type=0)
    assert u.handle(other_gcs, 0.01) == []
    assert u.handle(ack(MAV.MAV_MISSION_ERROR, mission_type=FENCE), 0.01) == [] and not u.done
    assert kinds(u.handle(req(0), 0.02)) == ["MISSION_ITEM_INT"]


def test_a_vehicle_that_keeps_asking_for_item_0_with_mission_request_gets_float_items():
    u = upload(2)
    u.start(0.0)
    for _ in range(4):  # the first, then three more after _INT answers
        out = u.handle(req(0, float_request=True), 0.01)
    assert kinds(out) == ["MISSION_ITEM"] and out[0].x == pytest.approx(items(1)[0].x)
    out = u.handle(req(1, float_request=True), 0.02)
    assert kinds(out) == ["MISSION_ITEM"]
    u.handle(ack(), 0.03)
    assert u.result.ok and any("float32" in n for n in u.result.notes)


def test_upload_refuses_empty_misnumbered_or_mixed_lists():
    with pytest.raises(ValueError, match="clear"):
        Upload([], MISSION, V)
    with pytest.raises(ValueError, match="numbered"):
        Upload([items(2)[1]], MISSION, V)
    with pytest.raises(ValueError, match="mission type"):
        Upload(items(2), FENCE, V)


def test_early_resends_follow_the_measured_round_trip_but_retries_count_whole_waits():
    timing = Timing(timeout_s=1.0, retries=5, first_retry_s=0.25, min_retry_s=0.02)
    u = upload(3, timing)
    u.start(0.0)
    u.handle(req(0), 0.001)  # 1 ms round trip
    u.handle(req(1), 0.002)
    first = u.deadline - 0.002
    assert first == pytest.approx(0.02)  # 4 round trips (4 ms), raised to min_retry_s
    t1 = u.deadline
    assert kinds(u.poll(t1)) == ["MISSION_ITEM_INT"]
    assert u.deadline - t1 == pytest.approx(2 * first)  # doubling
    assert u._retries_used == 0  # early re-sends are not retries


def test_a_reply_to_a_resent_message_is_not_used_as_a_round_trip_sample():
    timer = RetryTimer(Timing())
    u = upload(3)
    u.timer = timer
    u.start(0.0)
    u.handle(req(0), 0.010)
    u.poll(u.deadline)  # re-send item 0
    before = timer.srtt
    u.handle(req(1), 0.9)
    assert timer.srtt == before


# ---------------------------------------------------------------------------- download


def item_msg(it: MissionItem, src=V):
    m = it.to_mavlink(GCS, 190, MAV)
    m._header = MAV.MAVLink_header(m.id, srcSystem=src[0], srcComponent=src[1])
    return m


def count(n: int, mission_type: int = MISSION):
    return message("MISSION_COUNT", src=V, target_system=GCS, target_component=190, count=n,
                   mission_type=mission_type)


def test_download_requests_each_item_and_acknowledges_twice_at_the_end():
    d = Download(MISSION, V)
    out = d.start(0.0)
    assert kinds(out) == ["MISSION_REQUEST_LIST"]
    want = items(3)
    out = d.handle(count(3), 0.01)
    assert kinds(out) == ["MISSION_REQUEST_INT"] and out[0].seq == 0
    for i, it in enumerate(want):
        out = d.handle(item_msg(it), 0.02 + i * 0.01)
    assert kinds(out) == ["MISSION_ACK", "MISSION_ACK"] and out[0].type == MAV.MAV_MISSION_ACCEPTED
    assert d.result.ok and [r.close_to(w) for r, w in zip(d.result.received, want)] == [True] * 3


def test_download_of_an_empty_list():
    d = Download(FENCE, V)
    d.start(0.0)
    out = d.handle(count(0, FENCE), 0.01)
    assert kinds(out) == ["MISSION_ACK"] and d.result.ok and d.result.received == []


def test_download_asks_again_for_a_lost_item_and_ignores_duplicates_and_old_items():
    d = Download(MISSION, V)
    d.start(0.0)
    d.handle(count(3), 0.01)
    want = items(3)
    d.handle(item_msg(want[0]), 0.02)
    assert d.handle(item_msg(want[0]), 0.021) == []  # duplicate
    assert d.handle(item_msg(want[2]), 0.022) == []  # out of order
    assert d.handle(count(3), 0.023) == []  # a duplicate count
    out = d.poll(d.deadline)
    assert kinds(out) == ["MISSION_REQUEST_INT"] and out[0].seq == 1
    d.handle(item_msg(want[1]), 0.3)
    d.handle(item_msg(want[2]), 0.31)
    assert d.result.ok and d.result.retries == 1 and len(d.result.received) == 3


def test_download_refused_by_the_vehicle():
    d = Download(MISSION, V)
    d.start(0.0)
    d.handle(count(3), 0.01)
    d.handle(ack(MAV.MAV_MISSION_DENIED), 0.02)
    assert d.result.failure is Failure.REFUSED and "item 0 of 3" in d.result.error


def test_download_starts_again_after_a_generic_error_in_the_middle():
    # PX4 drops the transfer with ERROR when a delayed duplicate request arrives out of order.
    d = Download(MISSION, V)
    d.start(0.0)
    want = items(3)
    d.handle(count(3), 0.01)
    d.handle(item_msg(want[0]), 0.02)
    out = d.handle(ack(MAV.MAV_MISSION_ERROR), 0.03)
    assert kinds(out) == ["MISSION_REQUEST_LIST"] and not d.done
    out = d.handle(count(3), 0.04)
    assert kinds(out) == ["MISSION_REQUEST_INT"] and out[0].seq == 0
    for i, it in enumerate(want):
        d.handle(item_msg(it), 0.05 + i * 0.01)
    assert d.result.ok and len(d.result.received) == 3 and d.restarts == 1


def test_download_gives_up_after_as_many_errors_as_retries():
    d = Download(MISSION, V, Timing(retries=2))
    d.start(0.0)
    t = 0.0
    for _ in range(3):
        t += 0.01
        d.handle(count(3), t)
        d.handle(ack(MAV.MAV_MISSION_ERROR), t + 0.005)
    assert d.result.failure is Failure.REFUSED and d.restarts == 2


def test_download_without_an_answer_times_out():
    d = Download(MISSION, V, Timing(timeout_s=0.5, retries=1))
    d.start(0.0)
    sent = []
    while not d.done:
        sent += d.poll(d.deadline)
    assert set(kinds(sent)) == {"MISSION_REQUEST_LIST"}
    assert d.result.failure is Failure.TIMEOUT and "MISSION_REQUEST_LIST" in d.result.error


def test_download_takes_float_items_and_says_so():
    d = Download(MISSION, V)
    d.start(0.0)
    d.handle(count(1), 0.01)
    it = items(1)[0]
    m = message("MISSION_ITEM", src=V, target_system=GCS, target_component=190, seq=0, frame=it.frame,
                command=it.command, x=it.x, y=it.y, z=it.z, mission_type=0)
    d.handle(m, 0.02)
    assert d.result.ok and "float" in d.result.notes[0]
    assert d.result.received[0].x == pytest.approx(it.x, abs=1e-5)


# ---------------------------------------------------------------------------- clear


def test_clear_succeeds_on_accepted_and_reports_a_refusal():
    c = Clear(MISSION, V)
    assert kinds(c.start(0.0)) == ["MISSION_CLEAR_ALL"]
    c.handle(ack(), 0.01)
    assert c.result.ok
    c = Clear(MISSION, V)
    c.start(0.0)
    c.handle(ack(MAV.MAV_MISSION_ERROR), 0.01)
    assert c.result.failure is Failure.REFUSED and "clear its mission" in c.result.error


def test_clear_without_an_answer_retries_then_times_out():
    c = Clear(FENCE, V, Timing(timeout_s=0.3, retries=2))
    c.start(0.0)
    sent = []
    while not c.done:
        sent += c.poll(c.deadline)
    assert set(kinds(sent)) == {"MISSION_CLEAR_ALL"} and len(sent) >= 2
    assert c.result.failure is Failure.TIMEOUT and "fence" in c.result.error


def test_timing_rejects_nonsense():
    with pytest.raises(ValueError):
        Timing(timeout_s=0)
    with pytest.raises(ValueError):
        Timing(retries=-1)


def test_ardupilots_generic_error_after_the_last_item_is_left_to_a_download():
    """ArduPilot answers a repeated last item with ERROR after it accepted the list: with the
    ACCEPTED lost, that ERROR alone cannot tell refusal from success."""
    u = upload(3, reacks_last_item=False)
    t = all_items_sent(u)
    u.handle(ack(MAV.MAV_MISSION_ERROR), t + 0.001)
    assert u.done and not u.result.ok and u.result.failure is Failure.REFUSED
    assert u.result.unacknowledged and "repeated last item" in u.result.error


@pytest.mark.parametrize("reacks, code, at", [(True, MAV.MAV_MISSION_ERROR, 2), (False, MAV.MAV_MISSION_ERROR, 1),
                                              (False, MAV.MAV_MISSION_INVALID_PARAM1, 2)])
def test_other_refusals_stay_refusals(reacks, code, at):
    u = upload(3, reacks_last_item=reacks)
    u.start(0.0)
    for seq in range(at + 1):
        u.handle(req(seq), 0.001 * (seq + 1))
    u.handle(ack(code), 0.01)
    assert u.done and u.result.failure is Failure.REFUSED and not u.result.unacknowledged


def test_ardupilot_s_last_item_is_asked_again_for_as_long_as_the_retries_last():
    """A 301-item upload through a 10 % lossy radio once stopped 1.5 s after the last item with
    "no MISSION_ACK", the item lost twice on the way and ArduPilot left with 300 items: ArduPilot
    asks for a lost item again only after 1 s and keeps its upload open for 8 s. Now the last
    item goes again at each re-send, and a whole wait is a retry, not the end."""
    timing = Timing(timeout_s=1.5, retries=5)
    u = upload(301, timing=timing, reacks_last_item=False)
    t = all_items_sent(u)
    sent_again = 0
    while t < 6.0:  # the last item and the vehicle's requests for it keep getting lost
        t = u.deadline
        out = u.poll(t)
        assert not u.done
        sent_again += len(out)
        assert all(m.get_type() == "MISSION_ITEM_INT" and m.seq == 300 for m in out)
    assert sent_again >= 4 * 5  # every 250 ms
    u.handle(ack(), t + 0.1)  # one copy got through
    assert u.result.ok and u.result.items == 301


def test_ardupilot_s_last_item_unanswered_for_every_retry_is_left_to_a_download():
    timing = Timing(timeout_s=1.0, retries=3)
    u = upload(3, timing=timing, reacks_last_item=False)
    t = all_items_sent(u)
    while not u.done:
        t = u.deadline
        u.poll(t)
    assert t == pytest.approx(4.0 + 0.003, abs=1e-6)
    assert u.result.failure is Failure.TIMEOUT and u.result.unacknowledged
    assert "asked for all 3 mission items but no MISSION_ACK came within 4 s" in u.result.error


def test_px4_s_lost_final_ack_still_ends_the_wait_after_one_timeout():
    u = upload(3, timing=Timing(timeout_s=1.0, retries=3))
    t = all_items_sent(u)
    while not u.done:
        t = u.deadline
        u.poll(t)
    assert t == pytest.approx(1.003) and u.result.unacknowledged


def test_a_download_denied_while_an_upload_is_open_asks_again():
    """ArduPilot refuses a download with DENIED while its upload is open (ours, whose end was lost)."""
    d = Download(MISSION, V, Timing(timeout_s=1.0, retries=2))
    d.own_system = GCS
    d.start(0.0)
    assert d.handle(ack(MAV.MAV_MISSION_DENIED), 0.01) == [] and not d.done
    out = d.poll(d.deadline)
    assert kinds(out) == ["MISSION_REQUEST_LIST"] and d.deadline == pytest.approx(1.01 + 0.25)
    d.handle(ack(MAV.MAV_MISSION_DENIED), 1.1)
    d.handle(ack(MAV.MAV_MISSION_DENIED), 2.2)
    assert d.done and d.result.failure is Failure.REFUSED and "DENIED" in d.result.error
