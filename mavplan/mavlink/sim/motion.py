"""The simulated vehicle's kinematics: a copter that flies straight legs with limited
acceleration and stops where asked, a plane at constant airspeed with a minimum turn radius,
climbs and descents, a loiter circle. A test double's motion, not a flight model."""

from __future__ import annotations

import math

import numpy as np

from mavplan.dialect import MAV


class VehicleMotion:
    """Moves the vehicle (``pos``, ``vel``, ``heading``, ``alt``, ``speed``; ``cfg``: its
    FlightConfig; ``frame``: the local frame round home) one time step at a time."""

    def _xy(self, it) -> np.ndarray:
        """An item's place in local metres (kept: the vehicle asks at every step)."""
        cache = self.__dict__.setdefault("_xy_cache", {})
        key = (it.x, it.y)
        if key not in cache:
            cache[key] = np.asarray(self.frame.to_local(it.x, it.y), float).reshape(2)
        return cache[key].copy()

    def _alt_towards(self, it, dt: float) -> None:
        target = it.z if it.frame not in (MAV.MAV_FRAME_GLOBAL, MAV.MAV_FRAME_GLOBAL_INT) else it.z - self.home.alt
        step = (self.cfg.climb if target > self.alt else self.cfg.descend * 2) * dt
        self.alt += max(-step, min(step, target - self.alt))

    def _move_copter(self, target: np.ndarray, dt: float, stop: bool) -> bool:
        d = target - self.pos
        dist = float(np.hypot(*d))
        if dist <= self.cfg.accept_m and (not stop or np.hypot(*self.vel) < 0.3):
            if stop:
                self.pos, self.vel = target.copy(), np.zeros(2)
            return True
        u = d / max(dist, 1e-9)
        speed = float(np.hypot(*self.vel))
        want = self.speed if not stop else min(self.speed, math.sqrt(2 * self.cfg.accel * dist))
        new = min(want, speed + self.cfg.accel * dt) if want > speed else max(want, speed - self.cfg.accel * dt)
        self.vel = u * new
        move = min(dist, new * dt)
        self.pos = self.pos + u * move
        return False

    def _move_plane(self, target: np.ndarray, dt: float) -> bool:
        r = self.cfg.turn_radius
        d = target - self.pos
        dist = float(np.hypot(*d))
        want = math.atan2(d[1], d[0])
        err = (want - self.heading + math.pi) % (2 * math.pi) - math.pi
        rate = self.speed / r
        self.heading += max(-rate * dt, min(rate * dt, err))
        self.vel = self.speed * np.array([math.cos(self.heading), math.sin(self.heading)])
        self.pos = self.pos + self.vel * dt
        return dist <= max(2.0 * self.speed * dt, 0.1 * r, 5.0)

    def _loiter(self, centre: np.ndarray, dt: float) -> None:
        r = self.cfg.turn_radius
        rel = self.pos - centre
        ang = math.atan2(rel[1], rel[0]) + self.speed / r * dt
        self.pos = centre + r * np.array([math.cos(ang), math.sin(ang)])
        self.heading = ang + math.pi / 2


__all__ = ["VehicleMotion"]
