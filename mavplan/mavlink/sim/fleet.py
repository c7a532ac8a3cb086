"""Several simulated vehicles on one clock, for fleets without SITL (`mavplan sim --vehicles N`),
and the simulated vehicle's answers to a ground station that holds it.

:class:`SimFleet` serves every vehicle from one loop; their simulation time is one clock,
(wall time since the fleet started) x speedup, so that their flights are simultaneous in
truth, as SITL's are only at speedup 1.

:class:`HoldingAutopilot` adds what a fleet's coordinator asks of a vehicle: ArduPilot's
MAV_CMD_DO_PAUSE_CONTINUE in AUTO (refused, "Failed to pause", while it holds at a waypoint,
as ArduCopter 4.6 refuses it; it brakes at its acceleration) and PX4's Hold (AUTO.LOITER: it
stops; MISSION goes on with the mission). ``late`` makes a vehicle fall behind its schedule:
seconds added to the hold at a mission item.
"""

from __future__ import annotations

import math
import select
import time
from dataclasses import replace

import numpy as np

from mavplan.dialect import MAV
from mavplan.mavlink.sim.endpoint import SimConfig, SimVehicle
from mavplan.mavlink.sim.flight import SimAutopilot


class HoldingAutopilot(SimAutopilot):
    def __init__(self, *args, late: dict[int, float] | None = None, **kw):
        super().__init__(*args, **kw)
        self.paused = False
        self.late = dict(late or {})

    def _command(self, cmd: int, p: list[float], now: float) -> int:
        if cmd != MAV.MAV_CMD_DO_PAUSE_CONTINUE:
            return super()._command(cmd, p, now)
        if self.flavour != "ardupilot" or self.cfg.plane:
            return MAV.MAV_RESULT_UNSUPPORTED
        if not (self.mission_running and self.mode == "AUTO"):
            return MAV.MAV_RESULT_FAILED
        if p[0] < 0.5:
            if self.hold_until is not None or self.paused:
                self._text("Failed to pause", MAV.MAV_SEVERITY_INFO)
                return MAV.MAV_RESULT_FAILED
            self.paused = True
            self._text("Paused mission")
        else:
            self.paused = False
            self._text("Resumed mission")
        return MAV.MAV_RESULT_ACCEPTED

    def _enter(self, mode: str, now: float) -> None:
        self.paused = False
        super()._enter(mode, now)

    def _step(self, dt: float, now: float) -> None:
        stopped = self.paused or (self.flavour == "px4" and self.mode == "LOITER" and self.mission_running)
        if stopped and self.armed and not self.landed:
            speed = float(np.hypot(*self.vel))
            if speed > 0:  # brake at the vehicle's acceleration, along its course
                new = max(speed - self.cfg.accel * dt, 0.0)
                self.pos = self.pos + self.vel / speed * (speed + new) / 2 * dt
                self.vel = self.vel / speed * new
            return
        super()._step(dt, now)

    def _reached(self, now: float, nav: bool = True, report: bool = True) -> None:
        items = self.mission_items()
        waypoint = self.current < len(items) and items[self.current].command == MAV.MAV_CMD_NAV_WAYPOINT
        extra = self.late.pop(self.current, 0.0) if waypoint else 0.0
        if extra > 0 and self.hold_until is None:
            self.hold_until = now + extra  # behind its schedule: held here a while longer first
            return
        super()._reached(now, nav, report)


def holding(vehicle: SimVehicle, late: dict[int, float] | None = None) -> SimVehicle:
    """``vehicle`` (with --fly) flying with a HoldingAutopilot in place of its own."""
    old = vehicle.autopilot
    if old is not None:
        vehicle.autopilot = HoldingAutopilot(old.flavour, old.store, old.home, old.sysid, old.cfg, late=late)
    return vehicle


def fleet_urls(first: str, n: int) -> list[str]:
    """``first`` and the next n - 1 ports after it (``udpin:127.0.0.1:14550`` -> 14551, ...)."""
    head, _, port = first.rpartition(":")
    if not port.isdigit() or not head:
        raise ValueError(f"{first}: ends in no port number to count on from")
    return [f"{head}:{int(port) + k}" for k in range(n)]


class SimFleet:
    """Simulated vehicles, one per (url, config), served from one loop on one clock."""

    def __init__(self, urls: list[str], configs: list[SimConfig], late: dict[int, dict[int, float]] | None = None):
        speedups = {c.speedup for c in configs}
        if len(speedups) != 1:
            raise ValueError("every vehicle of a simulated fleet runs at one speedup (one clock)")
        self.vehicles = [holding(SimVehicle(u, c), (late or {}).get(k)) for k, (u, c) in enumerate(zip(urls, configs))]
        t0 = time.monotonic()
        for v in self.vehicles:
            v._t0 = t0  # one clock for all
        self._stop = False
        self._thread = None

    def serve(self, duration: float | None = None) -> None:
        end = math.inf if duration is None else time.monotonic() + duration
        fds = [fd for v in self.vehicles for fd in v._fds]
        while not self._stop and time.monotonic() < end:
            for v in self.vehicles:
                v.step(0.0)
            select.select(fds, [], [], 0.005)

    def start(self) -> "SimFleet":
        import threading

        self._thread = threading.Thread(target=self.serve, name="mavplan-sim-fleet", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop = True
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        for v in self.vehicles:
            v.transport.close()

    def __enter__(self) -> "SimFleet":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


def fleet_configs(base: SimConfig, homes: list, first_sysid: int) -> list[SimConfig]:
    """One config per home: the base's, each with its own system id and home."""
    return [replace(base, sysid=first_sysid + k, home=h) for k, h in enumerate(homes)]


__all__ = ["SimFleet", "HoldingAutopilot", "holding", "fleet_urls", "fleet_configs"]
