"""The example scripts run as a user runs them: against the simulated vehicle, and against ArduCopter SITL."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from sitl_support import NOT_SET, SITL_ENV

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def run(script: str, tmp_path: Path, timeout: float = 300, queries: str = "0,1") -> subprocess.CompletedProcess:
    # A query or two keep the run short; tests/test_fly_sim.py and test_fly_sitl.py fly them all.
    return subprocess.run([sys.executable, str(EXAMPLES / script), "--out", str(tmp_path), "--queries", queries],
                          capture_output=True, text=True, timeout=timeout)


def test_fly_sim_example(tmp_path):
    r = run("fly_sim.py", tmp_path, queries="0")
    assert r.returncode == 0, r.stdout[-1500:] + r.stderr[-1500:]
    assert "pass" in r.stdout and (tmp_path / "flight.json").exists() and (tmp_path / "flight.png").exists()


@pytest.mark.sitl
def test_fly_sitl_example(tmp_path):
    if not os.environ.get(SITL_ENV):
        pytest.skip(NOT_SET)
    r = run("fly_sitl.py", tmp_path)
    assert r.returncode == 0, r.stdout[-1500:] + r.stderr[-1500:]
    assert "from the log" in r.stdout and "pass" in r.stdout


def test_fly_fleet_sim_example(tmp_path):
    """Three simulated vehicles, the first through the middle made late: the one after it is held."""
    r = subprocess.run([sys.executable, str(EXAMPLES / "fly_fleet_sim.py"), "--out", str(tmp_path), "--late", "8",
                        "--scenario", str(EXAMPLES.parent / "missions" / "fleet.yaml")],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-1500:] + r.stderr[-1500:]
    assert "pass" in r.stdout and " held at " in r.stdout and (tmp_path / "fleet.json").exists()
def test_survey_example_plans_and_writes_the_mission(tmp_path):
    # (without --no-fly it flies the survey on the simulated vehicle too: 30 s, run by hand)
    r = subprocess.run([sys.executable, str(EXAMPLES / "survey.py"), "--out", str(tmp_path), "--no-fly"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-1500:] + r.stderr[-1500:]
    assert "coverage" in r.stdout and (tmp_path / "survey0.plan").exists() and (tmp_path / "survey0.png").exists()
