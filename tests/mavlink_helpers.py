"""Shared helpers for the MAVLink tests: free ports, a simulated vehicle in a thread, the paper mission."""

from __future__ import annotations

import contextlib
import socket
import subprocess
import sys
import time
from typing import Iterator

from mavplan.mavlink.link import Link, connect
from mavplan.mavlink.sim import SimConfig, SimVehicle
from mavplan.dialect import MAV
from mavplan.mission.builder import build_mission
from mavplan.mission.model import Mission, MissionItem
from mavplan.mission.options import MissionOptions

FAST_BOOT = 0.0  # the tests that are not about ArduPilot's boot-time NO_SPACE skip it


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def free_tcp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def running_sim(config: SimConfig | None = None, **kw) -> Iterator[tuple[SimVehicle, str]]:
    """A simulated vehicle serving in a thread; yields it and the URL a ground station connects to."""
    port = free_udp_port()
    cfg = config or SimConfig(boot_not_ready_s=FAST_BOOT, **kw)
    sim = SimVehicle(f"udpin:127.0.0.1:{port}", cfg).start()
    try:
        yield sim, f"udpout:127.0.0.1:{port}"
    finally:
        sim.stop()


@contextlib.contextmanager
def vehicle_link(url: str, wait: float = 5.0, **kw) -> Iterator[Link]:
    link = connect(url, **kw)
    try:
        link.wait_vehicle(wait)
        yield link
    finally:
        link.close()


@contextlib.contextmanager
def autopilot_link(url: str, flavour: str, wait: float) -> Iterator[Link]:
    """A link to a real autopilot's vehicle, which must say it is ``flavour``'s."""
    with vehicle_link(url, wait=wait) as link:
        assert link.vehicle.flavour == flavour
        yield link


@contextlib.contextmanager
def sim_processes(*common) -> Iterator:
    """Start `mavplan sim` processes (each with ``common`` arguments first) and stop them all after."""
    started: list = []

    def start(*args):
        s = SimProcess(*common, *args)
        started.append(s)
        return s

    try:
        yield start
    finally:
        for s in started:
            s.stop()


def paper_mission(autopilot: str = "ardupilot", query: int = 0) -> Mission:
    """The paper scenario's straight-line-free mission for one query, planned with the visibility graph."""
    import dataclasses

    from mavplan.planning.pipeline import plan_scenario
    from mavplan.scenario.files import load_scenario
    from mavplan.world.free_space import World

    scenario = load_scenario(None)
    scenario = dataclasses.replace(scenario, vehicle=dataclasses.replace(scenario.vehicle, autopilot=autopilot),
                                   rally=((50.0, 5.0), (95.0, 95.0)))
    world = World.from_scenario(scenario)
    result = plan_scenario(scenario, world, "visibility", queries=[query])[0]
    return build_mission(scenario, result.smoothed, MissionOptions(), world=world)


class SimProcess:
    """`mavplan sim` in its own process on a free UDP port (the way a user runs it)."""

    def __init__(self, *args):
        self.port = free_udp_port()
        self.proc = subprocess.Popen([sys.executable, "-m", "mavplan", "sim", "--listen",
                                      f"udpin:127.0.0.1:{self.port}", *map(str, args)],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(0.2)
        if self.proc.poll() is not None:
            raise AssertionError(self.proc.stderr.read())

    @property
    def url(self) -> str:
        return f"udpout:127.0.0.1:{self.port}"

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
        self.proc.wait(timeout=10)


def query_start_home(query: int = 0, scenario=None) -> str:
    """A query's start (default: the paper scenario's) as LAT,LON,ALT, for --home."""
    from mavplan.fly.flight_plan import start_as_home
    from mavplan.scenario.files import load_scenario

    scenario = scenario or load_scenario(None)
    return start_as_home(scenario, scenario.queries[query])


def check_plan_round_trip(link, autopilot: str, tmp_path):
    """The paper plan uploads (verified: every list's items counted, its upload and verify
    timed), and a download written to a .plan and read again holds the same mission, fence and
    rally points. Returns the mission sent."""
    from mavplan.formats.qgc_plan import read_plan, write_plan
    from mavplan.mavlink import operations as ops
    from mavplan.mavlink.verify import compare
    from mavplan.mission.model import FENCE, MISSION, RALLY

    mission = paper_mission(autopilot)
    results = ops.upload(link, mission)
    assert [r.ok for r in results] == [True, True, True], [r.error for r in results]
    assert [r.items for r in results] == [len(mission.mission), len(mission.fence), len(mission.rally)]
    assert all(r.verify_s is not None and r.elapsed_s > 0 for r in results)
    held, downs = ops.download(link)
    assert all(d.ok for d in downs)
    write_plan(held, tmp_path / "held.plan")
    again = read_plan(tmp_path / "held.plan")
    for mtype in (MISSION, FENCE, RALLY):
        assert compare(mission.items(mtype), again.items(mtype), autopilot, mission_type=mtype) is None
    return mission


def check_clear_every_list(link, autopilot: str) -> None:
    """After a clear, a download finds no mission items (but ArduPilot's home), fence or rally points."""
    from mavplan.mavlink import operations as ops

    assert all(r.ok for r in ops.upload(link, paper_mission(autopilot)))
    assert all(r.ok for r in ops.clear(link))
    held, _ = ops.download(link)
    assert held.planned_items() == [] and held.fence == [] and held.rally == []


def wps(n: int, lat0: float = -35.3630) -> list[MissionItem]:
    return [MissionItem(0, MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV.MAV_CMD_NAV_WAYPOINT, x=lat0 + i * 1e-6,
                        y=149.1652, z=20.0) for i in range(n)]


def big_mission(autopilot: str, n: int) -> Mission:
    base = paper_mission(autopilot)
    wps = [MissionItem(0, MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV.MAV_CMD_NAV_WAYPOINT, x=-35.3630 + i * 1e-6,
                       y=149.1652, z=20.0) for i in range(n)]
    return Mission.assemble(autopilot, base.home, wps)


def one_error_line(err: str) -> str:
    lines = [ln for ln in err.strip().splitlines() if ln.startswith("mavplan: error")]
    assert len(lines) == 1, err
    assert "Traceback" not in err and "internal error" not in err
    return lines[0]
