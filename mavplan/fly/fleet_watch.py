"""The fleet's coordinator at run time: separation that rests on where the vehicles are, not on
clocks hoped to agree.

Every shared stretch has an order (mavplan.planning.fleet.schedule). The coordinator follows
each vehicle's progress along its route from its telemetry (mavplan.planning.fleet.progress),
and holds the second of a stretch at its gate for as long as the first has not left its own
run: ArduCopter is paused in AUTO (MAV_CMD_DO_PAUSE_CONTINUE 0, then 1), PX4 switched to Hold
(AUTO.LOITER) and back to the mission. The gate lies far enough before the stretch for the
vehicle to stop outside it from its speed (measured: benchmarks/fleet_calibrate.py), or at a
stop it sets off from, and outside every other stretch, so that a held vehicle is in nobody's
way. The mission's own holds keep the schedule when the vehicles keep to their timelines; the
coordinator catches what they do not.

ArduCopter refuses a pause while it holds at a waypoint ("Failed to pause"): the pause is then
sent the moment the vehicle sets off from it, when it stops within its setting-off distance
(Kinematics.setting_off_distance).
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field

import numpy as np

from mavplan.dialect import MAV
from mavplan.mavlink.results import MavlinkError
from mavplan.planning.fleet.progress import Progress

LOOKAHEAD_S = 0.3  # the pause is sent this long before the vehicle would reach its gate
SET_OFF_M = 0.15  # a vehicle this far past the gate it rested at has set off
RETRY_S = 0.3  # wall seconds between tries of a command the vehicle refused


@dataclass
class HoldEvent:
    vehicle: str
    held: bool  # True: held; False: let go
    t: float  # seconds since the fleet started (the ground's clock)
    s: float  # where on its route
    why: str


@dataclass
class _Vehicle:
    name: str
    progress: Progress
    session: object  # FlightSession
    s: float = 0.0
    speed: float = 0.0
    last_sample: object = None
    want_hold: bool = False
    held: bool = False
    busy: bool = False  # a command is being sent
    next_try: float = 0.0
    reasons: list[str] = field(default_factory=list)


class Coordinator:
    """Decides (``step``, in the fleet's thread) which vehicles to hold; each vehicle's own
    thread sends the commands (``tick``), since only it reads its link."""

    def __init__(self, plan, sessions: dict[str, object]):
        self.plan = plan
        self.frame = plan.scenario.frame
        self.vehicles = [_Vehicle(m.name, Progress(plan.routes[k]), sessions[m.name])
                         for k, m in enumerate(plan.members)]
        self.orders = plan.schedule.orders
        # gates the vehicle comes to rest at by itself (a hold, a corner, its first waypoint): it
        # is not paused on its way in, only if it sets off from there before its turn
        self.rests = [_rests_at(o, plan) for o in self.orders]
        self.events: list[HoldEvent] = []
        self.t0: float | None = None
        self.lock = threading.Lock()

    def started(self) -> None:
        self.t0 = time.monotonic()

    def _now(self) -> float:
        return time.monotonic() - (self.t0 if self.t0 is not None else time.monotonic())

    def step(self) -> None:
        """Read every vehicle's progress, and decide which must be held."""
        for v in self.vehicles:
            p = v.session.cmd.telemetry.position
            if p is None or p is v.last_sample:
                continue
            v.last_sample = p
            xy = self.frame.to_local(p.lat, p.lon)
            v.s = v.progress.update((float(xy[0]), float(xy[1]), max(float(p.alt_rel), 0.0)))
            v.speed = math.hypot(p.vx, p.vy)
        wanted: dict[int, list[str]] = {}
        for o, rests in zip(self.orders, self.rests):
            first, second = self.vehicles[o.first.vehicle], self.vehicles[o.second.vehicle]
            if first.s > o.first.s1 or second.s > o.second.s0:
                continue  # cleared, or (too late to hold) already in
            if rests:  # it stops at the gate by itself: paused as it sets off from there
                trigger = o.gate.s + SET_OFF_M
            else:
                trigger = o.gate.s - LOOKAHEAD_S * max(second.speed, 0.5)
            if second.s >= trigger:
                wanted.setdefault(o.second.vehicle, []).append(
                    f"{first.name} has not left the stretch near ({o.link.where_a[0]:.0f}, {o.link.where_a[1]:.0f})")
        with self.lock:
            for k, v in enumerate(self.vehicles):
                v.want_hold = k in wanted
                v.reasons = wanted.get(k, [])

    def tick_for(self, name: str):
        """The ``tick`` of vehicle ``name``'s follow loop: sends the hold or the release it needs."""
        v = next(x for x in self.vehicles if x.name == name)

        def tick(cmd, plan) -> None:
            with self.lock:
                want, reasons = v.want_hold, list(v.reasons)
            if want == v.held or time.monotonic() < v.next_try:
                return
            try:
                _hold(cmd, want)
            except MavlinkError as exc:
                v.next_try = time.monotonic() + RETRY_S
                if "refused" not in str(exc):
                    raise
                return
            v.held = want
            self.events.append(HoldEvent(name, want, round(self._now(), 2), round(v.s, 2),
                                         "; ".join(reasons) if want else "the stretch is clear"))
            v.session.say(("held: " + "; ".join(reasons)) if want else "let go: the stretch is clear")
        return tick


def _rests_at(order, plan) -> bool:
    """Whether the second vehicle of ``order`` comes to rest at its gate: a stop of its route, or
    a hold the schedule put there."""
    k = order.second.vehicle
    route = plan.routes[k]
    at = order.gate.s
    vertex = int(np.argmin(np.abs(route.s - at)))
    return order.gate.stop or any(abs(h - at) < 1e-6 for h in plan.members[k].holds) or \
        (abs(route.s[vertex] - at) < 1e-6 and bool(route.rest[vertex]))


def _hold(cmd, hold: bool) -> None:
    """Stop the mission where the vehicle is, or go on with it."""
    if cmd.flavour == "px4":
        cmd.set_mode("LOITER" if hold else "MISSION")
    else:
        cmd.command(MAV.MAV_CMD_DO_PAUSE_CONTINUE, 0.0 if hold else 1.0, retries=2)


def progress_of(coordinator: Coordinator) -> dict[str, float]:
    return {v.name: v.s for v in coordinator.vehicles}


__all__ = ["Coordinator", "HoldEvent", "progress_of"]
