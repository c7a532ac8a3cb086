"""Fixtures shared by several test files: real autopilots started once per session."""

from __future__ import annotations

import os
import sys

import pytest

from sitl_support import start_ardupilot, start_px4


def keep_bytecode() -> None:
    """Where PYTHONDONTWRITEBYTECODE is set, the test run still keeps the bytecode it compiles
    (mavplan's modules beside their sources, pytest's rewritten test modules), in __pycache__ as
    Python does by default (.gitignore'd). Otherwise each worker, and each `mavplan` process a
    test starts, compiles every module again on every run: 5 s of each worker's collection."""
    if sys.dont_write_bytecode or os.environ.get("PYTHONDONTWRITEBYTECODE"):
        sys.dont_write_bytecode = False
        os.environ.pop("PYTHONDONTWRITEBYTECODE", None)


keep_bytecode()


def collect_less_often() -> None:
    """The test processes collect cycles as mavplan's own processes do (mavplan.cli: every
    10 000 allocations, not every 700): a worker keeps every module, fixture and map it loaded
    until it ends, and each full collection walks them all (9 s of the fast subset's CPU)."""
    import gc

    from mavplan.cli import GC_THRESHOLDS, PYTHON_GC_THRESHOLDS

    if gc.get_threshold() == PYTHON_GC_THRESHOLDS:
        gc.set_threshold(*GC_THRESHOLDS)


collect_less_often()

# Tests that fly or talk to a real autopilot: marked `sitl`, so that everyday work can leave them
# out (`pytest -m "not sitl"`); CI runs them all. A test elsewhere that starts SITL marks itself.
SITL_MODULES = {"test_fly_px4_sitl.py", "test_fly_sitl.py", "test_mavlink_px4.py", "test_mavlink_sitl.py",
                "test_plane_sitl.py", "test_fleet_sitl.py", "test_survey_sitl.py",
                "test_mavlink_ftp_sitl.py"}
SITL_FIXTURES = {"arducopter", "px4"}


# Without them the suite is CPU-bound, with some files waiting on simulated links and flights:
# `pytest -m "not sitl"` runs it on three workers (pytest-xdist, from the test extra) unless told
# otherwise (-n, -p no:xdist). Each file is one unit of work (its module fixtures and tallies
# stay whole), except that the files which mostly wait on simulated radio links and transfers
# form one unit together: one worker waits through them while the other two keep both cores
# busy. With real autopilots in the run it stays in one process: their lockstep simulations must
# not share the cores with other tests.
FAST_RUN_WORKERS = 3
WAITING = ("test_mavlink_link.py", "test_mavlink_radio.py", "test_mavlink_methods.py", "test_mavlink_cli.py",
           "test_mavlink_transfer.py", "test_mavlink_server.py", "test_mavlink_mavsdk.py", "test_mavlink_ftp.py")
# Then the files that keep a worker longest, longest first: the workers take units in this order,
# so the long ones start at once and the many short ones fill in round them at the end (longest
# processing time first). Without it the last long file starts late and runs on alone.
LONGEST_FIRST = ("test_fly_sim.py", "test_property.py", "test_fleet_sim.py", "test_examples.py", "test_bench.py",
                 "test_figure_process.py", "test_plane_legs.py", "test_file_fuzz.py", "test_defaults.py",
                 "test_exact_planner.py", "test_plane_ends.py")


@pytest.hookimpl(tryfirst=True)
def pytest_cmdline_main(config):
    if hasattr(config, "workerinput") or not config.pluginmanager.hasplugin("xdist"):
        return
    marks = " ".join(str(config.getoption("markexpr", "") or "").replace("'", " ").replace('"', " ").split())
    if marks == "not sitl" and not config.getoption("numprocesses", None) and not config.getoption("usepdb", False):
        config.option.numprocesses = FAST_RUN_WORKERS
        config.option.dist = "loadgroup"  # units as pytest_collection_modifyitems groups them
        config.option.loadscopereorder = False  # units in the order collected, not by test count


def unit_of(item) -> str:
    """The unit of work an item belongs to in the fast subset: its file, or all WAITING files."""
    return "<waiting>" if item.path.name in WAITING else item.path.name


@pytest.hookimpl(optionalhook=True)
def pytest_configure_node(node):
    """(xdist, on the controller) Tell the workers to group the fast subset into units: they
    parse only the command line, which does not say --dist loadgroup."""
    if node.config.option.dist == "loadgroup":
        node.workerinput["mavplan_units"] = True


def pytest_collection_modifyitems(config, items):
    if getattr(config, "workerinput", {}).get("mavplan_units"):
        config.option.loadgroup = True  # xdist then sends each test's group with the collection
        for item in items:
            item.add_marker(pytest.mark.xdist_group(unit_of(item)))
        order = {name: k for k, name in enumerate(("<waiting>",) + LONGEST_FIRST)}
        # every worker collects in this order (stable: each file's own order kept)
        items.sort(key=lambda item: order.get(unit_of(item), len(order)))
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
