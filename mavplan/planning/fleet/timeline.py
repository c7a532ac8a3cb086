"""When a fleet member is where on its route: the speed profile it flies between stops (up to
each segment's speed and down again at the route's acceleration, as a copter flies stop to
stop), the climbs and descents at their rates, and the time it rests at each stop.

A :class:`Timeline` is the non-decreasing curve (t, s) from the fleet's start; before it the
vehicle stands at s = 0 and after its end at the route's last point. It answers when the
vehicle first reaches an arc length (``enter``) and when it is last at or before one
(``leave``), and where it is at any time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mavplan.planning.fleet.route import Route

STEP_M = 0.2  # the profile's resolution along horizontal runs


@dataclass
class Timeline:
    route: Route
    t: np.ndarray  # non-decreasing, from 0
    s: np.ndarray  # non-decreasing arc length at each t

    @property
    def end_time(self) -> float:
        """When the vehicle's mission is over (landed and disarmed, or at its last hover)."""
        return float(self.t[-1])

    def enter(self, s0: float) -> float:
        """The first time the vehicle is at ``s0`` or beyond; -inf where that is its start."""
        if s0 <= 1e-9:
            return -np.inf
        k = int(np.searchsorted(self.s, s0, side="left"))  # the first point at s0 or beyond
        if k >= len(self.s):
            return np.inf
        return self._between(k - 1, k, s0)

    def leave(self, s1: float) -> float:
        """The last time the vehicle is at ``s1`` or before it; inf where it ends there."""
        k = int(np.searchsorted(self.s, s1, side="right"))  # the first point beyond s1
        if k >= len(self.s):
            return np.inf
        return self._between(k - 1, k, s1)

    def _between(self, a: int, b: int, at: float) -> float:
        """The time at arc length ``at`` between points a and b (a holds the last time before)."""
        if a < 0 or self.s[b] - self.s[a] <= 1e-12:
            return float(self.t[b])
        f = (at - self.s[a]) / (self.s[b] - self.s[a])
        return float(self.t[a] + f * (self.t[b] - self.t[a]))

    def s_at(self, times: np.ndarray) -> np.ndarray:
        return np.interp(np.asarray(times, float), self.t, self.s)

    def positions(self, times: np.ndarray) -> np.ndarray:
        """(x, y, z) at ``times`` (before the start at home on the ground, after the end at the last point)."""
        return self.route.at(self.s_at(times))


def timeline(route: Route) -> Timeline:
    """The predicted timeline of ``route`` from the fleet's start."""
    kin = route.kin
    ts, ss = [0.0], [0.0]
    t = 0.0

    def rest_at(k: int) -> None:
        nonlocal t
        if route.dwell[k] > 0:
            t += float(route.dwell[k])
            ts.append(t)
            ss.append(float(route.s[k]))

    rest_at(0)
    n = len(route.points)
    i = 0
    while i < n - 1:
        if route.vertical[i]:
            length = route.s[i + 1] - route.s[i]
            t += float(length / max(route.speed[i], 1e-3))
            ts.append(t)
            ss.append(float(route.s[i + 1]))
            i += 1
            if route.rest[i]:
                rest_at(i)
            continue
        j = i + 1  # the run from rest at i to the next rest (or vertical segment) at j
        while j < n - 1 and not route.rest[j] and not route.vertical[j]:
            j += 1
        speeds = route.speed[i:j]
        run_t, run_s = _profile(route.s[i:j + 1], speeds, kin.effective_accel(float(speeds.max())))
        ts.extend((t + run_t[1:]).tolist())
        ss.extend(run_s[1:].tolist())
        t += float(run_t[-1])
        i = j
        rest_at(i)
    return Timeline(route, np.asarray(ts), np.asarray(ss))


def _profile(knots: np.ndarray, speeds: np.ndarray, accel: float) -> tuple[np.ndarray, np.ndarray]:
    """Times and arc lengths of a run from rest to rest through ``knots`` (the arc lengths of its
    vertices), each segment at most at its speed, speeding up and slowing down at ``accel``:
    v(s)^2 = min over s' of (cap(s')^2 + 2 a |s - s'|), from both ends (vectorised as running
    minima)."""
    a, b = float(knots[0]), float(knots[-1])
    if b - a <= 1e-9:
        return np.zeros(1), np.array([a])
    n = max(int(np.ceil((b - a) / STEP_M)), 2)
    s = np.linspace(a, b, n + 1)
    k = np.clip(np.searchsorted(knots, s, side="right") - 1, 0, len(speeds) - 1)
    cap2 = speeds[k] ** 2
    cap2[0] = cap2[-1] = 0.0
    rel = s - a
    forward = 2 * accel * rel + np.minimum.accumulate(cap2 - 2 * accel * rel)
    rev = (b - s)[::-1]
    backward = (2 * accel * rev + np.minimum.accumulate(cap2[::-1] - 2 * accel * rev))[::-1]
    v = np.sqrt(np.clip(np.minimum(forward, backward), 0.0, None))
    mean = np.maximum((v[1:] + v[:-1]) / 2, 1e-3)
    dt = np.diff(s) / mean
    return np.concatenate([[0.0], np.cumsum(dt)]), s


__all__ = ["Timeline", "timeline", "STEP_M"]
