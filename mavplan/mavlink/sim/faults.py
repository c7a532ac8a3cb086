"""A lossy link, reproducibly: drop, duplicate, reorder and delay messages in one direction.

Each direction of the simulated vehicle's link has its own :class:`FaultyChannel` with its
own random stream (derived from ``--seed``), so a run with the same seed loses the same
messages. Messages are opaque to it: the vehicle passes packed bytes going out and parsed
messages coming in.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass
from typing import Any

from mavplan.mavlink.radio import Arrivals


@dataclass(frozen=True)
class LinkFaults:
    drop: float = 0.0  # probability that a message is lost
    duplicate: float = 0.0  # probability that it arrives twice
    reorder: float = 0.0  # probability that it is held back and overtaken by the next one
    delay_ms: float = 0.0  # every message arrives this much later

    def __post_init__(self) -> None:
        for name in ("drop", "duplicate", "reorder"):
            p = getattr(self, name)
            if not (0.0 <= p <= 1.0):
                raise ValueError(f"--{name} must be a probability from 0 to 1, got {p}")
        if not (0.0 <= self.delay_ms < 60_000 and math.isfinite(self.delay_ms)):
            raise ValueError(f"--delay-ms must be 0 to 60000 ms, got {self.delay_ms}")

    @property
    def any(self) -> bool:
        return bool(self.drop or self.duplicate or self.reorder or self.delay_ms)


# A message held back for reordering goes out after the next one, or after this long.
REORDER_HOLD_S = 0.02


class FaultyChannel:
    """Messages in, (possibly fewer, more, later, reordered) messages out."""

    def __init__(self, faults: LinkFaults, rng: random.Random):
        self.faults = faults
        self.rng = rng
        self._queue = Arrivals()
        self._held: tuple[float, Any] | None = None
        self.dropped = self.duplicated = self.reordered = 0

    def push(self, item: Any, now: float) -> None:
        f = self.faults
        if not f.any:
            self._emit(item, now)
            return
        r = [self.rng.random() for _ in range(3)]
        if r[0] < f.drop:
            self.dropped += 1
            return
        copies = 2 if r[1] < f.duplicate else 1
        self.duplicated += copies - 1
        if self._held is None and r[2] < f.reorder:
            self._held = (now, item)
            self.reordered += 1
            if copies == 2:
                self._emit(item, now)
            return
        for _ in range(copies):
            self._emit(item, now)
        self._release_held(now)

    def _emit(self, item: Any, now: float) -> None:
        self._queue.push(now + self.faults.delay_ms / 1000.0, item)

    def _release_held(self, now: float) -> None:
        if self._held is not None:
            item = self._held[1]
            self._held = None
            self._emit(item, now)

    def due(self, now: float) -> list:
        """What has arrived by ``now``, in arrival order."""
        if self._held is not None and now - self._held[0] >= REORDER_HOLD_S:
            self._release_held(now)
        return self._queue.due(now)

    @property
    def next_due(self) -> float:
        times = [self._queue.next_at]
        if self._held is not None:
            times.append(self._held[0] + REORDER_HOLD_S)
        return min(times, default=math.inf)


__all__ = ["LinkFaults", "FaultyChannel"]
