"""Upload, download, verify and clear over real UDP sockets, against the simulated vehicle in both
flavours: round trips, the vehicle's refusals and failures, a lossy link, and signing."""

from __future__ import annotations

import dataclasses
import time

import pytest

from mavplan.mavlink import operations as ops
from mavplan.dialect import MAV
from mavplan.mavlink.results import Failure
from mavplan.mavlink.server import TransferFaults
from mavplan.mavlink.signing import Signing
from mavplan.mavlink.sim import LinkFaults, SimConfig
from mavplan.mavlink.transfer import Timing
from mavplan.mavlink.verify import compare
from mavplan.mission.model import FENCE, MISSION, RALLY

from mavlink_helpers import big_mission, check_plan_round_trip, paper_mission, running_sim, vehicle_link

FLAVOURS = ("ardupilot", "px4")
QUICK = Timing(timeout_s=0.3, retries=2)


@pytest.mark.parametrize("autopilot", FLAVOURS)
def test_upload_verify_download_round_trip_through_a_plan_file(autopilot, tmp_path):
    assert paper_mission(autopilot).fence and len(paper_mission(autopilot).rally) == 2
    with running_sim(autopilot=autopilot) as (sim, url), vehicle_link(url) as link:
        assert link.vehicle.flavour == autopilot
        # the file read back holds what the vehicle keeps of every uploaded item
        mission = check_plan_round_trip(link, autopilot, tmp_path)
    # and the simulated vehicle stored exactly those
    for mtype in (MISSION, FENCE, RALLY):
        assert compare(mission.items(mtype), sim.store.items(mtype), autopilot, mission_type=mtype) is None


@pytest.mark.parametrize("autopilot", FLAVOURS)
def test_clear_empties_every_list(autopilot):
    with running_sim(autopilot=autopilot) as (sim, url), vehicle_link(url) as link:
        assert all(r.ok for r in ops.upload(link, paper_mission(autopilot)))
        assert all(r.ok for r in ops.clear(link))
        assert sim.store.lists[FENCE] == [] and sim.store.lists[RALLY] == [] and sim.store.lists[MISSION] == []
        held, _ = ops.download(link)
    assert held.planned_items() == [] and held.fence == [] and held.rally == []


def test_an_empty_list_is_cleared_not_sent_as_count_zero():
    with running_sim(autopilot="px4") as (sim, url), vehicle_link(url) as link:
        ops.upload(link, paper_mission("px4"))
        no_rally = dataclasses.replace(paper_mission("px4"), rally=[])
        results = ops.upload(link, no_rally)
    assert results[2].ok and results[2].items == 0 and sim.store.lists[RALLY] == []
    assert "cleared" in results[2].notes[-1]


def test_px4_refusal_at_item_k_keeps_the_old_mission():
    first = paper_mission("px4", 0)
    second = paper_mission("px4", 1)
    cfg = SimConfig(autopilot="px4", transfer=TransferFaults(reject={3: MAV.MAV_MISSION_INVALID_PARAM5_X}))
    with running_sim(cfg) as (sim, url), vehicle_link(url) as link:
        cfg.transfer.reject = {}
        assert ops.upload(link, first, [MISSION])[0].ok
        before = sim.store.items(MISSION)
        cfg.transfer.reject = {3: MAV.MAV_MISSION_INVALID_PARAM5_X}
        r = ops.upload(link, second, [MISSION])[0]
    assert not r.ok and r.failure is Failure.REFUSED and r.exit_code == 5 and r.at_item == 3
    assert "MAV_MISSION_INVALID_PARAM5_X" in r.error and "keeps its previous mission" in r.error
    assert sim.store.items(MISSION) == before


def test_ardupilot_refusal_leaves_a_partial_mission_that_on_fail_clear_removes():
    first = big_mission("ardupilot", 30)
    second = paper_mission("ardupilot", 1)
    assert len(second.mission) < len(first.mission)
    cfg = SimConfig(autopilot="ardupilot", boot_not_ready_s=0)
    with running_sim(cfg) as (sim, url), vehicle_link(url) as link:
        assert ops.upload(link, first, [MISSION])[0].ok
        cfg.transfer.reject = {4: MAV.MAV_MISSION_INVALID_PARAM7}
        r = ops.upload(link, second, [MISSION], method="mission")[0]  # how the mission protocol leaves it
        assert not r.ok and "partial mission" in r.error and "--on-fail clear" in r.error
        held = sim.store.lists[MISSION]
        assert len(held) == len(second.mission)  # cut to the new length ...
        assert held[2].x == pytest.approx(second.mission[2].x)  # ... new items at the front ...
        assert held[5].x == pytest.approx(first.mission[5].x)  # ... old ones behind
        r = ops.upload(link, second, [MISSION], on_fail="clear")[0]
    assert not r.ok and "was cleared (--on-fail clear)" in r.error and sim.store.lists[MISSION] == []


def test_no_space_names_the_vehicles_capacity():
    with running_sim(SimConfig(autopilot="ardupilot", capacity=20, boot_not_ready_s=0)) as (sim, url), \
            vehicle_link(url) as link:
        r = ops.upload(link, big_mission("ardupilot", 30), [MISSION], method="mission")[0]
        assert r.failure is Failure.REFUSED and r.result_code == MAV.MAV_MISSION_NO_SPACE
        assert "at most 20" in r.error and "keeps its previous mission" in r.error
        # By FTP ArduPilot loads the file up to its capacity; the mission protocol then says why
        r = ops.upload(link, big_mission("ardupilot", 30), [MISSION], method="auto")[0]
    assert r.failure is Failure.REFUSED and r.result_code == MAV.MAV_MISSION_NO_SPACE and "at most 20" in r.error
    assert "holds a partial mission: the 20 items it loaded of the mission file" in r.error
    assert "sent with the mission protocol: the vehicle did not load" in r.notes[0]


def test_a_vehicle_that_stalls_gives_a_timeout_at_that_item():
    cfg = SimConfig(autopilot="px4", transfer=TransferFaults(stall_at=5))
    with running_sim(cfg) as (sim, url), vehicle_link(url) as link:
        r = ops.upload(link, big_mission("px4", 10), [MISSION], timing=QUICK)[0]
    assert r.failure is Failure.TIMEOUT and r.exit_code == 4 and "timeout at mission item 5 of 10" in r.error


def test_a_vehicle_that_vanishes_is_a_lost_link():
    cfg = SimConfig(autopilot="ardupilot", boot_not_ready_s=0, speedup=10, transfer=TransferFaults(vanish_at=4))
    with running_sim(cfg) as (sim, url), vehicle_link(url) as link:
        end = time.monotonic() + 0.5
        while time.monotonic() < end:  # hear a few heartbeats: 10 a second at speedup 10
            link.receive(0.1)
        assert link.vehicle.heartbeat_interval < 0.5
        r = ops.upload(link, big_mission("ardupilot", 10), [MISSION], timing=Timing(timeout_s=0.5, retries=2))[0]
    assert r.failure is Failure.LINK_LOST and r.exit_code == 4 and "link is lost" in r.error


def test_a_verify_mismatch_names_the_item_and_both_values():
    cfg = SimConfig(autopilot="px4", transfer=TransferFaults(corrupt_at=2))
    with running_sim(cfg) as (sim, url), vehicle_link(url) as link:
        r = ops.upload(link, paper_mission("px4"), [MISSION])[0]
    assert r.failure is Failure.MISMATCH and r.exit_code == 6
    assert "verify mismatch at mission item 2" in r.error and "latitude sent" in r.error


@pytest.mark.parametrize("autopilot", FLAVOURS)
def test_under_loss_every_upload_is_verified_or_fails_clearly_never_falsely(autopilot):
    """20 % loss each way plus duplicates and reordering; the full 50-try bar is benchmarks/bench_mavlink.py."""
    mission = big_mission(autopilot, 100)
    outcomes = []
    for seed in range(2):
        cfg = SimConfig(autopilot=autopilot, boot_not_ready_s=0, speedup=20, seed=seed,
                        link=LinkFaults(drop=0.2, duplicate=0.05, reorder=0.05))
        with running_sim(cfg) as (sim, url), vehicle_link(url) as link:
            r = ops.upload(link, mission, [MISSION])[0]
            if r.ok:  # never a false success: the vehicle holds exactly this mission
                assert compare(mission.mission, sim.store.items(MISSION), autopilot) is None
            else:
                assert r.error and r.failure is not None
            outcomes.append(r.ok)
            held, downs = ops.download(link, [MISSION])
            if downs[0].ok:
                assert compare(mission.mission, held.mission, autopilot) is None
    assert all(outcomes), "the bar is 100 % verified success at this loss rate"


KEY = bytes(range(32))


def test_signed_vehicle_refuses_unsigned_and_wrongly_signed_uploads_and_keeps_its_mission():
    cfg = SimConfig(autopilot="px4", signing_key=KEY)
    mission = paper_mission("px4")
    with running_sim(cfg) as (sim, url):
        with vehicle_link(url) as link:  # no key: its heartbeats arrive, our messages are dropped
            assert link.vehicle.signs
            r = ops.upload(link, mission, [MISSION], timing=QUICK)[0]
            assert r.failure is Failure.TIMEOUT and "give --signing-key" in r.error
        assert sim.store.lists[MISSION] == []
        from mavplan.mavlink.results import MavlinkError

        with pytest.raises(MavlinkError, match="does not match the key"):
            with vehicle_link(url, wait=1.5, signing=Signing(bytes(32 * [7]))):
                pass
        assert sim.store.lists[MISSION] == []
        with vehicle_link(url, signing=Signing(KEY)) as link:
            r = ops.upload(link, mission, [MISSION])[0]
        assert r.ok and len(sim.store.lists[MISSION]) == len(mission.mission)


def test_unsigned_vehicle_is_refused_with_a_key_unless_allowed():
    from mavplan.mavlink.results import MavlinkError

    with running_sim(autopilot="px4") as (sim, url):
        with pytest.raises(MavlinkError, match="unsigned messages were refused"):
            with vehicle_link(url, wait=1.5, signing=Signing(KEY)):
                pass
        with vehicle_link(url, signing=Signing(KEY, allow_unsigned=True)) as link:
            assert link.vehicle is not None


def test_the_link_reads_without_sleeping_only_while_a_transfer_runs(monkeypatch):
    import mavplan.mavlink.link as link_module

    monkeypatch.setattr(link_module, "SPIN_S", 0.002)
    with running_sim(autopilot="px4") as (sim, url), vehicle_link(url) as link:
        spins = []
        real_spin = link._spin
        link._spin = lambda until: spins.append(until) or real_spin(until)
        link.receive(0.05)
        assert spins == []  # idle: the link sleeps in select
        assert all(r.ok for r in ops.upload(link, big_mission("px4", 50)))
        assert len(spins) >= 50  # every reply of the transfer was awaited awake
        assert link.spin_s == 0.0
        before = len(spins)
        link.receive(0.05)
        assert len(spins) == before


def test_an_error_for_a_duplicated_last_item_is_settled_by_the_verifying_download():
    """A link that duplicates the last item, and loses the ACCEPTED: ArduPilot's ERROR for the
    duplicate is all that comes back, and the verifying download shows the mission is whole."""
    mission = big_mission("ardupilot", 5)
    last = len(mission.mission) - 1
    with running_sim(autopilot="ardupilot") as (sim, url), vehicle_link(url) as link:
        real_send, real_receive = link.send_all, link.receive
        dropped = []

        def send_all(msgs):
            msgs = list(msgs)
            real_send(msgs)
            if any(m.get_type() == "MISSION_ITEM_INT" and m.mission_type == MISSION and m.seq == last for m in msgs):
                time.sleep(0.05)  # the ACCEPTED comes back before the duplicate's ERROR
                real_send(msgs)

        def receive(timeout):
            out = []
            for m in real_receive(timeout):
                if m.get_type() == "MISSION_ACK" and m.mission_type == MISSION and m.type == 0 and not dropped:
                    dropped.append(m)
                    continue
                out.append(m)
            return out

        link.send_all, link.receive = send_all, receive
        results = ops.upload(link, mission, method="mission")  # the mission protocol's own last ACK
    assert dropped, "the ACCEPTED was never seen"
    r = results[0]
    assert r.ok and any("generic ERROR in its place" in n for n in r.notes), (r.error, r.notes)
    assert compare(mission.items(MISSION), sim.store.items(MISSION), "ardupilot", mission_type=MISSION) is None


@pytest.mark.parametrize("autopilot", FLAVOURS)
def test_a_second_ground_station_sees_the_heartbeats_but_not_the_first_ones_transfer(autopilot):
    """As MAVLink routing sends a message addressed to a system only where that system was heard:
    two ground stations on one port, the second (another system id) sees no part of the first's
    upload, and its own download is answered to it alone."""
    with running_sim(SimConfig(autopilot=autopilot, boot_not_ready_s=0)) as (sim, url), \
            vehicle_link(url) as first, vehicle_link(url, source_system=254) as second:
        heard = []
        second.observers.append(lambda m, now: heard.append(m))
        r = ops.upload(first, big_mission(autopilot, 40), [MISSION])[0]
        assert r.ok, r.error
        end = time.monotonic() + 1.5  # a heartbeat period of the vehicle's and then some
        while time.monotonic() < end:
            second.receive(0.1)
        kinds = {m.get_type() for m in heard}
        assert "HEARTBEAT" in kinds
        assert not kinds & {"MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"}, kinds
        heard.clear()
        held, downs = ops.download(second, [MISSION])
        assert downs[0].ok and len(held.mission) == len(sim.store.items(MISSION))
        assert all(getattr(m, "target_system", 254) == 254 for m in heard if m.get_type().startswith("MISSION"))
