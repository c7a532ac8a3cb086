"""Reading a whole file over MAVLink FTP, sans-I/O: one burst, then the gaps it left.

The vehicle streams the file after one BurstReadFile (ArduPilot 4.6: up to 100 chunks of 239
bytes, ``burst_complete`` on the last, or a short chunk and NAK EndOfFile at the end). What the
radio lost is read again with ReadFile, several requests in flight; the end of the file is
where a short chunk or a ReadFile's EndOfFile says (a file that ends on a chunk boundary costs
one ReadFile past it). Built on :mod:`mavplan.mavlink.ftp_client`'s session machine.
"""

from __future__ import annotations

import math

from mavplan.mavlink import ftp
from mavplan.mavlink.ftp import MAX_DATA, Packet
from mavplan.mavlink.ftp_client import BURST_SPAN, SEQ_STEP, WINDOW, _Session


class FtpRead(_Session):
    """Read the whole of ``path``: a burst, then ReadFile for the gaps; ``data`` when done."""

    open_opcode = ftp.OPEN_FILE_RO

    def __init__(self, target, path: str, window: int = WINDOW, item_size: int = 1, **kw):
        super().__init__(target, path, **kw)
        self.window = max(1, window)
        self.item_size = item_size
        self.data = b""
        self.size_hint: int | None = None  # the size OpenFileRO reported (ArduPilot: a fixed 1 MB for @MISSION)
        self.bursts = 0
        self.gap_reads = 0
        self._chunks: dict[int, bytes] = {}
        self._end: int | None = None  # the file's length, once known
        self._burst_seqs: list[int] = []  # every burst asked for: late packets of any still count
        self._burst_heard: float | None = None  # the last packet of the current burst (None: not bursting)
        self._gaps: list[tuple[int, int]] = []  # (offset, size) still to read

    def _opened(self, reply: Packet, now: float) -> list:
        if reply.size >= 4:
            self.size_hint = int.from_bytes(reply.data[:4], "little")
        return self._start_burst(now, 0)

    def _start_burst(self, now: float, offset: int) -> list:
        self.bursts += 1
        self.stage = "burst read"
        seq = self._seq
        msg = self._send(now, ftp.BURST_READ_FILE, b"", offset, size=MAX_DATA, seq_after=SEQ_STEP + BURST_SPAN)
        del self._pending[seq]  # a burst is timed by its packets, not as one request
        self._burst_seqs = [*self._burst_seqs[-3:], seq]
        self._burst_heard = now
        return [msg]

    def _other_reply(self, pkt: Packet, now: float) -> list:
        if pkt.req_opcode != ftp.BURST_READ_FILE or \
                not any(0 < (pkt.seq - s) & 0xFFFF <= BURST_SPAN for s in self._burst_seqs):
            return []
        current = self._burst_heard is not None and 0 < (pkt.seq - self._burst_seqs[-1]) & 0xFFFF <= BURST_SPAN
        if current:
            self._burst_heard = now
        if pkt.opcode == ftp.NAK:
            if pkt.error != ftp.END_OF_FILE:
                request = Packet(self._burst_seqs[-1], self.session, ftp.BURST_READ_FILE)
                self._burst_heard = None
                return self._fail_and_close(now, request, pkt)
            return self._burst_over(now) if current else []
        self._store(pkt.offset, pkt.data, MAX_DATA)
        if current and pkt.burst_complete and pkt.size == MAX_DATA and self._end is None:
            return self._start_burst(now, pkt.offset + pkt.size)  # the vehicle's burst limit, not the end
        if current and self._complete():
            return self._burst_over(now)
        return self._fill(now) if self._burst_heard is None else []

    def _store(self, offset: int, data: bytes, asked: int) -> None:
        if offset not in self._chunks or len(data) > len(self._chunks[offset]):
            self._chunks[offset] = bytes(data)
        if len(data) < asked:  # a short read: the file ends there
            end = offset + len(data)
            self._end = end if self._end is None else min(self._end, end)
        got = sum(len(c) for c in self._chunks.values())
        total = self._end if self._end is not None else max(got, self.progress[1] * self.item_size)
        self.progress = (got // self.item_size, total // self.item_size)

    def _covered_to(self) -> int:
        """Where the chunks received so far stop covering the file from 0."""
        at = 0
        for offset in sorted(self._chunks):
            if offset > at:
                break
            at = max(at, offset + len(self._chunks[offset]))
        return at

    def _top(self) -> int:
        return max((o + len(c) for o, c in self._chunks.items()), default=0)

    def _complete(self) -> bool:
        return self._end is not None and self._covered_to() >= self._end

    def _extra_deadline(self) -> float:
        return self._burst_heard + self.rto() if self._burst_heard is not None else math.inf

    def _extra_poll(self, now: float) -> list:
        if not self._chunks and self._end is None:  # not one packet of the burst came: ask again
            if self.bursts > self.timing.retries:
                self._timed_out(Packet(self._burst_seqs[-1], self.session, ftp.BURST_READ_FILE), now)
                return []
            self.resends += 1
            return self._start_burst(now, 0)
        return self._burst_over(now)

    def _burst_over(self, now: float) -> list:
        """The burst ended (its end-of-file NAK, or silence): read what it left out."""
        self._burst_heard = None
        self.stage = "gap reads"
        self._gaps = self._missing()
        return self._fill(now)

    def _missing(self) -> list[tuple[int, int]]:
        """(offset, size) reads for every byte not received below the end (below the last chunk
        while the end is not known, and then one read past it, to find the end)."""
        top = self._end if self._end is not None else self._top()
        out: list[tuple[int, int]] = []

        def cover(a: int, b: int) -> None:
            while a < b:
                out.append((a, min(MAX_DATA, b - a)))
                a += MAX_DATA

        at = 0
        for offset in sorted(self._chunks):
            if offset > at:
                cover(at, min(offset, top))
            at = max(at, offset + len(self._chunks[offset]))
        cover(at, top)
        if self._end is None:
            out.append((max(at, top), MAX_DATA))
        return out

    def _needed(self, offset: int, size: int) -> bool:
        return not any(o <= offset and offset + size <= o + len(c) for o, c in self._chunks.items())

    def _fill(self, now: float) -> list:
        if self._burst_heard is not None:
            return []
        out = []
        while self._gaps and len(self._pending) < self.window:
            offset, size = self._gaps.pop(0)
            if self._needed(offset, size) and (self._end is None or offset < self._end):
                self.gap_reads += 1
                out.append(self._send(now, ftp.READ_FILE, b"", offset, size=size))
        if out or self._pending:
            return out
        if self._complete():
            self.data = self._assemble()
            return self._close(now)
        self._gaps = self._missing()
        return self._fill(now)

    def _assemble(self) -> bytes:
        buf = bytearray(self._end or 0)
        for offset, chunk in self._chunks.items():
            buf[offset:offset + len(chunk)] = chunk[:max(0, len(buf) - offset)]
        return bytes(buf)

    def _data_reply(self, request: Packet, reply: Packet, now: float) -> list:
        if reply.opcode == ftp.NAK:
            if reply.error != ftp.END_OF_FILE:
                return self._fail_and_close(now, request, reply)
            self._end = request.offset if self._end is None else min(self._end, request.offset)
        else:
            self._store(request.offset, reply.data, request.size)
            if self._end is None and reply.size == MAX_DATA and request.offset + MAX_DATA >= self._top():
                # the read past the last chunk found more file: the burst stopped early, burst again
                return self._start_burst(now, request.offset + MAX_DATA)
        return self._fill(now)

    def _done(self, now: float) -> None:
        self._finish(now, True, items=len(self.data) // self.item_size)


__all__ = ["FtpRead"]
