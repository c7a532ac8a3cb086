"""Fixtures shared by several test files: real autopilots started once per session."""

from __future__ import annotations

import pytest

from sitl_support import start_ardupilot, start_px4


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
