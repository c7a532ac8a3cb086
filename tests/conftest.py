"""Fixtures shared by several test files: real autopilots started once per session."""

from __future__ import annotations

import pytest

from sitl_support import start_ardupilot, start_px4

# Tests that fly or talk to a real autopilot: marked `sitl`, so that everyday work can leave them
# out (`pytest -m "not sitl"`); CI runs them all. A test elsewhere that starts SITL marks itself.
SITL_MODULES = {"test_fly_px4_sitl.py", "test_fly_sitl.py", "test_mavlink_px4.py", "test_mavlink_sitl.py",
                "test_plane_sitl.py", "test_fleet_sitl.py", "test_survey_sitl.py",
                "test_mavlink_ftp_sitl.py"}
SITL_FIXTURES = {"arducopter", "px4"}


# Without them the suite is CPU-bound and spends much of its time waiting on simulated flights:
# `pytest -m "not sitl"` runs it on two workers (pytest-xdist, from the test extra) unless told
# otherwise (-n, -p no:xdist). With real autopilots in the run it stays in one process: their
# lockstep simulations must not share the cores with other tests.
FAST_RUN_WORKERS = 3


@pytest.hookimpl(tryfirst=True)
def pytest_cmdline_main(config):
    if hasattr(config, "workerinput") or not config.pluginmanager.hasplugin("xdist"):
        return
    marks = " ".join(str(config.getoption("markexpr", "") or "").replace("'", " ").replace('"', " ").split())
    if marks == "not sitl" and not config.getoption("numprocesses", None) and not config.getoption("usepdb", False):
        config.option.numprocesses = FAST_RUN_WORKERS
        config.option.dist = "loadfile"  # a file's tests on one worker: module fixtures and tallies stay whole


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.path.name in SITL_MODULES or SITL_FIXTURES & set(getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.sitl)


@pytest.fixture(scope="session")
def arducopter():
    """ArduCopter 4.6 SITL at speedup 10, started once for the session (skips where none is configured)."""
    sitl = start_ardupilot("copter", speedup=10)
    yield sitl
    sitl.stop()


@pytest.fixture(scope="session")
def px4():
    """PX4 1.15 SITL (SIH quadrotor) at speedup 10, started once for the session."""
    sitl = start_px4(speedup=10)
    yield sitl
    sitl.stop()
