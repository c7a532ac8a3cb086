"""A telemetry radio link, reproducibly: latency, a serialiser per direction, whole-frame loss.

A SiK radio pair (the usual 433/915 MHz telemetry link) connects to the autopilot and the
ground station at 57600 baud: 8N1 serial, so 10 bits on the wire for every byte. Each
direction is one serialiser: a frame starts when the one before it has gone, so bytes queue
and a burst of frames arrives spread out. After the serialiser a frame takes the radio's
latency (one way) to arrive, and it may be lost whole (a packet that fails the radio's CRC
never reaches the serial port). Optionally the queue holds at most ``buffer_bytes``: a frame
that would not fit is dropped, as a radio with a full buffer drops what it cannot take
(SiK radios have 2 KB to 4 KB).

:class:`RadioChannel` is one direction, sans-I/O: frames in with the time, frames out when they
have arrived. ``mavplan sim --latency --baud --link-loss`` puts one on each side of the
simulated vehicle, after its other faults (:class:`Chain`); :mod:`mavplan.mavlink.radio_relay`
puts two between any ground station and any vehicle (real SITL); the benchmark uses both.
The protocol's floor over such a link is :func:`mission_floor_s`.
"""

from __future__ import annotations

import heapq
import itertools
import math
import random
from dataclasses import dataclass
from typing import Any, Callable

BITS_PER_BYTE = 10  # 8N1: a start bit, 8 data bits, a stop bit
# MAVLink 2 frame sizes of a mission (type 0) upload: 10 header bytes, the payload without its
# zero tail (mission_type 0 is the last byte of both), 2 CRC bytes.
MISSION_ITEM_INT_FRAME = 12 + 37
MISSION_REQUEST_FRAME = 12 + 4


@dataclass(frozen=True)
class RadioLink:
    """What the link is like; all zero (the default) is no radio at all."""

    latency_ms: float = 0.0  # one way, after the serialiser
    baud: int = 0  # serial rate at each end (0: bytes take no time)
    loss: float = 0.0  # probability that a frame is lost, each direction
    buffer_bytes: int = 0  # most bytes a direction queues (0: no limit)

    def __post_init__(self) -> None:
        if not (0.0 <= self.latency_ms < 60_000 and math.isfinite(self.latency_ms)):
            raise ValueError(f"--latency must be 0 to 60000 ms, got {self.latency_ms:g}")
        if self.baud < 0 or (0 < self.baud < 300):
            raise ValueError(f"--baud must be 300 or more (or 0 for none), got {self.baud}")
        if not 0.0 <= self.loss < 1.0:
            raise ValueError(f"--link-loss must be a probability from 0 to below 1, got {self.loss:g}")
        if self.buffer_bytes < 0:
            raise ValueError(f"the radio buffer must be 0 (no limit) or more bytes, got {self.buffer_bytes}")

    @property
    def active(self) -> bool:
        return bool(self.latency_ms or self.baud or self.loss)

    def byte_time(self, n: int) -> float:
        """Seconds the serialiser takes for ``n`` bytes."""
        return n * BITS_PER_BYTE / self.baud if self.baud else 0.0


def mission_floor_s(items: int, link: RadioLink) -> float:
    """The least time any client of the mission protocol needs to upload ``items`` over ``link``:
    MISSION_COUNT, then a request and an item per item (the vehicle asks for each one), then
    the ACK: 2N + 2 one-way trips, each with its bytes through the serialiser."""
    trips = 2 * items + 2
    frames = items * (MISSION_ITEM_INT_FRAME + MISSION_REQUEST_FRAME) + 2 * 16
    return trips * link.latency_ms / 1000.0 + link.byte_time(frames)


class Arrivals:
    """Items by the time they arrive; at the same time, in the order they were pushed."""

    def __init__(self) -> None:
        self._heap: list[tuple[float, int, Any]] = []
        self._order = itertools.count()

    def push(self, at: float, item: Any) -> None:
        heapq.heappush(self._heap, (at, next(self._order), item))

    def due(self, now: float) -> list:
        """What has arrived by ``now``."""
        out = []
        while self._heap and self._heap[0][0] <= now:
            out.append(heapq.heappop(self._heap)[2])
        return out

    @property
    def next_at(self) -> float:
        return self._heap[0][0] if self._heap else math.inf


class RadioChannel:
    """One direction of the link. ``size(item)`` is the item's length in bytes on the wire."""

    def __init__(self, link: RadioLink, rng: random.Random, size: Callable[[Any], int] = len):
        self.link = link
        self.rng = rng
        self.size = size
        self._busy_until = 0.0  # when the serialiser has sent everything queued so far
        self._arrivals = Arrivals()
        self.frames = self.bytes = self.lost = self.overflowed = 0
        self.max_backlog = 0  # most bytes queued at once

    def backlog(self, now: float) -> int:
        """Bytes waiting in the serialiser at ``now``."""
        if not self.link.baud or self._busy_until <= now:
            return 0
        return int((self._busy_until - now) * self.link.baud / BITS_PER_BYTE)

    def push(self, item: Any, now: float) -> None:
        n = self.size(item)
        link = self.link
        queued = self.backlog(now)
        if link.buffer_bytes and queued + n > link.buffer_bytes:
            self.overflowed += 1
            return
        start = max(now, self._busy_until)
        self._busy_until = start + link.byte_time(n)
        self.max_backlog = max(self.max_backlog, queued + n)
        self.frames += 1
        self.bytes += n
        if link.loss and self.rng.random() < link.loss:
            self.lost += 1  # it took its time on the wire, and never arrived
            return
        self._arrivals.push(self._busy_until + link.latency_ms / 1000.0, item)

    def due(self, now: float) -> list:
        """What has arrived by ``now``, in the order it was sent."""
        return self._arrivals.due(now)

    @property
    def next_due(self) -> float:
        return self._arrivals.next_at

    def stats(self) -> dict[str, int]:
        return {"frames": self.frames, "bytes": self.bytes, "lost": self.lost, "overflowed": self.overflowed,
                "max_backlog": self.max_backlog}


class Chain:
    """Two channels one after the other (the sim's faults, then the radio): what the first
    lets through goes into the second when it comes out."""

    def __init__(self, first, second):
        self.first, self.second = first, second

    def push(self, item: Any, now: float) -> None:
        self.first.push(item, now)
        self._pass(now)

    def _pass(self, now: float) -> None:
        for item in self.first.due(now):
            self.second.push(item, now)

    def due(self, now: float) -> list:
        self._pass(now)
        return self.second.due(now)

    @property
    def next_due(self) -> float:
        return min(self.first.next_due, self.second.next_due)


__all__ = ["RadioLink", "RadioChannel", "Chain", "Arrivals", "mission_floor_s", "BITS_PER_BYTE"]
