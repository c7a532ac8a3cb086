"""A plane's legs chosen together (mavplan.fly.plane_legs): the heading it arrives with at a start
or goal is chosen so that the leg after it can be flown, every arc of the plane's radius and
clear of the grown obstacles and the area; and the loiter end joined along a free circle's
tangent (mavplan.fly.plane_end). No vehicle."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import shapely

from mavplan.fly.flight_plan import FlightPlanError
from mavplan.fly.plan import plan_flight
from mavplan.fly import plane_legs
from mavplan.fly.plane import PlaneGuidance
from mavplan.fly.plane_end import free_ring_centres, ring_free
from mavplan.fly.plane_flight import climb_yaw
from mavplan.fly.plane_legs import NEAR_M, NEAR_POINTS, RouteError, SearchBudget, arrive_at, common_tangent, \
    near_points, plan_route, run_in_points
from mavplan.fly.plane_route import Router
from mavplan.mission.options import MissionOptions
from mavplan.planning.smoothing.smooth import SmoothOptions
from mavplan.scenario.files import load_scenario
from mavplan.scenario.vehicles import flyable_radius
from mavplan.world.free_space import World

from independent import clearance as path_clearance_to_raw_obstacles
from plane_maps import SITL_PLANE, write

# A hand-made field nobody tuned for: query 0's goal and query 1's start lie 40 m from the east
# edge, with turns of 61 m; a plane that passes the goal heading on east has nowhere to turn.
FIELD_A = Path(__file__).resolve().parent.parent / "benchmarks" / "data" / "plane_maps_unseen" / "plane-field-a.yaml"

OPEN = """\
name: open
origin: {lat: -35.363262, lon: 149.165237, alt: 584.0}
area: [[0, 0], [800, 0], [800, 800], [0, 800]]
vehicle: {type: plane, wingspan: 2.0, altitude: 40.0, speed: 18.0, autopilot: ardupilot}
obstacles:
  - circle: {center: [400, 400], radius: 30}
queries:
  - {start: [100, 100], goal: [700, 700]}
"""


def heading(v) -> np.ndarray:
    return np.asarray(v, float) / np.hypot(*v)


@pytest.fixture(scope="module")
def field_a_plan():
    s = load_scenario(FIELD_A)
    return s, plan_flight(s, "visibility", [0, 1], np.asarray(s.queries[0].start, float), "ardupilot",
                          MissionOptions(), plane=True, vehicle_params=SITL_PLANE, heading_deg=None)


@pytest.mark.parametrize("cw1,cw2", [(True, True), (True, False), (False, True), (False, False)])
def test_the_common_tangent_touches_both_circles_and_runs_their_way_round(cw1, cw2):
    rng = np.random.default_rng(1)
    for _ in range(50):
        c1, c2 = rng.uniform(-200, 200, 2), rng.uniform(-200, 200, 2)
        r = float(rng.uniform(20, 60))
        t = common_tangent(c1, cw1, c2, cw2, r)
        if cw1 != cw2 and np.hypot(*(c2 - c1)) < 2 * r:
            assert t is None  # opposite turns on overlapping circles have no tangent between them
            continue
        p1, p2 = t
        v = p2 - p1
        assert np.hypot(*(p1 - c1)) == pytest.approx(r) and np.hypot(*(p2 - c2)) == pytest.approx(r)
        # square to both radii, and the plane circling clockwise has the centre on its right
        assert abs(np.dot(v, p1 - c1)) < 1e-6 * np.hypot(*v) * r and abs(np.dot(v, p2 - c2)) < 1e-6 * np.hypot(*v) * r
        for c, p, cw in ((c1, p1, cw1), (c2, p2, cw2)):
            side = v[0] * (c - p)[1] - v[1] * (c - p)[0]  # > 0: the centre on the left
            assert (side < 0) == cw


def test_a_way_into_a_point_arrives_on_the_heading_asked_at_the_plane_radius(tmp_path):
    s = load_scenario(write(tmp_path, OPEN, "open"))
    world = World.from_scenario(dataclasses.replace(s, vehicle=dataclasses.replace(s.vehicle, wingspan=12.0)))
    router = Router(s, world, "visibility", 0, None, SmoothOptions(turn_radius=60.0, arc_step_deg=10.0))
    p, d, target = np.array([100.0, 100.0]), heading([1, 0]), np.array([700.0, 700.0])
    for h in (heading([0, -1]), heading([-1, 0]), heading([1, 1]), heading([-1, 1])):
        way = arrive_at(router, p, d, target, h, 60.0)
        assert way is not None and np.allclose(way[0], p) and np.allclose(way[-1], target)
        assert np.allclose(heading(way[1] - way[0]), d, atol=1e-6)
        assert np.allclose(heading(way[-1] - way[-2]), h, atol=1e-6)  # arrives on the heading asked
        assert flyable_radius(way)[0] >= 60.0 * (1 - 1e-3)
        assert world.path_free(way)
    # the obstacle in the middle: a way straight through it is not taken
    way = arrive_at(router, np.array([250.0, 250.0]), heading([1, 1]), np.array([550.0, 550.0]), heading([1, 1]), 60.0)
    assert way is not None and world.path_free(way) and len(way) > 2


def test_field_a_needs_the_arrival_heading_chosen_for_the_leg_after_it(field_a_plan):
    s, _ = field_a_plan
    g = PlaneGuidance.from_params(SITL_PLANE, 18.0, 644.0).with_period(10.0, "the field")
    v = dataclasses.replace(s.vehicle, wingspan=s.vehicle.wingspan + g.margin, max_bank_deg=g.equivalent_bank_deg)
    world = World.from_scenario(dataclasses.replace(s, vehicle=v), altitude=60.0)
    router = Router(dataclasses.replace(s, vehicle=v), world, "visibility", 0, None,
                    SmoothOptions(turn_radius=g.turn_radius, arc_step_deg=10.0))
    start0 = np.asarray(s.queries[0].start, float)
    targets = [np.asarray(x, float) for x in (s.queries[0].goal, s.queries[1].start, s.queries[1].goal)]
    climb = start0 + heading([1, 0]) * 180.0

    def finish(p, d):
        return "end"

    # each leg arriving as its own path does: the goal is passed heading on east, 40 m from the edge
    with pytest.raises(RouteError) as refused:
        plan_route(router, climb, heading([1, 0]), targets, g.turn_radius, finish, search=False)
    assert refused.value.leg == 1  # the transit after query 0's goal
    ways, end = plan_route(router, climb, heading([1, 0]), targets, g.turn_radius, finish)
    assert end == "end" and len(ways) == 3
    for way, target in zip(ways, targets):
        assert np.allclose(way[-1], target) and world.path_free(way)
        assert flyable_radius(way)[0] >= g.turn_radius * (1 - 1e-3)
    for before, after in zip(ways, ways[1:]):  # each leg leaves on the heading the last one arrived with
        assert np.allclose(heading(before[-1] - before[-2]), heading(after[1] - after[0]), atol=1e-6)


def test_field_a_flies_both_queries_keeping_the_wingspan_and_margin_and_the_area(field_a_plan):
    s, p = field_a_plan
    assert [(leg.kind, leg.query) for leg in p.legs][:3] == [("query", 0), ("transit", 1), ("query", 1)]
    # every start and goal is passed exactly (the bars allow 15 m)
    for q in s.queries:
        for x in (q.start, q.goal):
            assert float(np.min(np.hypot(*(p.path - np.asarray(x, float)).T))) < 1e-6
    need = s.vehicle.wingspan + p.margin
    assert path_clearance_to_raw_obstacles(s, p.path) >= need - 1e-6
    assert path_clearance_to_raw_obstacles(s, p.expected_path) >= need - 1e-6  # the loiter ring too
    area = shapely.Polygon(s.area)
    assert area.contains(shapely.LineString(p.expected_path))
    assert shapely.LineString(p.expected_path).distance(area.exterior) >= need - 1e-6
    assert flyable_radius(p.path[1:])[0] >= p.guidance.turn_radius * (1 - 1e-3)
    assert p.end.kind == "loiter" and ring_free(p.world, np.asarray(p.end.centre), p.end.flown)


def test_the_free_ring_centres_are_those_ring_free_accepts(field_a_plan):
    _, p = field_a_plan
    flown = p.guidance.loiter_flown(61.0)
    near = np.array([300.0, 200.0])
    found = free_ring_centres(p.world, flown, near, 250.0)
    assert len(found) and all(ring_free(p.world, c, flown) for c in found)
    assert np.all(np.diff(np.hypot(*(found - near).T)) >= -1e-9)  # nearest first
    rng = np.random.default_rng(3)
    others = near + rng.uniform(-250, 250, (150, 2))
    others = others[np.hypot(*(others - near).T) <= 250.0]
    got = {tuple(c) for c in np.round(found, 6)}
    for c in others:  # off the grid: every free one lies within a grid step of one found
        if ring_free(p.world, c, (flown[0] - 8.0, flown[1] + 8.0)):
            assert np.min(np.hypot(*(found - c).T)) <= 10.0 * math.sqrt(0.5) + 1e-6
    assert got


def test_a_corner_no_turn_fits_is_refused_saying_no_heading_works(tmp_path, monkeypatch):
    monkeypatch.setattr(plane_legs, "BUDGET", 800)  # (the search stops there; quicker, the same refusal)
    corner = OPEN.replace("[400, 400], radius: 30", "[640, 640], radius: 30").replace(
        "queries:\n  - {start: [100, 100], goal: [700, 700]}",
        "queries:\n  - {start: [100, 400], goal: [400, 400]}\n  - {start: [775, 775], goal: [100, 100]}")
    s = load_scenario(write(tmp_path, corner, "corner"))
    with pytest.raises(FlightPlanError) as refused:
        plan_flight(s, "visibility", [0, 1], np.asarray(s.queries[0].start, float), "ardupilot", MissionOptions(),
                    plane=True, vehicle_params=SITL_PLANE, heading_deg=90.0)
    msg = str(refused.value)  # the start is passed, but nothing flyable goes on from there to the goal
    assert "no way into query 1's goal (100, 100)" in msg and "from where it passes query 1's start" in msg, msg
    assert "within 8 m of it" in msg and "the search stopped after" in msg and "\n" not in msg


def test_field_c_flies_through_its_corner_start_aiming_at_the_turn_in():
    """Its query 1 starts 60 m from two edges beside a block, with turns of 67 m: the way in comes
    round the block into a turn through the start (a planned path aimed at the turn's run-in
    point); every start and goal passed, the wingspan and margin kept, in the area."""
    s = load_scenario(FIELD_A.with_name("plane-field-c.yaml"))
    p = plan_flight(s, "visibility", [0, 1], np.asarray(s.queries[0].start, float), "ardupilot", MissionOptions(),
                    plane=True, vehicle_params=SITL_PLANE, heading_deg=None)
    for q in s.queries:
        for x in (q.start, q.goal):
            assert float(np.min(np.hypot(*(p.path - np.asarray(x, float)).T))) <= NEAR_M + 1e-6
    assert max(leg.passed_m for leg in p.legs) <= NEAR_M + 1e-6
    assert path_clearance_to_raw_obstacles(s, p.expected_path) >= s.vehicle.wingspan + p.margin - 1e-6
    assert shapely.Polygon(s.area).contains(shapely.LineString(p.expected_path))
    assert flyable_radius(p.path[1:])[0] >= p.guidance.turn_radius * (1 - 1e-3)


def near_goal(tmp_path):
    """OPEN with its goal 10 m from the obstacle: inside the tracking margin (the obstacles grown by
    the wingspan 2 and a margin of 10 m), so no way passes it exactly."""
    return load_scenario(write(tmp_path, OPEN.replace("goal: [700, 700]", "goal: [400, 360]"), "near"))


def test_near_points_are_free_within_8_m_nearest_first(tmp_path):
    s = near_goal(tmp_path)
    world = World.from_scenario(dataclasses.replace(s, vehicle=dataclasses.replace(s.vehicle, wingspan=12.0)))
    goal = np.array([400.0, 360.0])
    assert not world.points_free(goal[None])[0]
    pts = near_points(world, goal)
    assert 0 < len(pts) <= NEAR_POINTS and bool(world.points_free(pts).all())
    miss = np.hypot(*(pts - goal).T)
    assert np.all(miss <= NEAR_M + 1e-9) and np.all(np.diff(miss) >= -1e-9)
    assert np.all(pts[:, 1] < goal[1])  # away from the obstacle


def test_a_goal_no_way_passes_exactly_is_passed_within_8_m_and_the_plan_says_so(tmp_path):
    s = near_goal(tmp_path)
    p = plan_flight(s, "visibility", [0], np.asarray(s.queries[0].start, float), "ardupilot", MissionOptions(),
                    plane=True, vehicle_params=SITL_PLANE, heading_deg=None)
    goal = np.asarray(s.queries[0].goal, float)
    query = next(leg for leg in p.legs if leg.kind == "query")
    passed = query.path[-1]
    assert 0 < query.passed_m <= NEAR_M + 1e-9 and query.passed_m == pytest.approx(np.hypot(*(passed - goal)))
    assert p.world.path_free(p.path) and bool(p.world.points_free(passed[None])[0])
    assert path_clearance_to_raw_obstacles(s, p.expected_path) >= s.vehicle.wingspan + p.margin - 1e-6
    assert flyable_radius(p.path[1:])[0] >= p.guidance.turn_radius * (1 - 1e-3)
    # the end begins where the goal was passed, and the plan says how far off it is
    assert any(f"query 0's goal (400, 360) is passed {query.passed_m:.1f} m from it" in n for n in p.notes)


def test_the_search_stops_on_its_budget_and_says_so(tmp_path):
    s = near_goal(tmp_path)
    world = World.from_scenario(dataclasses.replace(s, vehicle=dataclasses.replace(s.vehicle, wingspan=12.0)))
    router = Router(s, world, "visibility", 0, None, SmoothOptions(turn_radius=60.0, arc_step_deg=10.0))
    targets = [np.array([400.0, 360.0]), np.array([700.0, 700.0])]
    budget = SearchBudget(limit=5)
    with pytest.raises(RouteError) as stopped:
        plan_route(router, np.array([100.0, 100.0]), heading([1, 0]), targets, 60.0, lambda p, d: "end",
                   budget=budget)
    assert stopped.value.spent and stopped.value.used > 5 and budget.spent
    # with the budget it needs, the same route is found (the goal passed within 8 m)
    ways, end = plan_route(router, np.array([100.0, 100.0]), heading([1, 0]), targets, 60.0, lambda p, d: "end")
    assert end == "end" and 0 < np.hypot(*(ways[0][-1] - targets[0])) <= NEAR_M + 1e-9
    assert np.allclose(ways[1][0], ways[0][-1]) and np.allclose(ways[1][-1], targets[1])


def test_a_suggested_yaw_has_a_free_climb_out_half_a_degree_either_side(tmp_path):
    """The first leg's own bearing, rounded, can graze an obstacle on the climb-out (plane-field-d:
    124 degrees did, 123 does not): the yaw suggested is the nearest whole degree that is free."""
    text = OPEN.replace("circle: {center: [400, 400], radius: 30}",
                        "polygon: [[200, 400], [260, 400], [260, 460], [200, 460]]")
    s = load_scenario(write(tmp_path, text, "graze"))
    world = World.from_scenario(s)
    here = np.array([100.0, 400.0])

    def free(yaw: float) -> bool:
        end = here + np.array([math.sin(math.radians(yaw)), math.cos(math.radians(yaw))]) * 150.0
        return bool(world.segments_free(here[None], end[None])[0])

    assert not free(90.0)
    yaw = climb_yaw(world, here, 90.2, 150.0)
    assert yaw is not None and 90 < yaw <= 100 and isinstance(yaw, int)
    assert free(yaw - 0.5) and free(yaw) and free(yaw + 0.5) and not free(yaw - 1.5)
    assert climb_yaw(world, here, 90.2, 150.0, within=0) is None


@pytest.mark.parametrize("cw", [True, False])
def test_run_in_points_lie_on_the_turn_into_the_point_before_it(cw):
    target, h, r = np.array([100.0, 50.0]), heading([1, 2]), 40.0
    centre = target + r * (np.array([h[1], -h[0]]) if cw else np.array([-h[1], h[0]]))
    for via, sweep in zip(run_in_points(target, h, r, cw), (90.0, 180.0)):
        assert np.hypot(*(via - centre)) == pytest.approx(r)
        assert np.hypot(*(via - target)) == pytest.approx(2 * r * math.sin(math.radians(sweep) / 2))
        # flown on round the circle the way the plane turns, it comes to the target: so it lies behind
        step = -1e-3 if cw else 1e-3  # clockwise: angles fall
        a = math.atan2(*(via - centre)[::-1]) + step
        ahead = centre + r * np.array([math.cos(a), math.sin(a)])
        assert np.dot(ahead - via, target - via) > 0 or sweep == 180.0
