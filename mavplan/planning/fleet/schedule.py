"""A schedule for a fleet: an order for every shared stretch, and the holds that keep it.

For every linked pair of runs (mavplan.planning.fleet.stretches) one vehicle passes first and
leaves its run, time buffers included, before the other enters its own; the second has a gate
to be held at. Vehicles are scheduled one after another in a priority order: each is held
(whole seconds, at the gate of the stretch in question) until it enters every stretch it
shares with those already scheduled after they have left it, or leaves it before they come.
Every priority order of up to ``ALL_ORDERS_UP_TO`` vehicles is tried (a few heuristic ones
beyond), and the one that ends soonest is kept. A stretch where neither order can be kept -
a vehicle standing at its start or its goal on another's route, no room to hold either - is a
:class:`NoSchedule` naming the pair and the place.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

from mavplan.errors import NoPathError
from mavplan.humanize import point
from mavplan.planning.fleet.route import Route, with_holds
from mavplan.planning.fleet.stretches import Gate, Link, Run, gate_before, merged_runs
from mavplan.planning.fleet.timeline import Timeline, timeline

ALL_ORDERS_UP_TO = 5
MAX_ROUNDS = 400


class NoSchedule(NoPathError):
    """No schedule keeps two vehicles apart (exit code 3)."""


@dataclass(frozen=True)
class Order:
    """The order chosen for one linked pair of runs: ``first`` leaves its run before ``second``
    enters its own, and ``second`` is held at ``gate`` until then if it must be."""

    link: Link
    first: Run
    second: Run
    gate: Gate


@dataclass
class Schedule:
    routes: list[Route]
    holds: list[dict[float, float]]  # per vehicle: arc length -> seconds held there (0: a stop only)
    timelines: list[Timeline]
    orders: list[Order]
    solo: list[float]  # each vehicle's end time flown on its own, without holds
    priority: tuple[int, ...]
    buffered: bool = True
    notes: list[str] = field(default_factory=list)

    @property
    def makespan(self) -> float:
        return max(t.end_time for t in self.timelines)

    @property
    def start_delays(self) -> list[float]:
        """Seconds each vehicle holds above its start before it sets off."""
        return [float(h.get(float(r.s[1]), 0.0)) for r, h in zip(self.routes, self.holds)]


class _Attempt:
    """One priority order being scheduled; fails with the link and why."""

    def __init__(self, routes: list[Route], links: list[Link], buffered: bool):
        self.routes, self.links, self.buffered = routes, links, buffered
        self.merged = [merged_runs(links, k) for k in range(len(routes))]
        self._gates: dict[tuple[int, float, float], Gate | None] = {}
        self._timelines: dict[tuple, Timeline] = {}

    def gate(self, run: Run) -> Gate | None:
        key = (run.vehicle, run.s0, run.s1)
        if key not in self._gates:
            self._gates[key] = gate_before(self.routes[run.vehicle], run, self.merged[run.vehicle])
        return self._gates[key]

    def timeline(self, k: int, holds: dict[float, float]) -> Timeline:
        key = (k, tuple(sorted(holds.items())))
        if key not in self._timelines:
            self._timelines[key] = timeline(with_holds(self.routes[k], holds))
        return self._timelines[key]

    def buffer(self, k: int, t: float) -> float:
        return self.routes[k].kin.buffer(t) if self.buffered and math.isfinite(t) else 0.0

    def run(self, priority: tuple[int, ...]) -> Schedule | tuple[Link, str]:
        n = len(self.routes)
        holds: list[dict[float, float]] = [{} for _ in range(n)]
        fixed: dict[int, Timeline] = {}
        orders: dict[int, Order] = {}
        for k in priority:
            mine = [li for li, L in enumerate(self.links) if k in (L.a.vehicle, L.b.vehicle)
                    and (L.b.vehicle if L.a.vehicle == k else L.a.vehicle) in fixed]
            for _ in range(MAX_ROUNDS):
                tl = self.timeline(k, holds[k])
                worst = None
                changed = False
                for li in mine:
                    L = self.links[li]
                    rk, rj = (L.a, L.b) if L.a.vehicle == k else (L.b, L.a)
                    j = rj.vehicle
                    k_in, k_out = tl.enter(rk.s0), tl.leave(rk.s1)
                    j_in, j_out = fixed[j].enter(rj.s0), fixed[j].leave(rj.s1)
                    gk, gj = self.gate(rk), self.gate(rj)
                    # j's timeline is settled: it can be second only where it needs no new stop
                    j_can_wait = gj is not None and (not gj.stop or gj.s in holds[j])
                    if j_can_wait and k_out + self.buffer(k, k_out) + self.buffer(j, j_in) <= j_in:
                        orders[li] = Order(L, rk, rj, gj)
                        continue
                    if gk is not None and j_out + self.buffer(j, j_out) + self.buffer(k, k_in) <= k_in:
                        orders[li] = Order(L, rj, rk, gk)
                        if gk.stop and gk.s not in holds[k]:
                            holds[k][gk.s] = 0.0
                            changed = True
                        continue
                    if worst is None or k_in < worst[0]:
                        worst = (k_in, li, rk, rj, j_out, gk)
                if changed:
                    continue
                if worst is None:
                    break
                k_in, li, rk, rj, j_out, gk = worst
                link = self.links[li]
                if gk is None:
                    return link, self._why(link, rk, rj, "cannot be held before it")
                if not math.isfinite(j_out):
                    return link, self._why(link, rk, rj, "would have to pass after the other has landed there")
                if not math.isfinite(k_in):
                    return link, self._why(link, rk, rj, "stands there at its start")
                need = j_out + self.buffer(rj.vehicle, j_out) + self.buffer(k, k_in) - k_in
                holds[k][gk.s] = holds[k].get(gk.s, 0.0) + max(math.ceil(need - 1e-9), 1)
            else:
                L = self.links[mine[0]]
                return L, "the holds did not settle"
            fixed[k] = self.timeline(k, holds[k])
        timelines = [fixed[k] for k in range(n)]
        solo = [self.timeline(k, {}).end_time for k in range(n)]
        return Schedule(self.routes, holds, timelines, [orders[li] for li in sorted(orders)], solo, priority,
                        self.buffered)

    def _why(self, link: Link, held: Run, other: Run, trouble: str) -> str:
        names = [self.routes[r.vehicle].name for r in (held, other)]
        facts = []
        for r, name in ((held, names[0]), (other, names[1])):
            route = self.routes[r.vehicle]
            if r.s0 <= 1e-9:
                facts.append(f"{name} stands there at its start")
            elif r.s1 >= route.length - 1e-9:
                facts.append(f"{name} ends its flight there")
            elif self.gate(r) is None:
                facts.append(f"{name} has no room to stop before it")
        detail = "; ".join(facts) if facts else f"{names[0]} {trouble}"
        return detail


def schedule_fleet(routes: list[Route], links: list[Link], buffered: bool = True) -> Schedule:
    """The schedule that ends soonest over the priority orders tried; raises NoSchedule with the
    pair and the place when none keeps every stretch."""
    attempt = _Attempt(routes, links, buffered)
    best: Schedule | None = None
    failure: tuple[Link, str] | None = None
    best_key = None
    for priority in _priorities(routes, attempt):
        got = attempt.run(priority)
        if isinstance(got, Schedule):
            # the soonest end, then the least held; to a tenth of a second, so that centimetres
            # of difference in where the vehicles stand do not change the order chosen
            key = (round(got.makespan, 1), round(sum(sum(h.values()) for h in got.holds), 1))
            if best is None or key < best_key:
                best, best_key = got, key
        elif failure is None:
            failure = got
    if best is not None:
        return best
    link, why = failure  # type: ignore[misc]
    a, b = routes[link.a.vehicle].name, routes[link.b.vehicle].name
    raise NoSchedule(f"no schedule keeps {a} and {b} apart near {point(link.where_a)}: their routes pass "
                     f"{link.distance:.2f} m apart there (at {point(link.where_a)} and {point(link.where_b)}), "
                     f"and {why}")


def _priorities(routes: list[Route], attempt: _Attempt) -> list[tuple[int, ...]]:
    n = len(routes)
    if n <= ALL_ORDERS_UP_TO:
        return list(itertools.permutations(range(n)))
    solo = [attempt.timeline(k, {}).end_time for k in range(n)]
    longest = tuple(sorted(range(n), key=lambda k: -solo[k]))
    return [longest, longest[::-1], tuple(range(n)), tuple(reversed(range(n)))]


__all__ = ["Schedule", "Order", "NoSchedule", "schedule_fleet"]
