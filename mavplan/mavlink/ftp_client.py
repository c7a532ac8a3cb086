"""The ground-station side of MAVLink FTP, written sans-I/O: read a file, write a file, one command.

Each machine has the interface of :class:`mavplan.mavlink.transfer.Transfer` - ``start``,
``handle`` (a received message and the time), ``poll`` (the time), ``deadline``, ``done``,
``result`` - so :meth:`mavplan.mavlink.link.Link.run` drives it, and the tests drive every
loss, duplicate and reordering with a fake clock.

- :class:`~mavplan.mavlink.ftp_read.FtpRead`: OpenFileRO, a burst read (BurstReadFile: the
  vehicle streams the file), then ReadFile for every gap the burst left (several in flight),
  TerminateSession.
- :class:`FtpWrite`: CreateFile, WriteFile chunks of 239 bytes with up to ``window`` in flight,
  TerminateSession.
- :class:`FtpCommand`: one request (ResetSessions, TerminateSession, TruncateFile, RemoveFile...).

Why not pymavlink's ``mavftp.MAVFTP``: it owns the connection and reads it itself, keeps its
own wall-clock timers (fixed 0.5 s and 1 s retries), blocks in ``process_ftp_reply``, and
imports ``mavutil`` (and numpy). These machines share the link's loop, clock and round-trip
estimate with the mission transfers; pymavlink still packs every message (:mod:`.ftp`).

Rules, from ArduPilot's GCS_FTP.cpp (4.6) and the FTP spec:
- a reply is ours when its session, ``req_opcode`` and ``seq`` (the request's + 1) match; a
  request is re-sent with its own ``seq``, and the vehicle answers a repeat of the last
  request from a cache (GCS_MAVLINK::ftp_worker "if it's a rerequest"), so a lost ACK costs
  one re-send and no second write. Duplicates and replies to earlier requests are ignored;
- each request's ``seq`` is two on from the one before (PX4 1.15.4 SITL does not answer a
  request whose ``seq`` is the last reply's), and burst replies count ``seq`` up from the
  request's, so the request after a burst skips ``BURST_SPAN`` more: with the next ``seq``, a
  request right after a burst whose end was lost would hit ArduPilot's cache and get the
  burst's last reply back instead of an answer;
- when to re-send: after the round trip's smoothed estimate plus four deviations (RFC 6298),
  at least 1.5 round trips - the round trip of a 250-byte write on a 57600-baud radio includes
  the writes queued before it, so a shorter timer would re-send what is merely queued - and a
  request unanswered for ``timeout_s`` times (``retries`` + 1) ends the operation;
- a burst that stops (no packet for a re-send interval) is over: what it left out is read with
  ReadFile, and the file's end is where a short chunk or a ReadFile's end-of-file says.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

from mavplan.mavlink import ftp
from mavplan.mavlink.ftp import MAX_DATA, Packet, path_data
from mavplan.mavlink.results import Failure, TransferResult
from mavplan.mavlink.transfer import RetryTimer, Timing

WINDOW = 5  # requests in flight: ArduPilot queues 5 FTP requests (GCS_FTP.cpp ftp.requests), pymavlink's write_qsize
BURST_SPAN = 2048  # more replies than one burst sends (ArduPilot: 100 in 4.6, 2000 later)
SEQ_STEP = 2  # a request's seq after the one before: never the last reply's (PX4 1.15.4 ignores such a request)
MIN_RTO_S = 0.02  # the vehicle's FTP thread sleeps 2 ms between requests; never re-send faster than this


@dataclass
class _Request:
    packet: Packet
    first_sent: float
    last_sent: float
    interval: float
    sends: int = 1


class FtpMachine:
    """What the FTP machines share: sequence numbers, requests in flight, re-sends, results."""

    operation = "ftp"
    round_trip_key = "ftp"  # the link keeps this round trip apart from the mission protocol's

    def __init__(self, target: tuple[int, int], timing: Timing = Timing(), session: int = 1,
                 mission_type: int = 0, type_name: str = "file", first_seq: int | None = None):
        self.target_system, self.target_component = target
        self.timing = timing
        self.timer = RetryTimer(timing)
        self.session = session
        self.mission_type = mission_type
        self.type_name = type_name
        self.own_system = 0
        self.result: TransferResult | None = None
        self.started_at: float | None = None
        self.resends = 0
        self.progress: tuple[int, int] = (0, 0)
        self.nak: Packet | None = None  # the NAK that ended it, if one did
        self.stage = "start"
        # A random first seq: a run that starts where an earlier one's last reply left the
        # vehicle's cache would be answered from it (see handle()).
        self._seq = random.randrange(0x10000) if first_seq is None else first_seq & 0xFFFF
        self._pending: dict[int, _Request] = {}  # request seq -> request

    # --- the interface the link drives
    @property
    def done(self) -> bool:
        return self.result is not None

    @property
    def deadline(self) -> float:
        if self.done:
            return math.inf
        times = [r.last_sent + r.interval for r in self._pending.values()]
        return min(times + [self._extra_deadline()])

    def start(self, now: float) -> list:
        self.started_at = now
        return self._begin(now)

    def handle(self, msg, now: float) -> list:
        if self.done or msg.get_type() != "FILE_TRANSFER_PROTOCOL":
            return []
        if msg.get_srcSystem() != self.target_system or msg.get_srcComponent() != self.target_component:
            return []
        if self.own_system and int(msg.target_system) not in (0, self.own_system):
            return []
        pkt = Packet.from_message(msg)
        if pkt.session != self.session or pkt.opcode not in (ftp.ACK, ftp.NAK):
            return []
        request = self._pending.get((pkt.seq - 1) & 0xFFFF)
        if request is not None and request.packet.opcode == pkt.req_opcode:
            del self._pending[request.packet.seq]
            if request.sends == 1:  # Karn: a reply to a re-sent request times nothing
                self.timer.sample(max(now - request.first_sent, 1e-6))
            return self._reply(request.packet, pkt, now)
        if request is not None and pkt.req_opcode != ftp.BURST_READ_FILE:
            # Our seq, another request's reply: the vehicle's cached last reply (an earlier run
            # ended on this seq). Ask again under a new seq, or the cache answers for ever.
            del self._pending[request.packet.seq]
            self.resends += 1
            self._seq = (self._seq + SEQ_STEP) & 0xFFFF
            p = request.packet
            return [self._send(now, p.opcode, p.data, p.offset, size=p.size)]
        return self._other_reply(pkt, now)

    def poll(self, now: float) -> list:
        if self.done:
            return []
        out = []
        for request in list(self._pending.values()):
            if now < request.last_sent + request.interval:
                continue
            give_up = request.first_sent + self.timing.timeout_s * (self.timing.retries + 1)
            if now >= give_up - 1e-9:
                self._timed_out(request.packet, now)
                return []
            request.last_sent = now
            request.interval = min(2 * request.interval, self.timing.timeout_s, give_up - now)
            request.sends += 1
            self.resends += 1
            out.append(self._msg(request.packet))
        if not self.done and now >= self._extra_deadline():
            out += self._extra_poll(now)
        return out

    # --- for subclasses
    def _begin(self, now: float) -> list:
        raise NotImplementedError

    def _reply(self, request: Packet, reply: Packet, now: float) -> list:
        raise NotImplementedError

    def _other_reply(self, pkt: Packet, now: float) -> list:
        return []  # a duplicate, or an answer to a request already answered

    def _extra_deadline(self) -> float:
        return math.inf

    def _extra_poll(self, now: float) -> list:
        return []

    def rto(self) -> float:
        """How long to wait for a reply before sending the request again (see the module docstring)."""
        rt, t = self.timer.rtt, self.timing
        if rt.srtt is None:
            return min(t.first_retry_s, t.timeout_s)
        return min(max(rt.srtt + 4 * rt.rttvar, 1.5 * rt.srtt, MIN_RTO_S), t.timeout_s)

    def _send(self, now: float, opcode: int, data: bytes = b"", offset: int = 0, size: int | None = None,
              seq_after: int = SEQ_STEP) -> object:
        """A new request: its message, with the request kept until its reply comes."""
        seq = self._seq
        self._seq = (self._seq + seq_after) & 0xFFFF
        pkt = Packet(seq, self.session, opcode, len(data) if size is None else size, 0, 0, offset, data)
        self._pending[seq] = _Request(pkt, now, now, self.rto())
        return self._msg(pkt)

    def _msg(self, pkt: Packet):
        return pkt.message(self.target_system, self.target_component)

    def _finish(self, now: float, ok: bool, failure: Failure | None = None, error: str | None = None,
                items: int = 0) -> None:
        elapsed = None if self.started_at is None else now - self.started_at
        self.result = TransferResult(self.operation, self.mission_type, ok, items=items, elapsed_s=elapsed,
                                     retries=self.resends, failure=failure, error=error)
        self._pending.clear()

    def _refused(self, request: Packet, reply: Packet, now: float) -> None:
        self.nak = reply
        name = ftp.OPCODE_NAMES.get(request.opcode, request.opcode)
        self._finish(now, False, Failure.REFUSED, f"the vehicle refused FTP {name} of {self.type_name}: "
                                                  f"{reply.describe_error()}")

    def _timed_out(self, request: Packet, now: float) -> None:
        name = ftp.OPCODE_NAMES.get(request.opcode, request.opcode)
        waited = self.timing.timeout_s * (self.timing.retries + 1)
        self._finish(now, False, Failure.TIMEOUT,
                     f"no answer to FTP {name} ({self.type_name}, {self.stage}) after {self.timing.retries} "
                     f"retries, {waited:.3g} s")


class FtpCommand(FtpMachine):
    """One request and its ACK: ResetSessions, TerminateSession, TruncateFile (``offset`` is the
    new length), RemoveFile, CreateDirectory..."""

    def __init__(self, target, opcode: int, path: str | None = None, offset: int = 0, **kw):
        super().__init__(target, **kw)
        self.opcode, self.path, self.offset = opcode, path, offset
        self.operation = ftp.OPCODE_NAMES.get(opcode, str(opcode))

    def _begin(self, now: float) -> list:
        data = path_data(self.path) if self.path is not None else b""
        return [self._send(now, self.opcode, data, self.offset)]

    def _reply(self, request: Packet, reply: Packet, now: float) -> list:
        if reply.opcode == ftp.NAK:
            self._refused(request, reply, now)
        else:
            self._finish(now, True)
        return []


class _Session(FtpMachine):
    """A file opened on a session, and closed (TerminateSession) at the end, also after a failure."""

    open_opcode = ftp.OPEN_FILE_RO

    def __init__(self, target, path: str, **kw):
        super().__init__(target, **kw)
        self.path = path
        self._retried_open = False
        self.closing_failure: tuple | None = None

    def _begin(self, now: float) -> list:
        self.stage = "open"
        return [self._send(now, self.open_opcode, path_data(self.path))]

    def _reply(self, request: Packet, reply: Packet, now: float) -> list:
        if request.opcode == self.open_opcode:
            if reply.opcode == ftp.NAK:
                if reply.error == ftp.FAIL and not self._retried_open:
                    # This session still has a file open (a run of ours that stopped part-way):
                    # close it and open again (ArduPilot answers Fail to a second open).
                    self._retried_open = True
                    return [self._send(now, ftp.TERMINATE_SESSION), self._send(now, self.open_opcode,
                                                                               path_data(self.path))]
                self._refused(request, reply, now)
                return []
            self.stage = "transfer"
            return self._opened(reply, now)
        if request.opcode == ftp.TERMINATE_SESSION:
            if self.stage == "close":
                self._closed(reply, now)
            return []
        return self._data_reply(request, reply, now)

    def _close(self, now: float) -> list:
        self.stage = "close"
        self._pending.clear()
        return [self._send(now, ftp.TERMINATE_SESSION)]

    def _fail_and_close(self, now: float, request: Packet, reply: Packet) -> list:
        """A NAK part-way: close the file (ArduPilot drops a mission file it cannot load whole)."""
        self._refused(request, reply, now)
        result, self.result = self.result, None
        self.closing_failure = result
        return self._close(now)

    def _closed(self, reply: Packet, now: float) -> None:
        if self.closing_failure is not None:
            self.result = self.closing_failure
            return
        if reply.opcode == ftp.NAK:
            self.nak = reply
            self._finish(now, False, Failure.REFUSED, f"the vehicle refused {self.type_name} when it was closed: "
                                                      f"{reply.describe_error()}")
        else:
            self._done(now)

    def _timed_out(self, request: Packet, now: float) -> None:
        if self.closing_failure is not None:
            self.result = self.closing_failure
            return
        if self.stage == "close" and self.open_opcode == ftp.OPEN_FILE_RO:
            self._done(now)  # all was read; ArduPilot lets another session close the file after 3 s of quiet
            return
        super()._timed_out(request, now)

    def _opened(self, reply: Packet, now: float) -> list:
        raise NotImplementedError

    def _data_reply(self, request: Packet, reply: Packet, now: float) -> list:
        raise NotImplementedError

    def _done(self, now: float) -> None:
        raise NotImplementedError


class FtpWrite(_Session):
    """Write ``data`` to ``path`` from offset 0 (CreateFile), ``window`` writes in flight."""

    open_opcode = ftp.CREATE_FILE

    def __init__(self, target, path: str, data: bytes, window: int = WINDOW, item_size: int = 1, **kw):
        super().__init__(target, path, **kw)
        self.data = bytes(data)
        self.window = max(1, window)
        self.item_size = item_size
        self._chunks = [(o, self.data[o:o + MAX_DATA]) for o in range(0, len(self.data), MAX_DATA)]
        self._next = 0
        self._acked = 0
        self.progress = (0, len(self.data) // item_size)

    def _opened(self, reply: Packet, now: float) -> list:
        return self._fill(now)

    def _fill(self, now: float) -> list:
        out = []
        while self._next < len(self._chunks) and len(self._pending) < self.window:
            offset, chunk = self._chunks[self._next]
            self._next += 1
            out.append(self._send(now, ftp.WRITE_FILE, chunk, offset))
        if not out and not self._pending:
            return self._close(now)
        return out

    def _data_reply(self, request: Packet, reply: Packet, now: float) -> list:
        if reply.opcode == ftp.NAK:
            return self._fail_and_close(now, request, reply)
        self._acked += len(request.data)
        self.progress = (self._acked // self.item_size, len(self.data) // self.item_size)
        return self._fill(now)

    def _done(self, now: float) -> None:
        self._finish(now, True, items=len(self.data) // self.item_size)


__all__ = ["FtpMachine", "FtpCommand", "FtpWrite", "WINDOW", "BURST_SPAN", "SEQ_STEP"]
