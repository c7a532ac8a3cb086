"""MAVLink FTP against real autopilots: the simulated vehicle's @MISSION files held to ArduCopter
4.6.2 SITL (and its absence to PX4 1.15.4 SITL) reply by reply, and uploads, downloads and
verifies by FTP on ArduCopter. Skipped without MAVPLAN_SITL / MAVPLAN_PX4_SITL."""

from __future__ import annotations

import time

import pytest

from mavplan.mavlink import ftp, mission_files
from mavplan.mavlink import operations as ops
from mavplan.dialect import MAV
from mavplan.mavlink.ftp import MAX_DATA, Packet
from mavplan.mavlink.results import MavlinkError
from mavplan.mavlink.sim import SimConfig
from mavplan.mavlink.transfer import Download
from mavplan.mavlink.verify import compare
from mavplan.mission.model import MISSION, Mission, MissionItem

from mavlink_helpers import paper_mission, running_sim, vehicle_link, wps

PATH = mission_files.FILE_NAMES[MISSION]
HOME_BYTES = range(10, 48)  # mission.dat's item 0: the vehicle's home, which differs between the two


def _replies(link, pkt: Packet, wait: float) -> list:
    """Send one FTP request; every FTP reply (and FTP STATUSTEXT) within ``wait``, summarised."""
    end = time.monotonic() + 0.03
    while time.monotonic() < end:
        link.receive(0.01)  # what is still on its way from the step before
    link.send(pkt.message(*link.vehicle.target))
    out, end = [], time.monotonic() + wait
    while time.monotonic() < end:
        for m in link.receive(0.02):
            if m.get_type() == "STATUSTEXT":
                text = m.text if isinstance(m.text, str) else m.text.decode("utf-8", "replace")
                if "FTP" in text:
                    out.append(("STATUSTEXT", text.rstrip("\0")))
            elif m.get_type() == "FILE_TRANSFER_PROTOCOL" and int(m.target_system) == link.own_system:
                r = Packet.from_message(m)
                data = bytes(b if r.req_opcode not in (ftp.BURST_READ_FILE, ftp.READ_FILE)
                             or r.offset + i not in HOME_BYTES else 0 for i, b in enumerate(r.data))
                out.append((r.opcode, r.req_opcode, r.size, r.offset, r.burst_complete, r.error,
                            (r.seq - pkt.seq) & 0xFFFF, data))
    return out


def _script(link) -> list:
    s, other = 7, 8
    seq = [100]

    def req(opcode, session=s, data=b"", offset=0, size=None, jump=2):
        p = Packet(seq[0], session, opcode, len(data) if size is None else size, 0, 0, offset, data)
        seq[0] += jump
        return p

    path = PATH.encode()
    new = [*wps(2), MissionItem(2, MAV.MAV_FRAME_MISSION, MAV.MAV_CMD_DO_CHANGE_SPEED, param1=1, param2=4.5,
                                param3=-1), *wps(4)[3:]]
    new = [it.replace(seq=i) for i, it in enumerate(new)]
    good = mission_files.encode(new)
    bad = good[:8] + (len(new) + 1).to_bytes(2, "little") + good[10:]
    steps = [
        (req(ftp.RESET_SESSIONS), 0.2),
        (req(ftp.OPEN_FILE_RO, data=path), 0.2),
        (req(ftp.READ_FILE, offset=0, size=10), 0.2),
        (req(ftp.READ_FILE, offset=10 + 38, size=38), 0.2),
        (req(ftp.OPEN_FILE_RO, other, mission_files.FILE_NAMES[1].encode()), 0.05),  # another session
        (req(ftp.OPEN_FILE_RO, data=path), 0.2),  # a second open on the open session
        (req(ftp.BURST_READ_FILE, offset=0, size=MAX_DATA, jump=3000), 0.5),
        (req(ftp.TERMINATE_SESSION), 0.2),
        (req(ftp.TRUNCATE_FILE, data=path), 0.3),
        (req(ftp.OPEN_FILE_RO, data=b"@MISSION/nope.dat"), 0.2),
        (req(ftp.OPEN_FILE_RO, data=path, size=5), 0.2),
        (req(ftp.READ_FILE, offset=0, size=10), 0.2),
        (req(ftp.CREATE_FILE, data=path), 0.2),
        (req(ftp.WRITE_FILE, data=good, offset=0), 0.2),
        (req(ftp.TERMINATE_SESSION), 0.3),
        (req(ftp.OPEN_FILE_RO, data=path), 0.2),
        (req(ftp.BURST_READ_FILE, offset=0, size=MAX_DATA, jump=3000), 0.5),  # the stale x, y, z of DO_CHANGE_SPEED
        (req(ftp.TERMINATE_SESSION), 0.2),
        (req(ftp.CREATE_FILE, data=path), 0.2),
        (req(ftp.WRITE_FILE, data=bad, offset=0), 0.2),  # a count the file does not hold
        (req(ftp.TERMINATE_SESSION), 0.3),  # acknowledged, and the file dropped
        (req(ftp.OPEN_FILE_RO, data=path), 0.2),
        (req(ftp.READ_FILE, offset=0, size=10), 0.2),  # still the good file's count
        (req(ftp.TERMINATE_SESSION), 0.2),
        (req(ftp.NONE), 0.2),
        (req(ftp.ACK), 0.2),  # eaten
    ]
    return [_replies(link, pkt, wait) for pkt, wait in steps]


def test_the_simulated_ardupilot_serves_mission_files_as_arducopter_does(arducopter):
    items = wps(5)
    with vehicle_link(arducopter.url, wait=20) as link:
        assert ops.upload(link, Mission.assemble("ardupilot", paper_mission().home, items), [MISSION],
                          method="mission")[0].ok
        real = _script(link)
    with running_sim(SimConfig(autopilot="ardupilot", boot_not_ready_s=0, speedup=10)) as (sim, url), \
            vehicle_link(url) as link:
        assert ops.upload(link, Mission.assemble("ardupilot", paper_mission().home, items), [MISSION],
                          method="mission")[0].ok
        simulated = _script(link)
    assert real[6][-1][0] == ftp.NAK and len(real[6]) == 2  # the burst: one short chunk, then end of file
    for i, (a, b) in enumerate(zip(real, simulated)):
        assert a == b, f"step {i}: ArduCopter answered {a}, the sim {b}"


def _ftp_ready(link, wait: float = 20.0) -> None:
    """Until the vehicle answers FTP at all (PX4 SITL starts its FTP a moment after its heartbeat)."""
    end, seq = time.monotonic() + wait, 1000
    while time.monotonic() < end:
        if _replies(link, Packet(seq, 3, ftp.RESET_SESSIONS), 0.3):
            return
        seq += 2
    raise AssertionError("the vehicle does not answer FTP")


def test_px4_has_no_mission_files_and_neither_has_the_simulated_px4(px4):
    def script(link):
        _ftp_ready(link)
        return [_replies(link, Packet(50 + 2 * k, 3, op, len(PATH), 0, 0, 0, PATH.encode()), 1.0)
                for k, op in enumerate((ftp.OPEN_FILE_RO, ftp.CREATE_FILE))]

    with vehicle_link(px4.url, wait=30) as link:
        real = script(link)
        with pytest.raises(MavlinkError, match="no @MISSION files"):
            ops.download(link, [MISSION], method="ftp")
    with running_sim(SimConfig(autopilot="px4", boot_not_ready_s=0)) as (sim, url), vehicle_link(url) as link:
        simulated = script(link)
    assert all(real) and all(simulated), (real, simulated)
    assert [r[0][:6] for r in real] == [r[0][:6] for r in simulated]
    assert all(r[0][0] == ftp.NAK and r[0][5] == ftp.FILE_NOT_FOUND for r in real)


def test_upload_by_ftp_download_and_verify_on_arducopter(arducopter):
    items = wps(120)
    with vehicle_link(arducopter.url, wait=20) as link:
        mission = Mission.assemble("ardupilot", paper_mission().home, items)
        r = ops.upload(link, mission, [MISSION], method="ftp")[0]
        assert r.ok and (r.method, r.verify_method) == ("ftp", "ftp"), r.error
        down = link.run(Download(MISSION, link.vehicle.target))  # by the mission protocol: independent of FTP
        assert compare(mission.items(MISSION), down.received, "ardupilot") is None
        held, results = ops.download(link, [MISSION], method="ftp")
        assert [x.method for x in results] == ["ftp"] and len(held.items(MISSION)) == 121
        assert all(v.ok for v in ops.verify(link, mission, [MISSION], method="ftp"))
        changed = Mission.assemble("ardupilot", mission.home, [*items[:-1], items[-1].replace(x=items[-1].x + 1e-5)])
        (v,) = ops.verify(link, changed, [MISSION], method="ftp")
        assert not v.ok and "item 120 of 121: latitude" in v.error


def test_a_mission_arducopter_cannot_load_by_ftp_falls_back_and_names_the_item(arducopter):
    """DO_JUMP to item 0: mission.dat is cut there when it is closed (and the close acknowledged
    all the same); the read-back shows it, and the mission protocol says which item and why."""
    items = [*wps(2), MissionItem(0, MAV.MAV_FRAME_MISSION, MAV.MAV_CMD_DO_JUMP, param1=0, param2=1), *wps(2)]
    with vehicle_link(arducopter.url, wait=20) as link:
        mission = Mission.assemble("ardupilot", paper_mission().home, items)
        (r,) = ops.upload(link, mission, [MISSION], method="ftp", check=False)
        assert not r.ok and "did not load" in r.error
        (r,) = ops.upload(link, mission, [MISSION], method="auto", check=False)
        assert not r.ok and r.method == "mission" and "at item 3 of 6" in r.error
        assert any("sent with the mission protocol" in n for n in r.notes)


@pytest.fixture(scope="module")
def realtime_copter():
    """ArduCopter SITL at speedup 1: its re-request and upload timers as over a real radio."""
    from sitl_support import start_ardupilot

    sitl = start_ardupilot("copter", speedup=1)
    with vehicle_link(sitl.url, wait=30) as link:  # its first client starts it; past the boot-time NO_SPACE
        assert ops.upload(link, Mission.assemble("ardupilot", paper_mission().home, wps(1)), [MISSION],
                          method="mission")[0].ok
    yield sitl
    sitl.stop()


@pytest.mark.parametrize("method, n", [("auto", 300), ("mission", 40)])
def test_a_verified_upload_through_a_lossy_radio_to_arducopter(realtime_copter, method, n):
    """65 ms and 57600 baud each way, 10 % of the frames lost (seed 3); then the mission read
    back on SITL's SERIAL1, without the radio."""
    from mavplan.mavlink.radio import RadioLink
    from mavplan.mavlink.radio_relay import RadioRelay
    from mavlink_helpers import free_udp_port

    mission = Mission.assemble("ardupilot", paper_mission().home, wps(n))
    port = free_udp_port()
    with RadioRelay(f"udpin:127.0.0.1:{port}", realtime_copter.url, RadioLink(65, 57600, 0.1), seed=3) as relay, \
            vehicle_link(f"udpout:127.0.0.1:{port}", wait=10) as link:
        (r,) = ops.upload(link, mission, [MISSION], method=method)
        assert r.ok, r.error
    assert relay.stats()["up"]["lost"] + relay.stats()["down"]["lost"] > 0
    serial1 = realtime_copter.url.rsplit(":", 1)
    with vehicle_link(f"{serial1[0]}:{int(serial1[1]) + 2}", wait=10, source_system=254) as direct:
        down = direct.run(Download(MISSION, direct.vehicle.target))
    assert down.ok and compare(mission.items(MISSION), down.received, "ardupilot") is None
