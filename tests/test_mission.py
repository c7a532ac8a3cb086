"""The mission model: items built from a path, checked against an independent projection."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mav2

import independent as indep
from independent_frame import independent_to_local
from free_paths import free_polyline
from mavplan.errors import MavplanError
from mavplan.mission.builder import build_mission
from mavplan.mission.checks import check_item, check_mission
from mavplan.mission.fence_items import fence_shapes
from mavplan.mission.model import Mission, MissionError, MissionItem, home_item
from mavplan.mission.options import DEFAULT_LIMITS, Limits, MissionOptions
from mavplan.planning.pipeline import plan_scenario
from mavplan.scenario.files import load_scenario, parse_scenario
from mavplan.scenario.model import CircleObstacle, PolygonObstacle, Scenario
from mavplan.world.free_space import World

M = mavutil.mavlink
MISSIONS = Path(__file__).resolve().parent.parent / "missions"


def zigzag(scenario: Scenario, n: int = 7) -> np.ndarray:
    """A collision-free polyline of ``n`` points from query 0's start to its goal (the fence
    must keep off the route, so the route must be a real one)."""
    return free_polyline(scenario, n, 0)


def with_vehicle(scenario: Scenario, **changes) -> Scenario:
    return dataclasses.replace(scenario, vehicle=dataclasses.replace(scenario.vehicle, **changes))


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return load_scenario(None)


@pytest.fixture(scope="module", params=["paper.yaml", "city.yaml", "maze.yaml"])
def any_scenario(request) -> Scenario:
    return load_scenario(MISSIONS / request.param)


def located(items: list[MissionItem], command: int) -> list[MissionItem]:
    return [it for it in items if it.command == command]


# --------------------------------------------------------------------------- structure


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_home_placeholder_only_for_ardupilot(paper, autopilot):
    scenario = with_vehicle(paper, autopilot=autopilot)
    m = build_mission(scenario, zigzag(scenario))
    first = m.mission[0]
    if autopilot == "ardupilot":
        assert first.command == M.MAV_CMD_NAV_WAYPOINT and first.frame == M.MAV_FRAME_GLOBAL
        # home is the take-off point (the path's start), on the ground at the origin's altitude
        home_xy = independent_to_local(paper.origin, first.x, first.y)[0]
        assert np.hypot(*(home_xy - zigzag(scenario)[0])) < 0.05 and first.z == paper.origin.alt
        assert (first.x, first.y, first.z) == (m.home.lat, m.home.lon, m.home.alt)
        assert first.current == 0 and m.mission[1].current == 1
        assert m.mission[1].command == M.MAV_CMD_NAV_TAKEOFF
        assert m.planned_items() == m.mission[1:]
    else:
        assert first.command == M.MAV_CMD_NAV_TAKEOFF and first.current == 1
        assert m.planned_items() == m.mission
    assert m.firmware_type == {"ardupilot": M.MAV_AUTOPILOT_ARDUPILOTMEGA, "px4": M.MAV_AUTOPILOT_PX4}[autopilot]


def test_lists_are_numbered_for_upload(any_scenario):
    m = build_mission(any_scenario, zigzag(any_scenario))
    for items, kind in ((m.mission, M.MAV_MISSION_TYPE_MISSION), (m.fence, M.MAV_MISSION_TYPE_FENCE),
                        (m.rally, M.MAV_MISSION_TYPE_RALLY)):
        assert [it.seq for it in items] == list(range(len(items)))
        assert all(it.mission_type == kind for it in items)
        if items:
            assert sum(it.current for it in items) == 1


@pytest.mark.parametrize("end", ["rtl", "land", "none"])
@pytest.mark.parametrize("speed", [True, False])
def test_sequence_of_commands(paper, end, speed):
    path = zigzag(paper, 6)
    m = build_mission(paper, path, MissionOptions(end=end, speed_item=speed))
    cmds = [it.command for it in m.planned_items()]
    expected = [M.MAV_CMD_NAV_TAKEOFF] + ([M.MAV_CMD_DO_CHANGE_SPEED] if speed else []) + [M.MAV_CMD_NAV_WAYPOINT] * 6
    # the straight line home from this path's end crosses the paper's obstacles: an RTL
    # mission first flies the path back (6 waypoints, the last one above home)
    back = [M.MAV_CMD_NAV_WAYPOINT] * 5
    expected += {"rtl": back + [M.MAV_CMD_NAV_RETURN_TO_LAUNCH], "land": [M.MAV_CMD_NAV_LAND], "none": []}[end]
    assert cmds == expected
    if speed:
        sp = located(m.mission, M.MAV_CMD_DO_CHANGE_SPEED)[0]
        assert sp.frame == M.MAV_FRAME_MISSION and sp.param2 == pytest.approx(paper.vehicle.speed)
        assert sp.param1 == M.SPEED_TYPE_GROUNDSPEED and sp.param3 == -1
    if end == "rtl":
        assert m.mission[-1].frame == M.MAV_FRAME_MISSION  # PX4 takes RTL only in frame MISSION
    if end == "land":
        land = m.mission[-1]
        xy = independent_to_local(paper.origin, land.x, land.y)[0]
        assert np.hypot(*(xy - path[-1])) < 0.05 and land.z == 0.0


def test_rtl_flies_straight_home_only_when_that_line_is_free(paper):
    """RTL flies a straight line home at the return altitude; across an obstacle or out of the
    area it would breach the fence, so the mission comes back along the planned path first."""
    world = World.from_scenario(paper)
    clear_path = np.array([[10.0, 10.0], [10.0, 60.0], [5.0, 80.0]])  # the line back is free
    assert not indep.violations(paper, np.array([clear_path[-1], clear_path[0]]))
    m = build_mission(paper, clear_path, MissionOptions(end="rtl", speed_item=False), world=world)
    assert [it.command for it in m.planned_items()] == [M.MAV_CMD_NAV_TAKEOFF] + [M.MAV_CMD_NAV_WAYPOINT] * 3 + [
        M.MAV_CMD_NAV_RETURN_TO_LAUNCH]

    q = paper.queries[0]  # (10, 90) -> (90, 20): the straight line back crosses obstacles
    path = plan_scenario(paper, world, "visibility", queries=[0])[0].smoothed
    assert indep.violations(paper, np.array([q.goal, q.start]))
    m = build_mission(paper, path, MissionOptions(end="rtl", speed_item=False), world=world)
    items = m.planned_items()
    assert items[-1].command == M.MAV_CMD_NAV_RETURN_TO_LAUNCH
    wps = located(items, M.MAV_CMD_NAV_WAYPOINT)
    assert len(wps) == 2 * len(path) - 1
    flown = independent_to_local(paper.origin, [w.x for w in wps], [w.y for w in wps])
    assert np.max(np.hypot(*(flown - np.concatenate([path, path[-2::-1]])).T)) < 0.05
    assert not indep.violations(paper, flown)
    home = independent_to_local(paper.origin, m.home.lat, m.home.lon)[0]
    assert np.hypot(*(home - flown[-1])) < 0.05  # the last waypoint is above home


# --------------------------------------------------------------------------- geometry


@pytest.mark.parametrize("alt_frame, frame", [("relative", M.MAV_FRAME_GLOBAL_RELATIVE_ALT),
                                               ("amsl", M.MAV_FRAME_GLOBAL),
                                               ("terrain", M.MAV_FRAME_GLOBAL_TERRAIN_ALT)])
def test_waypoints_back_to_local_metres(any_scenario, alt_frame, frame):
    path = zigzag(any_scenario, 9)
    m = build_mission(any_scenario, path, MissionOptions(alt_frame=alt_frame, end="none"))
    wps = located(m.mission, M.MAV_CMD_NAV_WAYPOINT)
    if any_scenario.vehicle.autopilot == "ardupilot":
        wps = wps[1:]  # the home placeholder is a NAV_WAYPOINT too
    assert len(wps) == len(path)
    back = independent_to_local(any_scenario.origin, [w.x for w in wps], [w.y for w in wps])
    assert np.max(np.hypot(*(back - path).T)) < 0.05
    alt = any_scenario.vehicle.altitude + (any_scenario.origin.alt if alt_frame == "amsl" else 0.0)
    takeoff = located(m.mission, M.MAV_CMD_NAV_TAKEOFF)[0]
    for it in [*wps, takeoff]:
        assert it.frame == frame and it.z == pytest.approx(alt) and math.isnan(it.param4)
    assert np.hypot(*(independent_to_local(any_scenario.origin, takeoff.x, takeoff.y)[0] - path[0])) < 0.05


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.floats(0.5, 99.5), st.floats(0.5, 99.5)), min_size=1, max_size=10))
def test_any_path_in_the_area_round_trips(points):
    scenario = load_scenario(None)
    path = np.asarray(points, float)
    m = build_mission(scenario, path, MissionOptions(end="none", speed_item=False, fence="none"))  # any path
    wps = m.planned_items()[1:]
    back = independent_to_local(scenario.origin, [w.x for w in wps], [w.y for w in wps])
    assert np.max(np.hypot(*(back - path).T)) < 0.05


def _ring_close(latlon, expected_xy, origin, tol=0.05) -> bool:
    got = independent_to_local(origin, [p[0] for p in latlon], [p[1] for p in latlon])
    return got.shape == np.asarray(expected_xy).shape and float(np.max(np.hypot(*(got - expected_xy).T))) < tol


def test_raw_fence_matches_the_obstacles(any_scenario):
    m = build_mission(any_scenario, zigzag(any_scenario), MissionOptions(fence="raw"))
    shapes = fence_shapes(m.fence)
    polys = [s for s in shapes if s.kind == "polygon"]
    circles = [s for s in shapes if s.kind == "circle"]
    assert polys[0].inclusion and _ring_close(polys[0].points, any_scenario.area, any_scenario.origin)
    # only the obstacles that block at the flight altitude are fenced (city.yaml flies over some)
    raw_polys = [o for o in indep.blocking(any_scenario) if isinstance(o, PolygonObstacle)]
    raw_circles = [o for o in indep.blocking(any_scenario) if isinstance(o, CircleObstacle)]
    assert len(polys) == 1 + len(raw_polys) and len(circles) == len(raw_circles)
    for shape, ob in zip(polys[1:], raw_polys):
        assert not shape.inclusion and _ring_close(shape.points, ob.points, any_scenario.origin)
    for shape, ob in zip(circles, raw_circles):
        assert not shape.inclusion and shape.radius == pytest.approx(ob.radius)
        assert _ring_close([shape.center], np.asarray([ob.center]), any_scenario.origin)
    # every vertex item repeats the vertex count (MAV_CMD_NAV_FENCE_POLYGON_VERTEX_* param1)
    for it in m.fence:
        if it.command in (M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION):
            assert it.param1 >= 3 and it.frame == M.MAV_FRAME_GLOBAL


def test_the_inflated_fence_is_gone(paper):
    """Paths run along the obstacles grown by the wingspan, so a fence of those outlines could
    never keep a margin from the path: the fitted raw fence replaces it."""
    with pytest.raises(MissionError, match="fence must be one of raw, none, got 'inflated'"):
        MissionOptions(fence="inflated")


def test_no_fence(paper):
    assert build_mission(paper, zigzag(paper), MissionOptions(fence="none")).fence == []


def test_rally_points(tmp_path):
    city = load_scenario(MISSIONS / "city.yaml")
    m = build_mission(city, zigzag(city))
    assert len(m.rally) == len(city.rally) == 3
    for it, xy in zip(m.rally, city.rally):
        assert it.command == M.MAV_CMD_NAV_RALLY_POINT and it.frame == M.MAV_FRAME_GLOBAL_RELATIVE_ALT
        assert it.z == city.vehicle.altitude
        assert np.hypot(*(independent_to_local(city.origin, it.x, it.y)[0] - xy)) < 0.05


# --------------------------------------------------------------------------- limits


def test_item_limit(paper):
    path = zigzag(paper, 10)
    # home + takeoff + speed + 10 waypoints + land
    with pytest.raises(MissionError, match=r"mission has 14 items, more than the limit of 13 for ardupilot .--max-items"):
        build_mission(paper, path, MissionOptions(max_items=13, end="land"))
    assert len(build_mission(paper, path, MissionOptions(max_items=14, end="land")).mission) == 14


def test_px4_default_fence_limit(paper):
    """PX4 stores 64 fence items: a fence that needs more is fitted to them."""
    px4 = with_vehicle(paper, autopilot="px4")
    assert DEFAULT_LIMITS["px4"].max_fence_items == 64
    m = build_mission(px4, zigzag(px4), MissionOptions())  # the paper map fits as drawn
    assert len(m.fence) <= 64 and m.fence_report.simplified == 0 and not m.fence_report.left_out


def test_rally_limit(tmp_path):
    city = load_scenario(MISSIONS / "city.yaml")
    with pytest.raises(MissionError, match="rally has 3 items"):
        build_mission(city, zigzag(city), MissionOptions(max_rally_items=2))


def test_px4_refuses_terrain_frames(paper):
    px4 = with_vehicle(paper, autopilot="px4")
    with pytest.raises(MissionError, match="PX4 does not accept terrain"):
        build_mission(px4, zigzag(px4), MissionOptions(alt_frame="terrain"))
    items = [MissionItem(0, M.MAV_FRAME_GLOBAL_TERRAIN_ALT, M.MAV_CMD_NAV_WAYPOINT, x=-35.0, y=149.0, z=10.0)]
    with pytest.raises(MissionError, match="PX4 rejects terrain"):
        check_mission(Mission.assemble("px4", paper.origin, items))
    check_mission(Mission.assemble("ardupilot", paper.origin, items))  # ArduPilot flies terrain frames


@pytest.mark.parametrize("lat, lon, problem", [
    (95.0, 10.0, "latitude 95.0000000 is outside"),
    (10.0, 214.8, "longitude 214.8000000 is outside"),
    (math.nan, 10.0, "latitude nan is not a finite number"),
    (10.0, math.inf, "longitude inf is not a finite number"),
])
def test_coordinates_must_fit_degE7(lat, lon, problem):
    it = MissionItem(3, M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_CMD_NAV_WAYPOINT, x=lat, y=lon, z=20.0)
    with pytest.raises(MissionError, match=problem):
        check_item(it, "test")
    if math.isfinite(lat) and math.isfinite(lon) and abs(lon) > 214.7483647:
        with pytest.raises(MissionError, match="does not fit the int32"):
            it.to_mavlink(dialect=mav2)


def test_bad_path_is_one_line_error(paper):
    for bad in ([], [[1.0, math.nan]], [[1, 2, 3]], "abc"):
        with pytest.raises(MavplanError) as err:
            build_mission(paper, bad)
        assert "\n" not in str(err.value) and "paper.yaml" in str(err.value)


def test_options_are_validated():
    with pytest.raises(MissionError, match="end must be one of"):
        MissionOptions(end="hover")
    with pytest.raises(MissionError, match="max_items must be a non-negative"):
        MissionOptions(max_items=-1)
    assert MissionOptions(max_fence_items=7).limits("px4") == Limits(500, 7, 64, 8)


# --------------------------------------------------------------------------- MAVLink messages


def test_items_convert_to_and_from_mission_item_int(paper):
    m = build_mission(paper, zigzag(paper), MissionOptions(fence="raw"))
    mav = mav2.MAVLink(None, srcSystem=255, srcComponent=190)
    for it in [*m.mission, *m.fence, *m.rally]:
        msg = it.to_mavlink(1, 1, dialect=mav2)
        assert msg.get_type() == "MISSION_ITEM_INT"
        decoded = mav.decode(bytearray(msg.pack(mav)))
        assert decoded.mission_type == it.mission_type and decoded.command == it.command
        if it.frame in (M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_RELATIVE_ALT):
            assert decoded.x == round(it.x * 1e7) == it.x_int and decoded.y == it.y_int
        back = MissionItem.from_mavlink(decoded)
        assert back.close_to(it)
    assert len(m.to_mavlink(M.MAV_MISSION_TYPE_FENCE, dialect=mav2)) == len(m.fence)


def test_fence_items_need_mavlink2(paper):
    fence_item = build_mission(paper, zigzag(paper)).fence[0]
    from pymavlink.dialects.v10 import common as mav1

    with pytest.raises(MissionError, match="MAVLink 2"):
        fence_item.to_mavlink(dialect=mav1)
    wp = home_item(paper.origin)
    assert wp.to_mavlink(dialect=mav1).get_type() == "MISSION_ITEM_INT"


def test_from_float_mission_item():
    msg = mav2.MAVLink_mission_item_message(1, 1, 4, M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_CMD_NAV_WAYPOINT,
                                            0, 1, 0, 0, 0, 0, -35.5, 149.25, 30.0, 0)
    it = MissionItem.from_mavlink(msg)
    assert (it.seq, it.x, it.y, it.z) == (4, -35.5, 149.25, 30.0)
    assert it.x_int == -355000000


def test_rtl_to_a_nearer_rally_point_counts_as_the_return(paper):
    """Autopilots return to the nearest of home and the rally points: when the line to a rally
    point nearer than home is blocked, the mission flies the path back first."""
    doc = {"name": "rally", "origin": {"lat": -35.363262, "lon": 149.165237, "alt": 584.0},
           "area": [[0, 0], [100, 0], [100, 100], [0, 100]], "vehicle": {"wingspan": 2.0},
           "obstacles": [{"polygon": [[40, 30], [60, 30], [60, 70], [40, 70]]}],
           "queries": [{"start": [90, 10], "goal": [70, 80]}]}
    path = np.array([[90.0, 10.0], [70.0, 80.0]])
    assert not indep.violations(parse_scenario(doc), path)  # the way out, and straight home, are free
    plain = build_mission(parse_scenario(doc), path, MissionOptions(end="rtl", speed_item=False))
    assert len(located(plain.planned_items(), M.MAV_CMD_NAV_WAYPOINT)) == 2
    with_rally = parse_scenario({**doc, "rally": [[30, 45]]})  # nearer than home, behind the block
    assert indep.violations(with_rally, np.array([[70.0, 80.0], [30.0, 45.0]]))
    m = build_mission(with_rally, path, MissionOptions(end="rtl", speed_item=False))
    wps = located(m.planned_items(), M.MAV_CMD_NAV_WAYPOINT)
    assert len(wps) == 3 and m.planned_items()[-1].command == M.MAV_CMD_NAV_RETURN_TO_LAUNCH
    far_rally = parse_scenario({**doc, "rally": [[95, 95]]})  # nearer, and the line to it is free
    assert len(located(build_mission(far_rally, path, MissionOptions(end="rtl")).planned_items(),
                       M.MAV_CMD_NAV_WAYPOINT)) == 2


@pytest.mark.parametrize("planner", ["prm", "visibility"])
def test_waypoints_keep_the_wingspan_after_rounding_to_whole_1e7_degrees(paper, planner):
    """MISSION_ITEM_INT (and QGroundControl) carry whole 1e-7 degrees: rounding moves a waypoint
    by up to 0.8 cm, and the flown legs must still keep a wingspan from every raw obstacle."""
    world = World.from_scenario(paper)
    for r in plan_scenario(paper, world, planner):
        m = build_mission(paper, r.smoothed, MissionOptions(end="land", speed_item=False), world=world)
        wps = located(m.planned_items(), M.MAV_CMD_NAV_WAYPOINT)
        flown = independent_to_local(paper.origin, [w.x_int * 1e-7 for w in wps], [w.y_int * 1e-7 for w in wps])
        assert indep.clearance(paper, flown) >= paper.vehicle.wingspan, (planner, r.query)
