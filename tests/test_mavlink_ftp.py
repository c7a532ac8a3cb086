"""MAVLink FTP: the client's machines against the simulated vehicle's ArduPilot FTP server, on a
fake clock, with every loss, duplicate, reordering and timeout a test can script; the mission
file format; the server's rules."""

from __future__ import annotations

import math

import pytest

from mavplan.mavlink import ftp, mission_files
from mavplan.dialect import MAV
from mavplan.mavlink.ftp import MAX_DATA, Packet
from mavplan.mavlink.ftp_client import BURST_SPAN, SEQ_STEP, WINDOW, FtpCommand, FtpWrite
from mavplan.mavlink.ftp_read import FtpRead
from mavplan.mavlink.radio import RadioLink
from mavplan.mavlink.results import Failure
from mavplan.mavlink.transfer import Timing
from mavplan.mavlink.verify import compare
from mavplan.mission.model import FENCE, MISSION, MissionItem

from ftp_helpers import GCS, V, Wire, vehicle, waypoints

PATH = mission_files.FILE_NAMES[MISSION]


def write(items, **kw) -> FtpWrite:
    return FtpWrite(V, PATH, mission_files.encode(items), item_size=38, **kw)


def read(path: str = PATH, **kw) -> FtpRead:
    return FtpRead(V, path, item_size=38, **kw)


def same_mission(store, items) -> bool:
    """The vehicle holds ``items`` as ArduPilot keeps them (what verify checks)."""
    return compare(items, store.items(MISSION), "ardupilot") is None


def open_file(server, opcode: int = ftp.CREATE_FILE, session: int = 1, path: str = PATH) -> None:
    (reply,) = server_reply(server, Packet(100, session, opcode, len(path), 0, 0, 0, path.encode()))
    assert reply.opcode == ftp.ACK, reply


# ---------------------------------------------------------------------------- the file format


def test_a_mission_file_is_the_header_then_38_byte_items():
    items = waypoints(3)
    data = mission_files.encode(items)
    assert data[:10] == bytes.fromhex("3d76 0000 0000 0000 0300".replace(" ", ""))
    assert len(data) == 10 + 3 * 38
    # the item as MISSION_ITEM_INT puts it on the wire: param1-4, x, y, z, seq, command, ...
    it = items[1]
    assert data[10 + 38 + 16:10 + 38 + 20] == it.x_int.to_bytes(4, "little", signed=True)
    assert data[10 + 38 + 30:10 + 38 + 32] == MAV.MAV_CMD_NAV_WAYPOINT.to_bytes(2, "little")
    back = mission_files.decode(data, MISSION)
    assert [b.close_to(i) for b, i in zip(back, items)] == [True] * 3
    assert [b.seq for b in back] == [0, 1, 2]


def test_decoding_refuses_what_is_not_a_whole_mission_file():
    data = mission_files.encode(waypoints(2))
    with pytest.raises(mission_files.MissionFileError, match="magic"):
        mission_files.decode(b"\0\0" + data[2:])
    with pytest.raises(mission_files.MissionFileError, match="counts 2 items"):
        mission_files.decode(data[:-1])
    with pytest.raises(mission_files.MissionFileError, match="mission type 0, expected 1"):
        mission_files.decode(data, FENCE)
    with pytest.raises(mission_files.MissionFileError, match="shorter than"):
        mission_files.decode(data[:5])


def test_an_item_s_mission_type_and_seq_come_from_the_file_not_the_item():
    raw = bytearray(mission_files.pack_item(waypoints(2)[1]))
    raw[-1] = 127  # as ArduCopter 4.6.2 reads them out
    it = mission_files.unpack_item(bytes(raw), 7, MISSION)
    assert (it.seq, it.mission_type) == (7, MISSION)


# ---------------------------------------------------------------------------- writing


def test_a_write_creates_the_file_writes_it_in_chunks_and_closes_it():
    store, server = vehicle()
    items = waypoints(40)
    wire = Wire(server)
    r = wire.run(write(items))
    assert r.ok and r.items == 40 and r.retries == 0
    n_chunks = math.ceil(mission_files.file_size(40) / MAX_DATA)
    assert wire.opcodes() == [ftp.CREATE_FILE] + [ftp.WRITE_FILE] * n_chunks + [ftp.TERMINATE_SESSION]
    assert server.log == ["loaded 40 items"] and same_mission(store, items)


def test_writes_keep_a_window_in_flight_not_one_at_a_time():
    _, server = vehicle()
    wire = Wire(server, latency=0.1)
    r = wire.run(write(waypoints(100)))
    chunks = math.ceil(mission_files.file_size(100) / MAX_DATA)
    assert r.ok and wire.in_flight_max == WINDOW
    # open + close + ceil(chunks / window) round trips, not one per chunk
    assert r.elapsed_s == pytest.approx(0.2 * (2 + math.ceil(chunks / WINDOW)), abs=0.05)


def test_a_lost_write_and_a_lost_ack_are_sent_again_with_the_same_seq():
    store, server = vehicle()
    seen = {"write": 0, "ack": 0}

    def fault(direction, i, pkt):
        if direction == "up" and pkt.opcode == ftp.WRITE_FILE and pkt.offset == 2 * MAX_DATA:
            seen["write"] += 1
            return "drop" if seen["write"] == 1 else None  # the third chunk's first copy
        if direction == "down" and pkt.req_opcode == ftp.WRITE_FILE and pkt.offset == 4 * MAX_DATA:
            seen["ack"] += 1
            return "drop" if seen["ack"] == 1 else None  # the fifth chunk's first ACK
        return None

    wire = Wire(server, fault)
    items = waypoints(60)
    r = wire.run(write(items))
    assert r.ok and r.retries == 2
    for offset in (2 * MAX_DATA, 4 * MAX_DATA):
        copies = [p for p in wire.sent["up"] if p.opcode == ftp.WRITE_FILE and p.offset == offset]
        assert len(copies) == 2 and copies[0] == copies[1]  # the same request again, not a new one
    assert same_mission(store, items)


def test_duplicated_and_reordered_acks_are_ignored():
    store, server = vehicle()
    wire = Wire(server, lambda d, i, p: "dup" if d == "down" and i % 3 == 0 else (0.05 if d == "down" and i % 4 == 1
                                                                                 else None))
    items = waypoints(80)
    r = wire.run(write(items))
    assert r.ok and same_mission(store, items)


def test_a_write_refused_part_way_closes_the_file_and_the_vehicle_keeps_its_mission():
    old = waypoints(5)
    store, server = vehicle(old)
    # the vehicle stops taking writes: as if its file system were full
    original = server._write

    def full(request):
        if request.offset >= 3 * MAX_DATA:
            return server._nak(request, ftp.FAIL_ERRNO, 28)
        return original(request)

    server._write = full
    wire = Wire(server)
    r = wire.run(write(waypoints(50)))
    assert not r.ok and r.failure is Failure.REFUSED and "errno 28" in r.error
    assert wire.opcodes()[-1] == ftp.TERMINATE_SESSION
    assert server.log == ["rejected: an item is all zeros"]  # ArduPilot drops a file with holes
    assert same_mission(store, old)


def test_no_answer_at_all_is_a_timeout_after_the_retries():
    _, server = vehicle()
    timing = Timing(timeout_s=1.0, retries=3)
    wire = Wire(server, lambda d, i, p: "drop" if d == "up" else None)
    r = wire.run(write(waypoints(3), timing=timing))
    assert not r.ok and r.failure is Failure.TIMEOUT and "CreateFile" in r.error
    assert r.elapsed_s == pytest.approx(4.0, abs=0.01)
    assert len({p.seq for p in wire.sent["up"]}) == 1 and len(wire.sent["up"]) > 4  # one request, re-sent


def test_a_session_left_open_by_an_earlier_run_is_closed_and_opened_again():
    store, server = vehicle()
    Wire(server).run(FtpCommand(V, ftp.NONE, first_seq=0))  # leaves seq 1 in the vehicle's reply cache
    Wire(server).run(read(first_seq=0))  # a new run from seq 0 is answered from that cache: it moves on
    open_file(server)  # a run that died with its file open
    wire = Wire(server)
    items = waypoints(4)
    r = wire.run(write(items))
    assert r.ok, r.error
    assert wire.opcodes()[:3] == [ftp.CREATE_FILE, ftp.TERMINATE_SESSION, ftp.CREATE_FILE]
    assert same_mission(store, items)


def test_another_session_with_a_file_open_is_a_refusal():
    _, server = vehicle()
    open_file(server, ftp.OPEN_FILE_RO, session=9)
    r = Wire(server).run(read())
    assert not r.ok and r.failure is Failure.REFUSED and "invalid session" in r.error


# ---------------------------------------------------------------------------- reading


def test_a_read_is_one_burst_and_gives_the_whole_file():
    items = waypoints(30)
    _, server = vehicle(items)
    wire = Wire(server)
    m = read()
    r = wire.run(m)
    assert r.ok and m.gap_reads == 0 and m.bursts == 1
    assert wire.opcodes() == [ftp.OPEN_FILE_RO, ftp.BURST_READ_FILE, ftp.TERMINATE_SESSION]
    held = mission_files.decode(m.data, MISSION)
    assert len(held) == 30 and held[0].x == pytest.approx(-35.363262)  # home, as the vehicle keeps it
    assert compare(items, held, "ardupilot") is None


@pytest.mark.parametrize("lost", [[1], [0, 3, 4], [6], [7], [6, 7]], ids=str)
def test_chunks_a_burst_lost_are_read_again_one_by_one(lost):
    """Also the last chunk (6: the short one that tells the end) and the end-of-file NAK (7)."""
    items = waypoints(40)  # 1530 bytes: chunks 0-5 whole, chunk 6 short, then the NAK
    _, server = vehicle(items)
    burst = {"n": -1}

    def fault(direction, i, pkt):
        if direction == "down" and pkt.req_opcode == ftp.BURST_READ_FILE:
            burst["n"] += 1
            return "drop" if burst["n"] in lost else None
        return None

    m = read()
    r = Wire(server, fault).run(m)
    assert r.ok, r.error
    assert m.data == mission_files.encode(server.store.items(MISSION))[:10] + m.data[10:]
    assert len(m.data) == mission_files.file_size(40)
    assert compare(items, mission_files.decode(m.data, MISSION), "ardupilot") is None
    assert m.gap_reads == len([k for k in lost if k <= 6])


def test_burst_chunks_that_come_out_of_order_or_twice_are_put_in_their_place():
    items = waypoints(60)  # 2290 bytes: 10 chunks
    _, server = vehicle(items)
    seen = {"n": -1}

    def fault(direction, i, pkt):
        if direction == "down" and pkt.req_opcode == ftp.BURST_READ_FILE:
            seen["n"] += 1
            return 0.03 if seen["n"] in (1, 4) else ("dup" if seen["n"] in (2, 6) else None)
        return None

    m = read()
    r = Wire(server, fault, latency=0.001).run(m)
    # the two late chunks come after the burst's end-of-file NAK: they may be read again as well
    assert r.ok and len(m.data) == mission_files.file_size(60) and m.gap_reads <= 2
    assert compare(items, mission_files.decode(m.data, MISSION), "ardupilot") is None


def test_a_file_that_ends_on_a_chunk_boundary_is_read_to_its_end():
    items = waypoints(201)  # 10 + 201 * 38 = 7648 = 32 chunks of 239
    _, server = vehicle(items)
    m = read()
    r = Wire(server).run(m)
    assert r.ok and len(m.data) == 32 * MAX_DATA
    assert m.gap_reads == 1  # one read at the end to learn that it is the end


def test_a_file_longer_than_one_burst_is_read_in_two():
    items = waypoints(650)  # 24710 bytes: 104 chunks, the vehicle bursts 100 at a time
    _, server = vehicle(items)
    m = read()
    r = Wire(server).run(m)
    assert r.ok and m.bursts == 2 and len(m.data) == mission_files.file_size(650)


def test_the_request_after_a_burst_skips_the_burst_s_sequence_numbers():
    """Were the close's seq the burst's + 1 + chunks - 1, the vehicle would answer it with the
    burst's cached last reply (ArduPilot's re-request cache) and never close the file."""
    _, server = vehicle(waypoints(20))
    wire = Wire(server, lambda d, i, p: "drop" if d == "down" and p.opcode == ftp.NAK else None)
    m = read()
    r = wire.run(m)
    assert r.ok
    burst = next(p for p in wire.sent["up"] if p.opcode == ftp.BURST_READ_FILE)
    after = wire.sent["up"][wire.sent["up"].index(burst) + 1]
    assert (after.seq - burst.seq) & 0xFFFF == SEQ_STEP + BURST_SPAN
    assert server.file is None  # closed


def test_a_burst_that_never_comes_is_asked_for_again_then_times_out():
    _, server = vehicle(waypoints(5))
    timing = Timing(timeout_s=0.5, retries=2)
    r = Wire(server, lambda d, i, p: "drop" if d == "down" and p.req_opcode == ftp.BURST_READ_FILE else None).run(
        read(timing=timing))
    assert not r.ok and r.failure is Failure.TIMEOUT and "BurstReadFile" in r.error


def test_reading_a_file_the_vehicle_does_not_have_is_a_refusal():
    _, server = vehicle()
    m = read("@MISSION/nothing.dat")
    r = Wire(server).run(m)
    assert not r.ok and r.failure is Failure.REFUSED and "no such file" in r.error
    assert m.nak.error == ftp.FILE_NOT_FOUND


def test_over_a_57600_baud_radio_nothing_is_sent_twice_without_loss():
    """Queued writes take longer than one round trip; the re-send timer waits for them."""
    store, server = vehicle()
    items = waypoints(300)
    wire = Wire(server, radio=RadioLink(latency_ms=65, baud=57600))
    r = wire.run(write(items))
    assert r.ok and r.retries == 0 and same_mission(store, items)
    m = read()
    r2 = wire.run(m)
    assert r2.ok and m.gap_reads == 0 and r2.retries == 0
    # the file's bytes dominate: 48 chunks each way at 57600 baud, about 2.2 s each
    assert 2.0 < r.elapsed_s < 4.0 and 2.0 < r2.elapsed_s < 4.0


def test_over_a_lossy_radio_both_directions_complete():
    store, server = vehicle()
    items = waypoints(300)
    for seed in range(3):
        wire = Wire(server, radio=RadioLink(latency_ms=65, baud=57600, loss=0.2))
        wire.radio["up"].rng.seed(seed)
        wire.radio["down"].rng.seed(seed + 100)
        r = wire.run(write(items))
        assert r.ok and r.retries > 0 and same_mission(store, items)
        m = read()
        assert wire.run(m).ok and len(mission_files.decode(m.data, MISSION)) == 300


# ---------------------------------------------------------------------------- commands and the server's rules


def test_truncate_is_not_supported_by_ardupilot():
    _, server = vehicle()
    wire = Wire(server)
    r = wire.run(FtpCommand(V, ftp.TRUNCATE_FILE, PATH, offset=0))
    assert not r.ok and r.failure is Failure.REFUSED and "failed" in r.error
    assert Wire(server).run(FtpCommand(V, ftp.RESET_SESSIONS)).ok


def server_reply(server, pkt: Packet, now: float = 0.0) -> list[Packet]:
    from mavplan.dialect import stamp

    msg = stamp(pkt.message(1, 1), *GCS)
    return [Packet.from_message(m) for m in server.handle(msg, now) if m.get_type() == "FILE_TRANSFER_PROTOCOL"]


def test_the_server_answers_a_repeated_request_from_its_cache():
    _, server = vehicle(waypoints(3))
    first = server_reply(server, Packet(5, 1, ftp.OPEN_FILE_RO, len(PATH), 0, 0, 0, PATH.encode()))
    again = server_reply(server, Packet(5, 1, ftp.OPEN_FILE_RO, len(PATH), 0, 0, 0, PATH.encode()))
    assert first == again and first[0].opcode == ftp.ACK  # not NAK Fail for a second open
    assert int.from_bytes(first[0].data, "little") == 1024 * 1024


@pytest.mark.parametrize("pkt, error", [
    (Packet(1, 1, ftp.OPEN_FILE_RO, 5, 0, 0, 0, PATH.encode()), ftp.INVALID_DATA_SIZE),
    (Packet(1, 1, ftp.OPEN_FILE_RO, 12, 0, 0, 0, b"@MISSION/x.y"), ftp.FILE_NOT_FOUND),
    (Packet(1, 1, ftp.READ_FILE, 10, 0, 0, 0), ftp.FILE_NOT_FOUND),
    (Packet(1, 1, ftp.WRITE_FILE, 2, 0, 0, 0, b"ab"), ftp.FILE_NOT_FOUND),
    (Packet(1, 1, ftp.BURST_READ_FILE, 239, 0, 0, 0), ftp.FILE_NOT_FOUND),
], ids=["name size", "unknown file", "read unopened", "write unopened", "burst unopened"])
def test_the_server_s_errors_are_ardupilot_s(pkt, error):
    _, server = vehicle()
    (reply,) = server_reply(server, pkt)
    assert reply.opcode == ftp.NAK and reply.error == error and reply.req_opcode == pkt.opcode
    assert reply.seq == pkt.seq + 1


def test_a_burst_ends_with_a_short_chunk_then_an_end_of_file_nak_at_the_end():
    _, server = vehicle(waypoints(10))  # 390 bytes
    open_file(server, ftp.OPEN_FILE_RO)
    replies = server_reply(server, Packet(2, 1, ftp.BURST_READ_FILE, MAX_DATA, 0, 0, 0))
    assert [(r.opcode, r.offset, r.size, r.seq) for r in replies] == [
        (ftp.ACK, 0, 239, 3), (ftp.ACK, 239, 151, 4), (ftp.NAK, 390, 1, 5)]
    assert replies[1].data[-1] == 127  # mission_type, as ArduCopter 4.6.2 fills it


@pytest.mark.parametrize("damage, log", [
    (lambda d: d + d[-38:], "rejected: 4 items in the file, the header says 3"),
    (lambda d: d[:-38], "rejected: an item is all zeros"),  # the header made room for 3: the last is zeros
    (lambda d: b"\x00\x00" + d[2:], "rejected: bad magic"),
    (lambda d: d[:48] + bytes(38) + d[86:], "rejected: an item is all zeros"),
])
def test_a_bad_file_leaves_the_mission_as_it_was(damage, log):
    old = waypoints(4)
    store, server = vehicle(old)
    open_file(server)
    server.file.write_at(0, damage(mission_files.encode(waypoints(3))))
    server._close(1.0)
    assert server.log == [log] and same_mission(store, old)


def test_an_item_that_does_not_load_cuts_the_mission_there():
    store, server = vehicle(waypoints(4))
    new = waypoints(5)
    new[3] = new[3].replace(x=95.0)  # an impossible latitude
    open_file(server)
    server.file.write_at(0, mission_files.encode(new))
    server._close(1.0)
    assert server.log == ["cut at item 3: it does not load"]
    assert len(store.lists[MISSION]) == 3


def test_writing_fence_dat_loads_a_mission_as_ardupilot_does():
    store, server = vehicle(waypoints(2))
    fence = [MissionItem(i, MAV.MAV_FRAME_GLOBAL, MAV.MAV_CMD_NAV_WAYPOINT, x=-35.36, y=149.16, z=0.0)
             for i in range(3)]
    r = Wire(server).run(FtpWrite(V, mission_files.FILE_NAMES[FENCE], mission_files.encode(fence, FENCE)))
    assert r.ok and len(store.lists[MISSION]) == 3 and store.lists[FENCE] == []
