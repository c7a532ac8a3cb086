"""The telemetry radio model (serialiser, latency, frame loss), driven by a fake clock; the relay
and the simulated vehicle with it, end to end."""

from __future__ import annotations

import random

import pytest

from mavplan.mavlink import operations as ops
from mavplan.mavlink.radio import Chain, RadioChannel, RadioLink, mission_floor_s
from mavplan.mavlink.radio_relay import RadioRelay, split_frames
from mavplan.mavlink.sim import SimConfig
from mavplan.mavlink.sim.faults import FaultyChannel, LinkFaults
from mavplan.mission.model import MISSION, Mission

from mavlink_helpers import FAST_BOOT, free_udp_port, running_sim, vehicle_link, wps

SIK = RadioLink(latency_ms=65, baud=57600)


def test_frames_queue_behind_each_other_then_take_the_latency():
    ch = RadioChannel(SIK, random.Random(0))
    for i in range(3):
        ch.push(bytes(576), 0.0)  # 576 bytes = 0.1 s at 57600 baud, 10 bits a byte
    assert ch.backlog(0.0) == 3 * 576
    assert ch.due(0.1649) == []
    assert len(ch.due(0.1651)) == 1  # 0.1 s on the wire + 0.065 s
    assert ch.next_due == pytest.approx(0.265)
    assert len(ch.due(0.3651)) == 2
    assert ch.next_due == float("inf")
    ch.push(b"x" * 57, 10.0)  # an idle serialiser starts at once
    assert ch.next_due == pytest.approx(10.0 + 0.0099 + 0.065)


def test_arrival_keeps_the_sending_order():
    ch = RadioChannel(RadioLink(latency_ms=10, baud=9600), random.Random(0))
    items = [bytes([i]) * (10 + 7 * i) for i in range(20)]
    for k, it in enumerate(items):
        ch.push(it, 0.001 * k)
    assert ch.due(100.0) == items


def test_loss_is_whole_frames_reproducible_from_the_seed_and_still_takes_wire_time():
    link = RadioLink(latency_ms=0, baud=57600, loss=0.1)

    def run(seed):
        ch = RadioChannel(link, random.Random(seed))
        for i in range(2000):
            ch.push(i.to_bytes(4, "little") + bytes(40), 0.0)
        return [int.from_bytes(f[:4], "little") for f in ch.due(1e9)], ch

    got, ch = run(3)
    assert got == run(3)[0] and got != run(4)[0]
    assert ch.lost == 2000 - len(got) and 140 < ch.lost < 260
    assert got == sorted(got)
    # the last frame leaves after all 2000 frames' bytes, lost ones included
    assert ch.stats()["bytes"] == 2000 * 44


def test_a_full_buffer_drops_what_does_not_fit():
    ch = RadioChannel(RadioLink(baud=57600, buffer_bytes=1000), random.Random(0))
    for _ in range(5):
        ch.push(bytes(300), 0.0)
    assert ch.overflowed == 2 and ch.frames == 3
    ch.push(bytes(300), 0.3 * 3000 / 5760)  # the serialiser has sent them by then
    assert ch.overflowed == 2 and ch.frames == 4


def test_faults_then_radio():
    faults = FaultyChannel(LinkFaults(delay_ms=100), random.Random(0))
    chain = Chain(faults, RadioChannel(RadioLink(latency_ms=50), random.Random(0)))
    chain.push(b"a", 0.0)
    assert chain.next_due == pytest.approx(0.1)
    assert chain.due(0.1) == []  # through the faults, into the radio
    assert chain.next_due == pytest.approx(0.15)
    assert chain.due(0.1501) == [b"a"]


def test_the_mission_protocol_floor_is_the_issue_s_figures():
    assert mission_floor_s(100, SIK) == pytest.approx(14.3, abs=0.05)
    assert mission_floor_s(300, SIK) == pytest.approx(42.5, abs=0.05)
    assert mission_floor_s(500, SIK) == pytest.approx(70.8, abs=0.05)


def test_a_stream_is_cut_into_frames_and_other_bytes():
    from mavplan.dialect import MAV, message

    mav = MAV.MAVLink(None, 1, 1)
    a = message("MISSION_COUNT", count=3).pack(mav)
    b = message("HEARTBEAT").pack(mav)
    buf = bytearray(b"Init ArduCopter\n" + a + b[:5])
    assert split_frames(buf) == [b"Init ArduCopter\n", a]
    assert bytes(buf) == b[:5]
    buf += b[5:]
    assert split_frames(buf) == [b] and not buf


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_uploads_verify_over_the_simulated_radio_with_loss(autopilot):
    radio = RadioLink(latency_ms=20, baud=115200, loss=0.1)
    items = wps(30)
    with running_sim(SimConfig(autopilot=autopilot, boot_not_ready_s=FAST_BOOT, radio=radio, seed=5)) as (sim, url):
        with vehicle_link(url) as link:
            mission = Mission.assemble(autopilot, sim.config.home, items)
            r = ops.upload(link, mission, [MISSION], method="mission")[0]
            assert r.ok, r.error
            assert r.retries > 0  # the radio lost some: they were sent again
    assert sim.inbound.second.lost + sim.outbound.second.lost > 0


def test_the_relay_carries_a_verified_upload_through_a_lossy_radio():
    radio = RadioLink(latency_ms=10, baud=115200, loss=0.05)
    with running_sim(SimConfig(autopilot="ardupilot", boot_not_ready_s=FAST_BOOT)) as (sim, url):
        port = free_udp_port()
        with RadioRelay(f"udpin:127.0.0.1:{port}", url, radio, seed=1) as relay:
            with vehicle_link(f"udpout:127.0.0.1:{port}") as link:
                mission = Mission.assemble("ardupilot", sim.config.home, wps(40))
                r = ops.upload(link, mission, [MISSION], method="mission")[0]  # a message per item each way
                assert r.ok, r.error
        stats = relay.stats()
    assert stats["up"]["frames"] > 40 and stats["down"]["frames"] > 40
    assert stats["up"]["lost"] + stats["down"]["lost"] > 0
    assert len(sim.store.lists[MISSION]) == len(mission.items(MISSION))
