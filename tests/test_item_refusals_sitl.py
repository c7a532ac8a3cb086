"""Broken items sent to real autopilots with mavplan's checks off (tests/item_refusals.py): what
ArduCopter 4.6.2 SITL and PX4 1.15.4 SIH answer is what the docs' table records, and the simulated
vehicle answers the same; with the checks on, `mavplan upload` refuses such a file before
MISSION_COUNT and the vehicle keeps its mission."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest

from mavplan.mavlink import operations as ops
from mavplan.mavlink.sim import SimConfig
from mavplan.mavlink.transfer import Timing
from mavplan.mission.model import MISSION, Mission

import item_refusals as cases
from mavlink_helpers import running_sim, vehicle_link
from sitl_support import start_ardupilot
from test_item_checks import small_mission, with_cell


def _warm(link, autopilot: str) -> None:
    """Past ArduPilot's boot-time NO_SPACE, and PX4 in MISSION_ITEM_INT mode."""
    assert ops.upload(link, Mission.assemble(autopilot, cases.HOME, [cases._wp(0)]), [MISSION])[0].ok


def _compare(autopilot: str, real: dict[str, str]) -> None:
    with running_sim(SimConfig(autopilot=autopilot, boot_not_ready_s=0, speedup=10)) as (sim, url), \
            vehicle_link(url) as link:
        simulated = cases.answers(link)
    differences = [f"{name}: {autopilot} answered {answer}, the record says {cases.MEASURED[autopilot][name]}, "
                   f"the sim {simulated[name]}" for name, answer in real.items()
                   if not answer == cases.MEASURED[autopilot][name] == simulated[name]]
    assert not differences, differences


def test_arducopter_answers_broken_items_as_recorded_and_as_the_sim(arducopter):
    with vehicle_link(arducopter.url, wait=20) as link:
        _warm(link, "ardupilot")
        real = cases.answers(link)
    _compare("ardupilot", real)


def test_px4_answers_broken_items_as_recorded_and_as_the_sim(px4):
    with vehicle_link(px4.url, wait=30) as link:
        _warm(link, "px4")
        real = cases.answers(link)
    _compare("px4", real)


@pytest.mark.parametrize("name", [c.name for c in cases.CASES if c.stops_ardupilot])
def test_arducopter_sitl_stops_at_what_the_checks_refuse(name):
    """A NaN fence vertex count or rally altitude aborts ArduCopter 4.6.2 SITL (a floating-point
    exception); the sim goes silent as it does. Each on its own SITL."""
    case = next(c for c in cases.CASES if c.name == name)
    sitl = start_ardupilot("copter", speedup=10)
    try:
        with vehicle_link(sitl.url, wait=20) as link:
            _warm(link, "ardupilot")
            end = time.monotonic() + 0.5
            while time.monotonic() < end:
                link.receive(0.1)
            assert cases.outcome(link, case, Timing(timeout_s=0.5, retries=2)) == "LINK_LOST"
        sitl.process.wait(timeout=10)
        assert sitl.process.returncode != 0
    finally:
        sitl.stop()


def test_upload_refuses_what_arducopter_would_and_its_mission_stays(arducopter, tmp_path):
    path = tmp_path / "m.waypoints"
    from mavplan.formats.waypoints import dumps_waypoints

    good = small_mission()
    with vehicle_link(arducopter.url, wait=20) as link:
        _warm(link, "ardupilot")
        assert ops.upload(link, good, [MISSION])[0].ok
    path.write_text(with_cell(dumps_waypoints(good), 4, 2, "1"))  # MAV_FRAME_LOCAL_NED on a NAV_WAYPOINT
    r = subprocess.run([sys.executable, "-m", "mavplan", "upload", str(path), "--connect", arducopter.url],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert r.stderr.splitlines()[-1] == (f"mavplan: error: {path}: line 4: frame: 1 (MAV_FRAME_LOCAL_NED): ArduPilot "
                                         "answers MAV_MISSION_UNSUPPORTED_FRAME for this in a MAV_CMD_NAV_WAYPOINT item")
    with vehicle_link(arducopter.url, wait=20) as link:
        held, _ = ops.download(link, [MISSION])
    assert [it.command for it in held.mission[1:]] == [it.command for it in good.mission[1:]]
