"""Flying a fleet: every vehicle on its own link, each step done for all of them before the
next, and the coordinator (mavplan.fly.fleet_watch) holding vehicles at run time.

1. every link's vehicle is found; two that answer with one system id are refused (each needs
   its own: ArduPilot's SYSID_THISMAV, PX4's MAV_SYS_ID), and a member whose ``sysid`` the
   scenario gives must answer with it;
2. every vehicle is made ready (streams, parameters, until it can arm), in parallel;
3. the fleet is planned from where they stand (mavplan.fly.fleet_plan): their flights, the
   schedule, the holds in their missions;
4. every mission is uploaded and verified;
5. all are started together (each in its own thread, released at once), and followed to their
   ends while the coordinator holds any that would enter a shared stretch before the vehicle
   ahead of it there has left it.

Positions are also recorded on the ground's clock as they arrive, so that the report can put
the tracks side by side whatever the vehicles' own clocks do (SITL at speedup above 1 runs
each instance on its own simulated clock).

The Python API a SITL test script uses::

    from mavplan.fly.fleet import FleetOptions, fly_fleet
    from mavplan.fly.fleet_report import fleet_report, write_fleet_report
    links = {name: connect(url) for name, url in urls.items()}
    result = fly_fleet(links, scenario, FleetOptions(planner="visibility"))
    report = fleet_report(result, scenario)
    assert report["ok"], report["pairs"]
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable

from mavplan.errors import MavplanError
from mavplan.fly.runner import FlightResult, FlyOptions
from mavplan.mavlink.results import MavlinkError
from mavplan.mavlink.transfer import Timing
from mavplan.mission.options import MissionOptions

# Followed closely: where each vehicle is on its route, and which mission item it is at.
FLEET_RATES = {33: 10.0, 42: 10.0}  # GLOBAL_POSITION_INT, MISSION_CURRENT (Hz of vehicle time)


@dataclass
class FleetOptions:
    planner: str = "prm"
    mission: MissionOptions = field(default_factory=MissionOptions)
    margin: float | None = None
    corner_hold_s: float | None = None
    seed: int = 0
    params: dict | None = None
    timing: Timing = field(default_factory=Timing)
    ready_timeout_s: float = 300.0
    restore_params: bool = False


@dataclass
class FleetResult:
    plan: Any = None  # FleetPlan
    results: dict[str, FlightResult] = field(default_factory=dict)
    events: list = field(default_factory=list)  # HoldEvents of the coordinator
    ground: dict[str, list[tuple[float, Any]]] = field(default_factory=dict)  # name -> (ground s, Sample)
    started_at: float | None = None  # ground clock (time.monotonic) when the fleet was started
    ended_at: float | None = None
    error: str | None = None
    exit_code: int = 0

    @property
    def flown(self) -> bool:
        return self.error is None and all(r.ok for r in self.results.values())


class _Ground:
    """Records a vehicle's GLOBAL_POSITION_INT on the ground's clock (a link observer)."""

    def __init__(self, system: int, out: list):
        self.system, self.out = system, out

    def __call__(self, msg, now: float) -> None:
        if msg.get_type() == "GLOBAL_POSITION_INT" and msg.get_srcSystem() == self.system:
            from mavplan.mavlink.control import Sample

            self.out.append((now, Sample(msg.time_boot_ms / 1000.0, msg.lat / 1e7, msg.lon / 1e7, msg.alt / 1000.0,
                                         msg.relative_alt / 1000.0, msg.vx / 100.0, msg.vy / 100.0)))


def check_system_ids(links: dict[str, Any], scenario) -> None:
    """Each link's vehicle answers with a system id of its own, and with the member's ``sysid``
    where the scenario gives one."""
    seen: dict[int, str] = {}
    for member in scenario.fleet:
        link = links[member.name]
        v = link.vehicle
        if member.sysid is not None and v.system != member.sysid:
            raise MavplanError(f"{scenario.file}: {member.source}.sysid: {member.name} on {link.url} answers as system "
                               f"{v.system}, not {member.sysid}: {_how_to_set(v.flavour, member.sysid)}")
        if v.system in seen:
            other = seen[v.system]
            raise MavplanError(f"{other} ({links[other].url}) and {member.name} ({link.url}) both answer as system "
                               f"{v.system}: every vehicle of a fleet needs its own system id; "
                               f"{_how_to_set(v.flavour, None)}")
        seen[v.system] = member.name


def _how_to_set(flavour: str, sysid: int | None) -> str:
    n = sysid if sysid is not None else "N"
    if flavour == "px4":
        return f"set MAV_SYS_ID to {n} on it (PX4 SITL: its instance -i sets it to the instance plus one)"
    return f"set SYSID_THISMAV to {n} on it (ArduPilot SITL: --sysid {n}) and restart it"


def _parallel(names: list[str], work: Callable[[str], None]) -> dict[str, BaseException]:
    """``work(name)`` for every name at once, each in a thread; the exceptions they raised."""
    errors: dict[str, BaseException] = {}

    def run(name: str) -> None:
        try:
            work(name)
        except BaseException as exc:  # noqa: BLE001 - handed back to the fleet's thread
            errors[name] = exc

    threads = [threading.Thread(target=run, args=(n,), name=f"mavplan-fleet-{n}", daemon=True) for n in names]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    return errors


def fly_fleet(links: dict[str, Any], scenario, options: FleetOptions = FleetOptions(),
              progress: Callable[[str], None] | None = None) -> FleetResult:
    """Ready, plan, upload, start together and follow every member on ``links`` (name -> Link
    whose vehicle has been found); the result of each flight, the coordinator's holds and the
    positions on the ground's clock."""
    from mavplan.fly.fleet_plan import plan_fleet, timeout_for
    from mavplan.fly.fleet_watch import Coordinator
    from mavplan.fly.session import FlightSession
    from mavplan.scenario.fleet import member_scenario

    say = progress or (lambda text: None)
    check_system_ids(links, scenario)
    names = [m.name for m in scenario.fleet]
    out = FleetResult(ground={n: [] for n in names})
    sessions: dict[str, FlightSession] = {}
    recorders = {}
    for m in scenario.fleet:
        fly_options = FlyOptions(planner=options.planner, queries=list(m.queries), mission=options.mission,
                                 margin=options.margin, corner_hold_s=options.corner_hold_s,
                                 ready_timeout_s=options.ready_timeout_s, timing=options.timing, seed=options.seed,
                                 params=options.params, restore_params=options.restore_params)
        sessions[m.name] = FlightSession(links[m.name], member_scenario(scenario, m), fly_options,
                                         lambda text, n=m.name: say(f"{n}: {text}"))
        recorders[m.name] = _Ground(links[m.name].vehicle.system, out.ground[m.name])
        links[m.name].observers.append(recorders[m.name])
    try:
        positions: dict[str, Any] = {}

        def prepare(name: str) -> None:
            positions[name] = sessions[name].prepare(FLEET_RATES)

        if _stopped(out, sessions, _parallel(names, prepare)):
            return out
        say(f"every vehicle can arm: planning the fleet of {len(names)}")
        plan = plan_fleet(scenario, options.planner, positions, {n: s.autopilot for n, s in sessions.items()},
                          options.mission, options.margin, options.corner_hold_s, options.seed, options.params)
        out.plan = plan
        for m in plan.members:
            sessions[m.name].result.plan = m.flight
            sessions[m.name].tell_plan(m.flight)
        if _stopped(out, sessions, _parallel(names, lambda n: sessions[n].upload(plan.member(n).flight))):
            return out
        coordinator = Coordinator(plan, sessions)
        out.events = coordinator.events
        go = threading.Barrier(len(names))

        def flight(name: str) -> None:
            s = sessions[name]
            k = names.index(name)
            try:
                go.wait(timeout=60)
                s.start()
                s.follow(timeout_for(plan, k), coordinator.tick_for(name))
            except MavlinkError as exc:
                s.failed(exc)

        say("starting every vehicle")
        out.started_at = time.monotonic()
        coordinator.started()
        threads = [threading.Thread(target=flight, args=(n,), name=f"mavplan-fleet-{n}", daemon=True) for n in names]
        for th in threads:
            th.start()
        while any(th.is_alive() for th in threads):
            coordinator.step()
            time.sleep(0.05)
        out.ended_at = time.monotonic()
        failed = next((s.result for s in sessions.values() if not s.result.ok), None)
        if failed is not None:
            out.exit_code = failed.exit_code
            out.error = failed.error
    finally:
        for name, s in sessions.items():
            out.results[name] = s.finish()
            if recorders[name] in links[name].observers:
                links[name].observers.remove(recorders[name])
    return out


def _stopped(out: FleetResult, sessions: dict, errors: dict[str, BaseException]) -> bool:
    """Whether a step failed for some vehicle: the fleet stops there (nothing has flown yet)."""
    if not errors:
        return False
    name, exc = next(iter(errors.items()))
    if not isinstance(exc, MavlinkError):
        raise exc
    for n, e in errors.items():
        sessions[n].failed(e)
    out.error = f"{name}: {exc}"
    out.exit_code = exc.exit_code
    return True


__all__ = ["FleetOptions", "FleetResult", "fly_fleet", "check_system_ids", "FLEET_RATES"]
