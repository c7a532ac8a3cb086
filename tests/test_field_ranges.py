"""Values that end up in MAVLink fields are within what the fields and the autopilots accept;
doubtful but legal ones are warnings; numbers in messages stay short and exact enough."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from mavplan.cli import main
from mavplan.errors import ScenarioError
from mavplan.humanize import metres, number, point, size
from mavplan.mission.builder import build_mission
from mavplan.mission.checks import check_item
from mavplan.mission.model import MAV, MissionError, MissionItem
from mavplan.mission.options import MissionOptions
from mavplan.scenario.files import parse_scenario
from mavplan.scenario.model import scenario_warnings

ORIGIN = {"lat": -35.363262, "lon": 149.165237, "alt": 584.0}


def doc(vehicle=None, **extra) -> dict:
    d = {"name": "t", "origin": dict(ORIGIN), "area": [[0, 0], [100, 0], [100, 100], [0, 100]],
         "vehicle": {"wingspan": 2.0, **(vehicle or {})}, "queries": [{"start": [10, 50], "goal": [90, 50]}]}
    d.update(extra)
    return d


@pytest.mark.parametrize("vehicle, field, words", [
    ({"altitude": 1e300}, "vehicle.altitude", "must be below 83000 m (ArduPilot refuses mission items from there "
                                              "up), got 1e+300"),
    ({"altitude": 83000}, "vehicle.altitude", "must be below 83000 m"),
    ({"speed": 1e300}, "vehicle.speed", "must be at most 100 m/s, got 1e+300"),
    ({"wingspan": 1e300}, "vehicle.wingspan", "must be at most 1000 m, got 1e+300"),
    ({"speed": -1e300}, "vehicle.speed", "must be positive, got -1e+300"),
])
def test_vehicle_values_are_bounded(vehicle, field, words):
    with pytest.raises(ScenarioError) as exc:
        parse_scenario(doc(vehicle))
    assert exc.value.field == field and exc.value.problem.startswith(words)


def test_origin_altitude_and_radius_are_bounded():
    d = doc()
    d["origin"]["alt"] = 1e6
    with pytest.raises(ScenarioError, match=r"origin.alt: must be between -1000 and 10000 m \(the ground at home, "
                                            r"on Earth\), got 1000000"):
        parse_scenario(d)
    with pytest.raises(ScenarioError, match=r"obstacles\[0\].circle.radius: must be at most 200000 m, got 1e\+300"):
        parse_scenario(doc(obstacles=[{"circle": {"center": [50, 50], "radius": 1e300}}]))


def test_amsl_altitudes_beyond_what_ardupilot_accepts_are_refused():
    d = doc({"altitude": 80_000})
    d["origin"]["alt"] = 5_000
    s = parse_scenario(d)
    with pytest.raises(MissionError, match=r"altitude 85000 m is beyond the \+-83000 m ArduPilot accepts "
                                           r"\(MAV_MISSION_INVALID_PARAM7\)"):
        build_mission(s, np.array([[10.0, 50.0], [90.0, 50.0]]), MissionOptions(alt_frame="amsl", fence="none"))


@pytest.mark.parametrize("field, value, words", [
    ("param1", 1e39, "param1 1e+39 does not fit MAVLink's float32 field"),
    ("param2", -3.5e38, "param2 -3.5e+38 does not fit MAVLink's float32 field"),
    ("z", 1e39, "altitude 1e+39 m is beyond"),
])
def test_items_must_fit_float32(field, value, words):
    it = MissionItem(1, MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV.MAV_CMD_NAV_WAYPOINT, x=-35.0, y=149.0, z=20.0)
    with pytest.raises(MissionError, match=re.escape(words)):
        check_item(it.replace(**{field: value}))
    check_item(it.replace(**{field: 3.0e38 if field != "z" else 82_999.0}))


def test_warnings_above_120_m_and_fast(tmp_path, capsys):
    s = parse_scenario(doc({"altitude": 150, "speed": 25}), label="s.yaml")
    lines = scenario_warnings(s)
    assert lines[0] == ("s.yaml: vehicle.altitude: 150 m above home is above 120 m, the usual legal limit for "
                        "small drones (EU and UK 120 m, US 400 ft): fly it only where that is allowed")
    assert lines[1].startswith("s.yaml: vehicle.speed: 25 m/s is above 20 m/s")
    assert scenario_warnings(parse_scenario(doc({"altitude": 120, "speed": 20}))) == []
    import yaml

    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(doc({"altitude": 150})))
    assert main(["check", str(path)]) == 0
    err = capsys.readouterr().err
    assert err == f"mavplan: warning: {path}: vehicle.altitude: 150 m above home is above 120 m, the usual legal " \
                  "limit for small drones (EU and UK 120 m, US 400 ft): fly it only where that is allowed\n"


def test_a_huge_coordinate_is_shown_briefly():
    with pytest.raises(ScenarioError) as exc:
        from mavplan.commands.common import load_world
        import yaml
        import tempfile
        import os

        with tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False) as f:
            yaml.safe_dump(doc(queries=[{"start": [1e300, 10], "goal": [90, 50]}]), f)
        try:
            load_world(f.name)
        finally:
            os.unlink(f.name)
    assert exc.value.problem == "(1e+300, 10) is outside the area"


def test_near_an_obstacle_the_message_gives_the_real_distance_and_limit(tmp_path):
    """2.011 m from a circle of radius 10 with a 2 m wingspan, at a vertex of the 64-gon the
    planners draw outside the circle grown by 2.01 m: refused, and the message says why."""
    from mavplan.commands.common import load_world
    import yaml

    a = math.pi / 64  # a vertex of the circumscribed 64-gon
    start = [50 + 12.011 * math.cos(a), 50 + 12.011 * math.sin(a)]
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(doc(obstacles=[{"circle": {"center": [50, 50], "radius": 10}}],
                                       queries=[{"start": start, "goal": [90, 90]}])))
    with pytest.raises(ScenarioError) as exc:
        load_world(path)
    assert exc.value.field == "queries[0].start"
    assert exc.value.problem.startswith("(61.997, 50.589) is inside obstacles[0].circle grown by the wingspan plus "
                                        "the 1 cm margin (2.01 m): it is 2.011 m from it; the planners' outline, a "
                                        "polygon drawn outside the curve, passes 2.02")
    start = [50 + 11.5, 50.0]
    path.write_text(yaml.safe_dump(doc(obstacles=[{"circle": {"center": [50, 50], "radius": 10}}],
                                       queries=[{"start": start, "goal": [90, 90]}])))
    with pytest.raises(ScenarioError) as exc:
        load_world(path)
    assert exc.value.problem == ("(61.5, 50) is inside obstacles[0].circle grown by the wingspan plus the 1 cm "
                                 "margin (2.01 m): it is 1.5 m from it")


@pytest.mark.parametrize("value, text", [(2.011, "2.011"), (1000.0, "1000"), (1e300, "1e+300"), (10 ** 40, "1e+40"),
                                         (99999999999999999999999, "1e+23"), (-0.00001, "-1e-05"),
                                         (123456.789, "123457"), (float("nan"), "nan"), (5, "5")])
def test_number(value, text):
    assert number(value) == text


def test_other_formats():
    assert metres(2.0111) == "2.011 m" and metres(1e300) == "1e+300 m" and metres(0.0004) == "0.0004 m"
    assert point((1e300, 10.0)) == "(1e+300, 10)"
    assert size(100 << 20) == "100 MB" and size(1536) == "1.5 kB" and size(3 << 40) == "3 TB"
    assert number(10 ** 5000) == "1e+5000 (about)"  # str() of it would raise
