"""How long mavplan waits for a vehicle and how often it tries again, and the round trip that
decides when to send again early (see :mod:`mavplan.mavlink.transfer` for the reasons)."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Timing:
    """How long mavplan waits, and how often it tries again (see the module docstring)."""

    timeout_s: float = 1.5
    retries: int = 5
    first_retry_s: float = 0.25
    min_retry_s: float = 0.005
    boot_grace_s: float = 5.0

    def __post_init__(self) -> None:
        if not (self.timeout_s > 0 and math.isfinite(self.timeout_s)):
            raise ValueError(f"timeout must be a positive number of seconds, got {self.timeout_s}")
        if self.retries < 0:
            raise ValueError(f"retries must be 0 or more, got {self.retries}")


class RoundTrip:
    """Smoothed round-trip time and its variance (RFC 6298). One per link: every transfer on
    it starts from what the previous ones measured."""

    def __init__(self) -> None:
        self.srtt: float | None = None
        self.rttvar = 0.0

    def sample(self, rtt: float) -> None:
        if self.srtt is None:
            self.srtt, self.rttvar = rtt, rtt / 2
        else:
            self.rttvar = 0.75 * self.rttvar + 0.25 * abs(self.srtt - rtt)
            self.srtt = 0.875 * self.srtt + 0.125 * rtt


class RetryTimer:
    """When to re-send early: four round trips (at least ``min_retry_s``), or ``first_retry_s``
    before any round trip has been timed."""

    def __init__(self, timing: Timing, rtt: RoundTrip | None = None):
        self.timing = timing
        self.rtt = rtt or RoundTrip()

    @property
    def srtt(self) -> float | None:
        return self.rtt.srtt

    def sample(self, rtt: float) -> None:
        self.rtt.sample(rtt)

    def first_interval(self) -> float:
        t, srtt = self.timing, self.rtt.srtt
        if srtt is None:
            return min(t.first_retry_s, t.timeout_s)
        rto = max(4 * srtt, srtt + 4 * self.rtt.rttvar)
        return min(max(rto, t.min_retry_s), t.first_retry_s, t.timeout_s)


__all__ = ["Timing", "RoundTrip", "RetryTimer"]
