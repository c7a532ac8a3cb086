"""Vehicle types, obstacle heights, query altitudes and mission settings.

The references here are independent of mavplan's own checks: which obstacles block is the
rule h + clearance > altitude applied to the scenario's raw obstacles (independent.blocking),
collisions are checked against them with the independent checker, the turn radius a path
allows is measured corner to corner on the mission's waypoints, and a plane's altitude over
the obstacles it flies over is followed along the mission's items, from the ground at the start.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from pymavlink import mavutil

from cli_run import mavplan
import independent as indep
from mavplan.errors import MavplanError, ScenarioError
from mavplan.world.worlds import Worlds
from mavplan.scenario.legs import leg_settings
from mavplan.mission.builder import build_mission
from mavplan.mission.options import MissionOptions
from mavplan.planning.queries import plan_queries
from mavplan.scenario.files import load_scenario, parse_scenario
from mavplan.world.checks import check_queries
from mavplan.world.free_space import World

M = mavutil.mavlink
MISSIONS = Path(__file__).resolve().parent.parent / "missions"
ORIGIN = {"lat": -35.363262, "lon": 149.165237, "alt": 584.0}


def doc(**over) -> dict:
    base = {"origin": ORIGIN, "area": [[0, 0], [200, 0], [200, 200], [0, 200]],
            "vehicle": {"wingspan": 2.0, "altitude": 30.0},
            "obstacles": [{"polygon": [[80, 80], [120, 80], [120, 120], [80, 120]], "height_m": 15}],
            "queries": [{"start": [10, 100], "goal": [190, 100]}]}
    base.update(over)
    return base


def flyable_radius(points) -> float:
    """Largest radius to fly the polyline with, corner to corner (collinear points dropped)."""
    p = np.asarray(points, float)
    p = p[np.r_[True, np.hypot(*np.diff(p, axis=0).T) > 1e-9]]
    while len(p) >= 3:
        d = np.diff(p, axis=0)
        turn = np.abs((np.diff(np.arctan2(d[:, 1], d[:, 0])) + np.pi) % (2 * np.pi) - np.pi)
        straight = np.flatnonzero(turn < 1e-9)
        if not len(straight):
            t = np.tan(turn / 2)
            return float(np.min(np.hypot(*d.T) / (np.r_[0.0, t] + np.r_[t, 0.0])))
        p = np.delete(p, straight + 1, axis=0)
    return math.inf


# --------------------------------------------------------------------------- scenario fields


def test_vehicle_type_and_plane_fields_are_read_and_checked():
    s = parse_scenario(doc(vehicle={"wingspan": 2, "type": "plane", "speed": 15, "max_bank_deg": 30}))
    assert s.vehicle.type == "plane" and s.vehicle.typed
    assert s.vehicle.turn_radius() == pytest.approx(15 ** 2 / (9.80665 * math.tan(math.radians(30))))
    assert parse_scenario(doc()).vehicle.type == "multicopter" and not parse_scenario(doc()).vehicle.typed
    assert parse_scenario(doc()).vehicle.turn_radius() is None
    for vehicle, fld in (({"wingspan": 2, "type": "blimp"}, "vehicle.type"),
                         ({"wingspan": 2, "max_bank_deg": 85}, "vehicle.max_bank_deg"),
                         ({"wingspan": 2, "vertical_clearance": -1}, "vehicle.vertical_clearance")):
        with pytest.raises(ScenarioError) as e:
            parse_scenario(doc(vehicle=vehicle))
        assert e.value.field == fld


@pytest.mark.parametrize("query,fld,words", [
    ({"hold": 3}, "queries[0].hold", "cannot hold"),
    ({"yaw": 90}, "queries[0].yaw", "track"),
    ({"end": "none"}, "queries[0].end", "cannot stop"),
    ({"yaw": "sideways"}, "queries[0].yaw", "auto or path"),
    ({"speed": 0}, "queries[0].speed", "positive"),
    ({"acceptance_radius": 300}, "queries[0].acceptance_radius", "255"),
])
def test_mission_settings_a_plane_cannot_fly_are_refused(query, fld, words):
    q = {"start": [10, 100], "goal": [190, 100], **query}
    with pytest.raises(ScenarioError) as e:
        parse_scenario(doc(vehicle={"wingspan": 2, "type": "plane"}, queries=[q]))
    assert e.value.field == fld and words in e.value.problem


def test_query_altitude_from_the_query_or_its_ends_and_they_must_agree():
    geo = {"lat": -35.3626, "lon": 149.1654, "alt": 45}
    s = parse_scenario(doc(queries=[{"start": [10, 100], "goal": [190, 100], "alt": 50},
                                    {"start": geo, "goal": [190, 100]}, {"start": [10, 100], "goal": [190, 100]}]))
    assert [s.cruise_altitude(i) for i in range(3)] == [50.0, 45.0, 30.0]
    with pytest.raises(ScenarioError) as e:
        parse_scenario(doc(queries=[{"start": geo, "goal": [190, 100], "alt": 60}]))
    assert "differ" in e.value.problem


def test_geojson_heights_from_height_m_osm_height_and_levels(tmp_path):
    def feature(props, x):
        ring = [[149.1653 + x, -35.3631], [149.1654 + x, -35.3631], [149.1654 + x, -35.3630],
                [149.1653 + x, -35.3630], [149.1653 + x, -35.3631]]
        return {"type": "Feature", "properties": props, "geometry": {"type": "Polygon", "coordinates": [ring]}}

    fc = {"type": "FeatureCollection", "features": [
        feature({"height_m": 12}, 0), feature({"height": "14.5 m"}, 0.0002), feature({"building:levels": "4"}, 0.0004),
        feature({}, 0.0006)]}
    (tmp_path / "b.geojson").write_text(json.dumps(fc))
    d = doc(area=[[-100, -100], [300, -100], [300, 300], [-100, 300]],
            obstacles=[{"geojson": "b.geojson", "level_height_m": 3.5}], queries=[{"start": [250, 250],
                                                                                    "goal": [-50, 250]}])
    s = parse_scenario(d, base_dir=tmp_path)
    assert [o.height for o in s.obstacles] == [12.0, 14.5, 14.0, None]
    d["obstacles"] = [{"geojson": "b.geojson", "height_m": 20}]
    assert [o.height for o in parse_scenario(d, base_dir=tmp_path).obstacles] == [12.0, 14.5, 12.0, 20.0]
    fc["features"][1]["properties"] = {"height": "tall"}
    (tmp_path / "b.geojson").write_text(json.dumps(fc))
    with pytest.raises(ScenarioError) as e:
        parse_scenario(d, base_dir=tmp_path)
    assert e.value.field == "features[1].properties.height" and str(tmp_path / "b.geojson") in str(e.value)


def test_bad_height_is_one_line_on_the_command_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    d = doc()
    d["obstacles"][0]["height_m"] = -3
    bad.write_text(json.dumps(d))
    proc = mavplan("plan", bad, "--out", tmp_path / "out")
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert "obstacles[0].height_m" in proc.stderr and not (tmp_path / "out" / "result.json").exists()


# --------------------------------------------------------------------------- heights


def test_town_only_the_taller_half_blocks_and_is_fenced_and_paths_are_shorter():
    town = load_scenario(MISSIONS / "town.yaml")
    tall = {o.source for o in indep.blocking(town)}
    assert len(town.obstacles) == 30 and len(tall) == 15
    flat = dataclasses.replace(town, obstacles=tuple(dataclasses.replace(o, height=None) for o in town.obstacles))
    world = World.from_scenario(town)
    assert {o.source for o in world.obstacles} == tall
    with_heights = plan_queries(town, Worlds(town, world), "visibility", range(5)).results
    all_blocking = plan_queries(flat, Worlds(flat), "visibility", range(5)).results
    raw = indep.RawMap.of(town)
    for r, f in zip(with_heights, all_blocking):
        assert r.found and f.found
        indep.assert_safe(raw, r.smoothed, r.start, r.goal)  # clear of every building that blocks
        assert r.smoothed_length_m < f.smoothed_length_m - 1.0
        crossed = [o for o in town.obstacles if o.source not in tall
                   and shapely.LineString(r.smoothed).intersects(o.polygon())]
        assert crossed  # it does fly over some
        assert all(o.height + town.vehicle.vertical_clearance <= town.vehicle.altitude for o in crossed)
        m = build_mission(town, r.smoothed, MissionOptions(), world=r.world, query=r.query)
        exclusions = [s for s in _fence_polygons(town, m) if not s[0]]
        assert len(exclusions) == 15
        for _, ring in exclusions:  # each exclusion holds exactly one tall building
            held = [o for o in town.obstacles if shapely.Polygon(ring).buffer(0.05).contains(o.polygon())]
            assert len(held) == 1 and held[0].source in tall


def _fence_polygons(scenario, mission):
    from mavplan.mission.fence_items import fence_shapes

    out = []
    for s in fence_shapes(mission.fence):
        if s.kind == "polygon":
            lat, lon = np.array(s.points).T
            out.append((s.inclusion, np.asarray(scenario.frame.to_local(lat, lon), float).reshape(-1, 2)))
    return out


def test_a_higher_query_flies_over_more_and_a_lower_one_less():
    town = load_scenario(MISSIONS / "town.yaml")
    q = town.queries[0]
    high = dataclasses.replace(town, queries=(dataclasses.replace(q, alt=60.0),))
    low = dataclasses.replace(town, queries=(dataclasses.replace(q, alt=12.0),))
    worlds_high, worlds_low = Worlds(high), Worlds(low)
    assert len(worlds_high.for_query(0).obstacles) == len(indep.blocking(high, 60.0)) == 0
    assert len(worlds_low.for_query(0).obstacles) == len(indep.blocking(low, 12.0)) == 30
    r_high = plan_queries(high, worlds_high, "visibility", [0]).results[0]
    r_low = plan_queries(low, worlds_low, "visibility", [0]).results[0]
    assert r_high.smoothed_length_m == pytest.approx(float(np.hypot(*np.subtract(q.goal, q.start))), abs=1e-6)
    indep.assert_safe(indep.RawMap.of(low, 12.0), r_low.smoothed, r_low.start, r_low.goal)
    m = build_mission(high, r_high.smoothed, MissionOptions(), world=r_high.world, query=0)
    assert {it.z for it in m.mission if it.command == M.MAV_CMD_NAV_WAYPOINT and it.seq > 0} == {60.0}
    assert m.mission[1].command == M.MAV_CMD_NAV_TAKEOFF and m.mission[1].z == 60.0


def test_take_off_and_landing_points_keep_clear_of_obstacles_flown_over():
    s = parse_scenario(doc(queries=[{"start": [100, 100], "goal": [190, 100]}]))  # starts on the low roof
    world = World.from_scenario(s)
    assert not world.obstacles  # it does not block at 30 m ...
    with pytest.raises(ScenarioError) as e:
        check_queries(world, s)  # ... but the vehicle cannot take off from its roof
    assert e.value.field == "queries[0].start" and "flies over it" in e.value.problem


# --------------------------------------------------------------------------- planes


@pytest.fixture(scope="module")
def city_plane():
    s = load_scenario(MISSIONS / "city_plane.yaml")
    world = World.from_scenario(s)
    check_queries(world, s)
    return s, Worlds(s, world)


def _flown(scenario, mission, start):
    """The ground track and altitudes the items ask for, from the ground at the start."""
    pts, alts = [np.asarray(start, float)], [0.0]
    for it in mission.planned_items():
        if it.command in (M.MAV_CMD_NAV_TAKEOFF, M.MAV_CMD_NAV_WAYPOINT, M.MAV_CMD_NAV_LAND,
                          M.MAV_CMD_NAV_LOITER_UNLIM):
            pts.append(np.asarray(scenario.frame.to_local(it.x, it.y), float).reshape(2))
            alts.append(it.z)
    return np.asarray(pts), np.asarray(alts)


@pytest.mark.parametrize("planner", ["visibility", "voronoi"])
def test_plane_missions_land_turn_no_tighter_than_they_can_and_clear_what_they_fly_over(city_plane, planner):
    s, worlds = city_plane
    radius = s.vehicle.speed ** 2 / (9.80665 * math.tan(math.radians(s.vehicle.max_bank_deg)))
    run = plan_queries(s, worlds, planner, range(len(s.queries)))
    built = 0
    for r in run.results:
        assert r.found
        indep.assert_safe(indep.RawMap.of(s), r.smoothed, r.start, r.goal)
        try:
            m = build_mission(s, r.smoothed, MissionOptions(), world=r.world, query=r.query)
        except MavplanError as exc:  # refused only for a turn it could not fly
            assert "tighter than" in str(exc)
            assert flyable_radius(r.smoothed) < radius * (1 - 1e-6)
            continue
        built += 1
        items = m.planned_items()
        cmds = [it.command for it in items]
        assert m.vehicle_type == M.MAV_TYPE_FIXED_WING
        assert cmds[0] == M.MAV_CMD_NAV_TAKEOFF and items[0].param1 >= 10 and items[0].z >= 12
        assert cmds[-1] == M.MAV_CMD_NAV_LAND and cmds.count(M.MAV_CMD_DO_LAND_START) == 1
        k = cmds.index(M.MAV_CMD_DO_LAND_START)
        assert all(c == M.MAV_CMD_NAV_WAYPOINT for c in cmds[k + 1:-1]) and len(cmds) - k - 2 >= 1
        track, alts = _flown(s, m, r.start)
        # PX4's landing check: the approach waypoint no steeper above the touchdown than FW_LND_ANG (5 deg)
        d = float(np.hypot(*(track[-1] - track[-2])))
        assert (alts[-2] - alts[-1]) / d <= math.tan(math.radians(5.1)) and alts[-1] == 0.0
        assert np.all(np.diff(alts[np.argmax(alts):]) <= 1e-9)  # the approach only descends
        assert flyable_radius(track[1:]) >= radius * (1 - 1e-6)  # no turn tighter than v^2 / (g tan 45)
        # every point of the track, with the altitude linear between items, clears the low buildings
        blocking = {o.source for o in indep.blocking(s, r.altitude_m or s.vehicle.altitude)}
        low = [o for o in s.obstacles if o.source not in blocking]
        for a, b, za, zb in zip(track[:-1], track[1:], alts[:-1], alts[1:]):
            t = np.linspace(0, 1, max(2, int(np.hypot(*(b - a)))))
            pts, z = a + t[:, None] * (b - a), za + t * (zb - za)
            for o in low:
                near = shapely.distance(o.polygon(), shapely.points(pts)) < s.vehicle.wingspan
                assert np.all(z[near] >= o.height + s.vehicle.vertical_clearance - 1e-6), o.source
    assert built == len(s.queries)  # every path gets a mission a plane can fly


def test_plane_loiters_at_the_goal_without_a_landing_and_vtol_takes_its_own_items():
    s = load_scenario(MISSIONS / "plane.yaml")
    world = World.from_scenario(s)
    r = plan_queries(s, Worlds(s, world), "visibility", [0]).results[0]
    m = build_mission(s, r.smoothed, MissionOptions(), world=world, query=0)
    items = m.planned_items()
    assert items[-1].command == M.MAV_CMD_NAV_LOITER_UNLIM
    assert items[-1].param3 == pytest.approx(round(1.5 * s.vehicle.turn_radius(), 1))
    assert M.MAV_CMD_DO_LAND_START not in [it.command for it in items]
    vtol = dataclasses.replace(s, vehicle=dataclasses.replace(s.vehicle, type="vtol"))
    mv = build_mission(vtol, r.smoothed, MissionOptions(end="land"), world=world, query=0)
    cmds = [it.command for it in mv.planned_items()]
    assert cmds[0] == M.MAV_CMD_NAV_VTOL_TAKEOFF and cmds[-1] == M.MAV_CMD_NAV_VTOL_LAND
    assert M.MAV_CMD_NAV_TAKEOFF not in cmds and M.MAV_CMD_NAV_LAND not in cmds
    assert mv.vehicle_type == 22 and leg_settings(vtol, 0).end == "land"
    speed = [it for it in mv.planned_items() if it.command == M.MAV_CMD_DO_CHANGE_SPEED]
    assert speed and speed[0].param1 == M.SPEED_TYPE_AIRSPEED


def test_plane_plan_file_says_fixed_wing_and_mavsdk_reads_it(city_plane, tmp_path):
    from test_formats import MavsdkImporter, assert_same_items

    out = tmp_path / "plane"
    proc = mavplan("plan", MISSIONS / "city_plane.yaml", "--planner", "voronoi", "--query", "1", "--out", out,
                   "--no-figures")
    assert proc.returncode == 0, proc.stderr
    plan = out / "voronoi_q1.plan"
    assert json.loads(plan.read_text())["mission"]["vehicleType"] == 1
    from mavplan.formats.qgc_plan import read_plan

    ours = read_plan(plan)
    importer = MavsdkImporter()
    try:
        got = importer.load(plan, "ardupilot")
    finally:
        importer.close()
    assert_same_items(got["mission_items"], ours.mission)
    assert M.MAV_CMD_DO_LAND_START in [it.command for it in got["mission_items"]]


# --------------------------------------------------------------------------- mission settings


def test_hold_acceptance_yaw_and_speed_per_query():
    s = parse_scenario(doc(obstacles=[], mission={"hold": 2, "acceptance_radius": 1.5},
                           queries=[{"start": [10, 100], "goal": [190, 100], "speed": 3, "yaw": 90}]))
    path = np.array([[10, 100], [100, 150], [190, 100]], float)
    ap = build_mission(s, path, MissionOptions(), query=0)
    wps = [it for it in ap.mission if it.command == M.MAV_CMD_NAV_WAYPOINT and it.seq > 0]
    assert {(w.param1, w.param2) for w in wps} == {(2.0, 1.5)}
    assert [it.command for it in ap.mission].count(M.MAV_CMD_CONDITION_YAW) == len(path)  # after every waypoint
    assert all(ap.mission[i + 1].command == M.MAV_CMD_CONDITION_YAW and ap.mission[i + 1].param1 == 90
               for i, it in enumerate(ap.mission) if it in wps)
    speed = [it for it in ap.mission if it.command == M.MAV_CMD_DO_CHANGE_SPEED]
    assert len(speed) == 1 and speed[0].param2 == 3.0 and speed[0].param1 == M.SPEED_TYPE_GROUNDSPEED
    px4 = dataclasses.replace(s, vehicle=dataclasses.replace(s.vehicle, autopilot="px4"))
    m = build_mission(px4, path, MissionOptions(), query=0)
    assert M.MAV_CMD_CONDITION_YAW not in [it.command for it in m.mission]  # PX4 does not take it
    assert {it.param4 for it in m.mission if it.command == M.MAV_CMD_NAV_WAYPOINT} == {90.0}
    along = dataclasses.replace(px4, queries=(dataclasses.replace(px4.queries[0], mission=dataclasses.replace(
        px4.queries[0].mission, yaw="path")),))
    m = build_mission(along, path, MissionOptions(), query=0)
    heads = [it.param4 for it in m.mission if it.command == M.MAV_CMD_NAV_WAYPOINT]
    assert heads[0] == pytest.approx(math.degrees(math.atan2(90, 50)))  # towards (100, 150): east of north
    assert heads[1] == pytest.approx(180 - math.degrees(math.atan2(90, 50)))


def test_speed_changes_where_the_legs_of_a_flight_change_speed():
    s = parse_scenario(doc(obstacles=[], queries=[{"start": [10, 100], "goal": [100, 100], "speed": 3},
                                                  {"start": [100, 100], "goal": [190, 100], "speed": 6}]))
    path = np.array([[10, 100], [55, 100], [100, 100], [145, 100], [190, 100]], float)
    legs = [(0, leg_settings(s, 0)), (2, leg_settings(s, 1))]
    m = build_mission(s, path, MissionOptions(end="land"), legs=legs)
    cmds = [(it.command, it.param2) for it in m.mission]
    speeds = [p for c, p in cmds if c == M.MAV_CMD_DO_CHANGE_SPEED]
    assert speeds == [3.0, 6.0]
    # the change comes right before the first waypoint of the second leg
    k = next(i for i, it in enumerate(m.mission) if it.command == M.MAV_CMD_DO_CHANGE_SPEED and it.param2 == 6.0)
    nxt = m.mission[k + 1]
    assert nxt.command == M.MAV_CMD_NAV_WAYPOINT and int(m.point_seq[2]) == k + 1  # point 2 starts leg 2


def test_fly_plans_for_the_scenarios_type_and_says_when_the_heartbeat_disagrees():
    from mavplan.fly.runner import planned_type

    said = []

    class Vehicle:
        def __init__(self, mav_type):
            self.mav_type = mav_type

        def describe(self):
            return f"type {self.mav_type}"

    plane = load_scenario(MISSIONS / "plane.yaml")  # type: plane
    assert planned_type(plane, Vehicle(M.MAV_TYPE_FIXED_WING), said.append) == "plane" and not said
    assert planned_type(plane, Vehicle(M.MAV_TYPE_QUADROTOR), said.append) == "plane"
    assert len(said) == 1 and "vehicle.type is plane" in said[0] and "multicopter" in said[0]
    untyped = load_scenario(MISSIONS / "paper.yaml")
    assert planned_type(untyped, Vehicle(M.MAV_TYPE_FIXED_WING), said.append) == "plane" and len(said) == 1


def test_the_vehicle_type_numbers_are_mavlinks():
    from mavplan.scenario.vehicles import MAV_TYPES, heartbeat_type

    assert MAV_TYPES == {"multicopter": M.MAV_TYPE_QUADROTOR, "plane": M.MAV_TYPE_FIXED_WING,
                         "vtol": M.MAV_TYPE_VTOL_RESERVED2}  # 22: VTOL_FIXEDROTOR in today's common.xml
    assert {t: heartbeat_type(n) for t, n in MAV_TYPES.items()} == {t: t for t in MAV_TYPES}
    assert heartbeat_type(M.MAV_TYPE_GCS) is None
