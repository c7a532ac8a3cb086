"""`mavplan fly --survey` on ArduCopter 4.6.2 SITL: a small field of the tests' own (a pylon and a
shed in it), flown from its start, the track read from the dataflash log here (DFReader: POS
while airborne, MISE for when the camera items ran), its clearance from the raw obstacles and the
ground the camera saw checked independently of mavplan's report (tests/survey_check.py)."""

from __future__ import annotations

import json

import pytest
import yaml

from sitl_support import fly, start_ardupilot
from survey_check import Field, camera_track, local_xy, raster_coverage, read_dataflash

ORIGIN = {"lat": -35.3632620, "lon": 149.1652370, "alt": 584.0}
FIELD = {"name": "sitl-field", "origin": ORIGIN, "area": [[-30, -30], [120, -30], [120, 80], [-30, 80]],
         "vehicle": {"wingspan": 2.0, "altitude": 15.0, "speed": 6.0},
         "obstacles": [{"circle": {"center": [30, 25], "radius": 2.0}},
                       {"polygon": [[60, 10], [72, 10], [72, 20], [60, 20]]}],
         "surveys": [{"name": "field", "polygon": [[0, 0], [90, 0], [90, 50], [0, 50]], "spacing": 17, "angle": 90,
                      "start": [-10, -10]}]}
SPEEDUP = 20


@pytest.fixture(scope="module")
def field(tmp_path_factory):
    path = tmp_path_factory.mktemp("sitl-survey") / "field.yaml"
    path.write_text(yaml.safe_dump(FIELD))
    return path


def test_arducopter_flies_a_survey_round_the_obstacles_and_its_log_keeps_the_wingspan(field, tmp_path):
    home = "-35.3633521,149.1651270,584,0"  # the survey's start, (-10, -10) m
    sitl = start_ardupilot("copter", speedup=SPEEDUP, home=home)
    try:
        r = fly(field, "--survey", "0", "--connect", sitl.url, "--report", tmp_path, "--log", sitl.workdir / "logs",
                "--json", "--wait", "30")
        assert r.returncode == 0, r.stderr[-2000:]
        doc = json.loads(r.stdout)
        assert doc["track_source"].startswith("log ") and doc["all_waypoints_reached"] and doc["kept_wingspan"]
        seen = doc["survey"]
        assert seen["camera_on_from"] == "log" and seen["lanes_flown"] == seen["lanes_planned"] >= 3
        full = json.loads((tmp_path / "flight.json").read_text())
        log = max((sitl.workdir / "logs").glob("*.BIN"), key=lambda p: p.stat().st_mtime)
        pos, cam = read_dataflash(log, full["track"][0][0], full["track"][-1][0])
    finally:
        sitl.stop()
    assert len(pos) > 100
    spec = Field.read(field)
    xy = local_xy(spec.origin, pos[:, 1], pos[:, 2])
    assert spec.clearance(xy) >= spec.wingspan
    # the camera on and off once a lane, in turn; the track while it was on covers the field
    assert [d > 0 for _, d in cam] == [True, False] * seen["lanes_planned"]
    legs, lanes = camera_track(xy, pos[:, 0], cam)
    assert lanes == seen["lanes_planned"]
    fraction, _ = raster_coverage(spec.target(), legs, spec.spacing / 2, step=0.5)
    assert fraction >= 0.97
    assert fraction == pytest.approx(seen["coverage"], abs=0.005)
