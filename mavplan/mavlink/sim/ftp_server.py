"""The simulated vehicle's MAVLink FTP: ArduPilot's ``@MISSION`` files, the way 4.6 serves them.

ArduPilot 4.6's FTP server (libraries/GCS_MAVLink/GCS_FTP.cpp, ``GCS_MAVLINK::ftp_worker``) has
one session for the whole vehicle and these rules, each also seen on ArduCopter 4.6.2 SITL:

- a request whose ``seq`` is one less than the last reply's (same session) is a re-request:
  the last reply goes out again, nothing is done twice;
- while a file is open, another session gets NAK InvalidSession, unless the open one has been
  quiet for 3 s (then its file is closed); TerminateSession or ResetSessions for another
  session is just acknowledged; a second open on the open session: NAK Fail;
- a name whose length is not the request's size: NAK InvalidDataSize; an unknown file: NAK
  FileNotFound; a read or write with no file open: NAK FileNotFound; of the wrong mode: Fail;
- OpenFileRO answers the size 1 MB (AP_Filesystem_Mission::stat gives a fixed size), and a
  read past the end NAK EndOfFile; a burst sends up to 100 chunks (``burst_complete`` on the
  100th), then, after a short one, NAK EndOfFile at the end's offset; ACK and NAK requests are
  eaten; TruncateFile, Rename and others: STATUSTEXT "Unsupported FTP: N" and NAK Fail;
- TerminateSession closes the file and is acknowledged even when the close fails.

The ``@MISSION`` files (libraries/AP_Filesystem/AP_Filesystem_Mission.cpp; the format is
:mod:`mavplan.mavlink.mission_files`): reading gives the stored list as a download would,
with the count taken at open (items written by ArduCopter 4.6.2 carry mission_type 127, and a
command without a location the x, y and z of the item before it in the same read: see
:func:`mavplan.mavlink.mission_files.as_downloaded`).
Any of the three opens for writing, and closing any of them loads the written file as the
*mission* (finish_upload uses AP::mission() whatever the file): magic, a count that matches
the length, no all-zero item, else it is dropped; then the mission is cleared and each item
checked and added in turn, so a bad item part-way leaves the mission cut there. The PX4
flavour has no ``@MISSION`` files (``files={}``): PX4 1.15.4 SITL answers an open of any of
them with NAK FileNotFound, and so does this server. The sim's protocol faults reach mission
files too: ``--reject`` and the capacity cut a loaded file at that item, ``--corrupt-at`` stores
it 1e-5 degrees off, ``--stall-at`` and ``--vanish-at`` strike at the write that reaches it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from mavplan.mavlink import ftp, mission_files
from mavplan.dialect import MAV, message
from mavplan.mavlink.ftp import MAX_DATA, Packet
from mavplan.mission.model import FENCE, MISSION, RALLY, MissionItem

SESSION_TIMEOUT_S = 3.0  # FTP_SESSION_TIMEOUT
BURST_PACKETS = 100  # transfer_size of a burst
STAT_SIZE = 1024 * 1024  # AP_Filesystem_Mission::stat: "give fixed size to avoid needing to scan entire file"
FILE_TYPES = {"@MISSION/mission.dat": MISSION, "@MISSION/fence.dat": FENCE, "@MISSION/rally.dat": RALLY}
ITEM_MISSION_TYPE = 127  # what ArduCopter 4.6.2 leaves in the mission_type byte of the items it reads out


@dataclass
class _OpenFile:
    mission_type: int
    write: bool
    items: list[MissionItem] = field(default_factory=list)  # what a read serves, fixed at open
    count: int = 0
    buffer: bytearray = field(default_factory=bytearray)  # what a write has written
    target: tuple[int, int] = (1, 1)  # what ArduCopter 4.6.2 puts in the items' target fields: its own ids

    def read(self, offset: int, n: int) -> bytes:
        head = mission_files.Header(self.mission_type, self.count).pack()
        size = mission_files.file_size(self.count)
        out = bytearray()
        packet = (0.0, 0.0, 0.0)  # the one MISSION_ITEM_INT a read() fills for all its items
        while len(out) < n and offset < size:
            if offset < len(head):
                piece = head[offset:offset + n - len(out)]
            else:
                index, within = divmod(offset - len(head), mission_files.ITEM_SIZE)
                if index >= len(self.items):
                    break  # the list shrank since the file was opened: the read stops short
                it = self.items[index]
                if self.mission_type == MISSION and mission_files.as_downloaded(it) is not it:
                    it = it.replace(x=packet[0], y=packet[1], z=packet[2])  # left as the item before had them
                packet = (it.x, it.y, it.z)
                item = mission_files.pack_item(it, self.target)[:-1] + bytes([ITEM_MISSION_TYPE])
                piece = item[within:within + n - len(out)]
            out += piece
            offset += len(piece)
        return bytes(out)

    def write_at(self, offset: int, data: bytes) -> None:
        if offset == 0 and len(data) >= mission_files.HEADER.size:
            *_, count = mission_files.HEADER.unpack_from(data)
            if count < 0xFFFF:  # "pre-expand the buffer to the full size when we get the header"
                size = mission_files.file_size(count)
                if size > len(self.buffer):
                    self.buffer.extend(bytes(size - len(self.buffer)))
        if offset + len(data) > len(self.buffer):
            self.buffer.extend(bytes(offset + len(data) - len(self.buffer)))
        self.buffer[offset:offset + len(data)] = data


class FtpServer:
    """ArduPilot's FTP endpoint for the ``@MISSION`` files of one vehicle; sans-I/O."""

    def __init__(self, store, sysid: int = 1, compid: int = 1, protocol=None, files: dict[str, int] | None = None):
        """``protocol``: the vehicle's MissionServer, whose item checks, capacity and faults
        (``--reject``, ``--corrupt-at``, ``--stall-at``, ``--vanish-at``) a mission file meets too."""
        self.store = store
        self.files = FILE_TYPES if files is None else files  # name -> mission type
        self.sysid, self.compid = sysid, compid
        self.protocol = protocol
        self.stalled = False
        self.session = -1  # ftp.current_session
        self.file: _OpenFile | None = None
        self.last_send = 0.0
        self.last_reply: tuple[tuple[int, int], Packet] | None = None
        self.log: list[str] = []  # what became of each file written, for tests
        self.uploads = 0  # mission files loaded whole
        self._names = b""

    def handle(self, msg, now: float) -> list:
        if msg.get_type() != "FILE_TRANSFER_PROTOCOL" or int(msg.target_system) not in (0, self.sysid) \
                or self.stalled:
            return []
        partner = (msg.get_srcSystem(), msg.get_srcComponent())
        request = Packet.from_message(msg)
        self._names = bytes(msg.payload)[ftp.HEADER_LEN:]  # a name is read up to its zero, whatever the size says
        last = self.last_reply
        if last is not None and last[0][0] == partner[0] and last[1].session == request.session \
                and (request.seq + 1) & 0xFFFF == last[1].seq:
            return self._send(partner, [last[1]], now)  # "if it's a rerequest ... then send it"
        replies = self._dispatch(request, now)
        return [] if replies is None else self._send(partner, replies, now)

    def _send(self, partner, replies: list, now: float) -> list:
        self.last_send = now
        msgs = []
        for r in replies:
            if isinstance(r, Packet):
                self.last_reply = (partner, r)
                msgs.append(r.message(*partner))
            else:
                msgs.append(r)  # a STATUSTEXT
        return msgs

    # ------------------------------------------------------------------ requests
    def _reply(self, request: Packet, opcode: int = ftp.ACK, data: bytes = b"", offset: int = 0,
               seq_step: int = 1, burst_complete: int = 0) -> Packet:
        return Packet((request.seq + seq_step) & 0xFFFF, request.session, opcode, len(data), request.opcode,
                      burst_complete, offset, data)

    def _nak(self, request: Packet, error: int, errno: int | None = None, offset: int = 0) -> Packet:
        data = bytes([error]) if errno is None else bytes([error, errno])
        return self._reply(request, ftp.NAK, data, offset)

    def _dispatch(self, request: Packet, now: float) -> list | None:
        if request.size > MAX_DATA:
            return [self._nak(request, ftp.INVALID_DATA_SIZE)]
        other = request.session != self.session
        if other and request.opcode in (ftp.TERMINATE_SESSION, ftp.RESET_SESSIONS):
            return [self._reply(request)]  # "terminating a different session, just ack"
        if self.file is not None and other:
            if now - self.last_send < SESSION_TIMEOUT_S:
                return [self._nak(request, ftp.INVALID_SESSION)]
            self._close(now)  # the old session has been idle: "force close the old session"
        op = request.opcode
        if op == ftp.NONE:
            return [self._reply(request)]
        if op in (ftp.TERMINATE_SESSION, ftp.RESET_SESSIONS):
            self._close(now)
            return [self._reply(request)]
        if op in (ftp.ACK, ftp.NAK):
            return None  # "eat these, we just didn't expect them"
        if op in (ftp.OPEN_FILE_RO, ftp.OPEN_FILE_WO, ftp.CREATE_FILE):
            return [self._open(request, now)]
        if op == ftp.READ_FILE:
            return [self._read(request)]
        if op == ftp.WRITE_FILE:
            reply = self._write(request)
            return None if reply is None else [reply]
        if op == ftp.BURST_READ_FILE:
            return self._burst(request)
        text = message("STATUSTEXT", severity=MAV.MAV_SEVERITY_DEBUG, text=f"Unsupported FTP: {op}".encode())
        return [self._nak(request, ftp.FAIL), text]  # the text comes after the NAK (ArduCopter 4.6.2 SITL)

    def _open(self, request: Packet, now: float) -> Packet:
        if self.file is not None and request.opcode == ftp.OPEN_FILE_RO and now - self.last_send > SESSION_TIMEOUT_S:
            self._close(now)  # "no activity for 3s, assume client has timed out receiving open reply"
        if self.file is not None:
            return self._nak(request, ftp.FAIL)
        name = self._names.split(b"\0")[0]
        if len(name) != request.size or request.size == 0:
            return self._nak(request, ftp.INVALID_DATA_SIZE)
        mtype = self.files.get(name.decode("utf-8", "replace"))
        if mtype is None:
            return self._nak(request, ftp.FILE_NOT_FOUND)
        write = request.opcode != ftp.OPEN_FILE_RO
        self.file = _OpenFile(mtype, write, target=(self.sysid, self.compid))
        if not write:
            self.file.items = self.store.items(mtype)
            self.file.count = len(self.file.items)
        self.session = request.session
        if write:
            return self._reply(request)
        return self._reply(request, data=STAT_SIZE.to_bytes(4, "little"))

    def _check(self, request: Packet, write: bool) -> Packet | None:
        if self.file is None:
            return self._nak(request, ftp.FILE_NOT_FOUND)
        if self.file.write != write:
            return self._nak(request, ftp.FAIL)
        return None

    def _read(self, request: Packet) -> Packet:
        refused = self._check(request, write=False)
        if refused is not None:
            return refused
        data = self.file.read(request.offset, min(MAX_DATA, request.size))
        if not data:
            return self._nak(request, ftp.END_OF_FILE)
        return self._reply(request, data=data, offset=request.offset)

    def _write(self, request: Packet) -> Packet | None:
        refused = self._check(request, write=True)
        if refused is not None:
            return refused
        if self._fault_reached(request.offset + request.size):
            return None
        self.file.write_at(request.offset, request.data)
        return Packet((request.seq + 1) & 0xFFFF, request.session, ftp.ACK, 0, request.opcode, 0, request.offset)

    def _burst(self, request: Packet) -> list:
        refused = self._check(request, write=False)
        if refused is not None:
            return [refused]
        size = request.size or MAX_DATA
        out: list = []
        offset = request.offset
        for i in range(BURST_PACKETS):
            data = self.file.read(request.offset + i * size, min(MAX_DATA, size))
            if not data:
                # the NAK goes at the last reply's offset (moved on by a short read), seq one on
                out.append(Packet((request.seq + 1 + i) & 0xFFFF, request.session, ftp.NAK, 1, request.opcode, 0,
                                  offset, bytes([ftp.END_OF_FILE])))
                break
            offset = request.offset + i * size
            out.append(self._reply(request, data=data, offset=offset, seq_step=1 + i,
                                   burst_complete=int(i == BURST_PACKETS - 1)))
            if len(data) < size:
                offset += len(data)
        return out

    def _fault_reached(self, end: int) -> bool:
        """``--stall-at`` / ``--vanish-at SEQ``: a write that reaches item SEQ of a mission file."""
        faults = self.protocol.faults if self.protocol is not None else None
        if faults is None:
            return False
        reaches = lambda seq: seq is not None and end > mission_files.file_size(seq)  # noqa: E731
        if reaches(faults.vanish_at):
            faults.vanish_at = None
            self.protocol.vanished = True
            return True
        if reaches(faults.stall_at):
            faults.stall_at = None
            self.stalled = True
            return True
        return False

    def _check_item(self, it: MissionItem) -> int:
        if self.protocol is None:
            return MAV.MAV_MISSION_ACCEPTED
        code = self.protocol.faults.reject.get(it.seq, MAV.MAV_MISSION_ACCEPTED)
        return code if code != MAV.MAV_MISSION_ACCEPTED else self.protocol.validate(it)

    # ------------------------------------------------------------------ closing
    def _close(self, now: float) -> None:
        f, self.file = self.file, None
        self.session = -1
        if f is not None and f.write:
            self.log.append(self._finish_upload(bytes(f.buffer)))

    def _finish_upload(self, data: bytes) -> str:
        """AP_Filesystem_Mission::finish_upload: what became of a written file (it always loads a mission)."""
        size = mission_files.HEADER.size
        if len(data) < size:
            return "rejected: shorter than the header"
        magic, _, options, start, count = mission_files.HEADER.unpack_from(data)
        n = (len(data) - size) // mission_files.ITEM_SIZE
        if magic != mission_files.MAGIC:
            return "rejected: bad magic"
        if n != count:
            return f"rejected: {n} items in the file, the header says {count}"
        chunks = [data[size + i * mission_files.ITEM_SIZE: size + (i + 1) * mission_files.ITEM_SIZE] for i in range(n)]
        if any(not any(c) for c in chunks):
            return "rejected: an item is all zeros"
        items = [] if options & mission_files.OPTION_NO_CLEAR == 0 else list(self.store.lists[MISSION])
        capacity = self.protocol.capacity[MISSION] if self.protocol is not None else 0xFFFF
        faults = self.protocol.faults if self.protocol is not None else None
        for i, chunk in enumerate(chunks):
            it = mission_files.unpack_item(chunk, start + i, MISSION)
            bad_jump = it.command == MAV.MAV_CMD_DO_JUMP and (int(it.param1) >= n or int(it.param1) == 0)
            if self._check_item(it) != MAV.MAV_MISSION_ACCEPTED or bad_jump or start + i >= capacity:
                self.store.replace_all(MISSION, items)
                return f"cut at item {i}: it does not load"
            if faults is not None and faults.corrupt_at == it.seq:
                it = it.replace(x=it.x + 1e-5)
            if start + i < len(items):
                items[start + i] = it
            else:
                items.append(it)
        self.store.replace_all(MISSION, items)
        self.uploads += 1
        return f"loaded {n} items"


__all__ = ["FtpServer", "FILE_TYPES", "SESSION_TIMEOUT_S", "BURST_PACKETS"]
