"""Fence and rally files for MAVProxy (`fence load`, `rally load`) and Mission Planner, which
.waypoints cannot carry: QGC WPL 110 files of the fence and rally lists, read back here by
pymavlink's own loaders (MissionItemProtocol_Fence / _Rally, what MAVProxy's fence and rally
modules load files with) and by mavplan's reader."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from mavplan.cli import main
from mavplan.formats.base import format_for_path
from mavplan.formats.qgc_plan import read_plan
from mavplan.formats.waypoints import read_items
from mavplan.mission.model import FENCE, RALLY

MISSIONS = Path(__file__).resolve().parents[1] / "missions"
LOADER = r"""
import json, sys
from pymavlink import mavwp
kind, path = sys.argv[1], sys.argv[2]
loader = mavwp.MissionItemProtocol_Fence() if kind == "fence" else mavwp.MissionItemProtocol_Rally()
loader.load(path)
print(json.dumps([{k: getattr(loader.wp(i), k) for k in ("seq", "frame", "command", "param1", "x", "y", "z",
                                                          "mission_type")} for i in range(loader.count())]))
"""


@pytest.fixture(scope="module")
def city_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("city")
    assert main(["plan", str(MISSIONS / "city.yaml"), "--query", "0", "--out", str(out), "--no-figures"]) == 0
    return out


def pymavlink_load(kind: str, path: Path) -> list[dict]:
    """pymavlink needs MAVLink 2 (mission_type) for these loaders: a process with MAVLINK20 set."""
    proc = subprocess.run([sys.executable, "-c", LOADER, kind, str(path)], capture_output=True, text=True,
                          env={**os.environ, "MAVLINK20": "1"}, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


@pytest.mark.parametrize("kind", ["fence", "rally"])
def test_pymavlink_loads_what_the_plan_holds(city_run, kind):
    plan = read_plan(city_run / "prm_q0.plan")
    want = plan.fence if kind == "fence" else plan.rally
    got = pymavlink_load(kind, city_run / f"prm_q0.{kind}.txt")
    assert len(want) >= 3 and len(got) == len(want)
    for g, w in zip(got, want):
        assert (g["seq"], g["frame"], g["command"], g["mission_type"]) == (w.seq, w.frame, w.command, w.mission_type)
        assert g["x"] == pytest.approx(w.x, abs=1e-8) and g["y"] == pytest.approx(w.y, abs=1e-8)
        assert g["param1"] == pytest.approx(w.param1, abs=1e-6) and g["z"] == pytest.approx(w.z, abs=1e-6)


def test_mavplan_reads_them_back(city_run):
    plan = read_plan(city_run / "prm_q0.plan")
    for kind, items, mission_type in (("fence", plan.fence, FENCE), ("rally", plan.rally, RALLY)):
        back = read_items(city_run / f"prm_q0.{kind}.txt", mission_type)
        assert len(back) == len(items) and all(b.close_to(i) for b, i in zip(back, items))


def test_layout_is_what_mavproxy_writes(city_run):
    """MAVProxy's `fence save` writes the header, then every item from seq 0, tab separated, no
    home line (pymavlink MissionItemProtocol.save)."""
    lines = (city_run / "prm_q0.fence.txt").read_text().splitlines()
    assert lines[0] == "QGC WPL 110"
    fields = [line.split("\t") for line in lines[1:]]
    assert all(len(f) == 12 for f in fields) and [int(f[0]) for f in fields] == list(range(len(fields)))
    assert {int(f[3]) for f in fields} <= {5001, 5002, 5003, 5004}
    assert fields[0][3] == "5001"  # the inclusion polygon (the area) comes first


def test_no_fence_no_fence_file(tmp_path):
    assert main(["plan", "--query", "0", "--out", str(tmp_path), "--no-figures", "--fence", "none"]) == 0
    names = {p.name for p in tmp_path.iterdir()}
    assert "prm_q0.fence.txt" not in names and "prm_q0.rally.txt" not in names  # the paper map has no rally points
    assert main(["plan", "--query", "0", "--out", str(tmp_path), "--no-figures"]) == 0
    assert "prm_q0.fence.txt" in {p.name for p in tmp_path.iterdir()}


def test_export_and_suffixes(tmp_path, capsys):
    assert format_for_path("x.fence.txt") == "fence" and format_for_path("x.rally.txt") == "rally"
    assert format_for_path("x.txt") is None and format_for_path("x.waypoints") == "waypoints"
    out = tmp_path / "m.fence.txt"
    assert main(["export", str(MISSIONS / "city.yaml"), "-o", str(out)]) == 0
    assert pymavlink_load("fence", out)[0]["command"] == 5001
