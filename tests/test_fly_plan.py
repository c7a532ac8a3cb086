"""The flight plan of `mavplan fly` (mavplan.fly.plan), without a vehicle: the tracking margin
holds everywhere but on the short hops to a start or goal that lies within it."""

from __future__ import annotations

import numpy as np
import pytest

from mavplan.fly.flight_plan import FlightPlanError
from mavplan.fly.plan import ARRIVAL_HOPS_M, OVERSHOOT_M, Hops, plan_flight
from mavplan.scenario.files import load_scenario
from mavplan.world.free_space import World

from independent import clearance as path_clearance_to_raw_obstacles


@pytest.fixture(scope="module")
def paper():
    return load_scenario(None)


def test_the_margin_holds_everywhere_but_on_the_hop_to_a_tight_goal(paper):
    """Query 1's goal is 2.83 m from an obstacle: with PX4's 1.5 m margin (3.5 m in all), only
    the last hop to it comes nearer than wingspan + margin, and that hop keeps the wingspan."""
    plan = plan_flight(paper, "visibility", [0, 1, 2, 3, 4], np.asarray(paper.queries[0].start, float), "px4")
    assert plan.margin == 1.5
    wingspan = paper.vehicle.wingspan
    goal1 = np.asarray(paper.queries[1].goal, float)
    path = plan.path
    tight = [i for i in range(len(path) - 1)
             if path_clearance_to_raw_obstacles(paper, path[i:i + 2]) < wingspan + plan.margin]
    # only the segments that end or start at query 1's goal (there and, for the transit, back)
    assert tight and all(np.allclose(path[i], goal1) or np.allclose(path[i + 1], goal1) for i in tight)
    for i in tight:
        hop = path[i:i + 2]
        assert path_clearance_to_raw_obstacles(paper, hop) >= wingspan
        if np.allclose(hop[0], goal1):  # leaving the goal: the shortest way out of the margin
            assert np.hypot(*(hop[1] - hop[0])) < plan.margin
        else:  # coming in: along the obstacle's edge, at most the longest hop looked at
            assert np.hypot(*(hop[1] - hop[0])) <= max(ARRIVAL_HOPS_M) + 1e-9
    query1 = next(leg for leg in plan.legs if leg.kind == "query" and leg.query == 1)
    assert np.allclose(query1.path[-1], goal1) and np.allclose(query1.path[0], paper.queries[1].start)


def test_a_tight_goal_is_come_into_along_the_obstacle_so_that_an_overshoot_runs_away_from_it(paper):
    """Query 1's goal is 2.83 m from the corner of obstacles[1] (wingspan 2 m, PX4 margin 1.5 m):
    the hop into it comes along the obstacle, and a vehicle that runs on past the goal by
    OVERSHOOT_M in the hop's direction ends farther from every obstacle than the goal is, not
    nearer (the nearest-point hop it replaces ran straight at the corner)."""
    import dataclasses

    plan = plan_flight(paper, "visibility", [1], np.asarray(paper.queries[1].start, float), "px4")
    goal = np.asarray(paper.queries[1].goal, float)
    leg = next(leg for leg in plan.legs if leg.kind == "query")
    hop_start, end = leg.path[-2], leg.path[-1]
    assert np.allclose(end, goal)
    way = (goal - hop_start) / np.hypot(*(goal - hop_start))
    past = goal + OVERSHOOT_M * way
    at_goal = path_clearance_to_raw_obstacles(paper, goal[None])
    assert path_clearance_to_raw_obstacles(paper, np.stack([goal, past])) >= at_goal - 1e-9
    assert path_clearance_to_raw_obstacles(paper, past[None]) > at_goal
    grown = World.from_scenario(dataclasses.replace(paper, vehicle=dataclasses.replace(paper.vehicle, wingspan=3.5)))
    nearest = Hops(grown, World.from_scenario(paper)).entry(goal)
    old_way = (goal - nearest) / np.hypot(*(goal - nearest))
    assert path_clearance_to_raw_obstacles(paper, (goal + OVERSHOOT_M * old_way)[None]) < at_goal
    # the hop and the metres before it are flown at HOP_SPEED
    assert leg.slow_from is not None and leg.slow_from <= leg.last - 1


def test_a_point_inside_the_wingspan_has_no_entry(paper):
    import dataclasses

    grown = World.from_scenario(dataclasses.replace(paper, vehicle=dataclasses.replace(paper.vehicle, wingspan=3.5)))
    hops = Hops(grown, World.from_scenario(paper))
    assert hops.entry(np.array([30.0, 40.0])) is None  # the circle's centre
    free = np.array([5.0, 95.0])
    assert np.array_equal(hops.entry(free), free)
    e = hops.entry(np.asarray(paper.queries[1].goal, float))
    assert e is not None and bool(grown.points_free(e[None])[0])


def test_a_vehicle_inside_the_wingspan_is_refused(paper):
    with pytest.raises(FlightPlanError, match="outside the free space"):
        plan_flight(paper, "visibility", [0], np.array([30.0, 40.0]), "px4")


def _bearing(a, b) -> float:
    return float(np.degrees(np.arctan2(b[0] - a[0], b[1] - a[1])) % 360.0)


def test_a_px4_copter_faces_each_leg_and_ardupilot_keeps_its_own_yaw(paper):
    import dataclasses
    import math

    from mavplan.dialect import MAV

    here = np.asarray(paper.queries[0].start, float)
    px4 = plan_flight(paper, "visibility", [0], here, "px4")
    wps = [(k, it) for k, it in enumerate(px4.mission.mission) if it.command == MAV.MAV_CMD_NAV_WAYPOINT]
    seq_of_point = {int(s): i for i, s in enumerate(px4.mission.point_seq) if s >= 0}
    checked = 0
    for k, it in wps:
        i = seq_of_point.get(k)
        if i is None or i + 1 >= len(px4.path):
            continue
        # param4 is the heading of the leg that leaves the waypoint (0 north, clockwise)
        assert it.param4 == pytest.approx(_bearing(px4.path[i], px4.path[i + 1]), abs=1e-6)
        checked += 1
    assert checked >= 3
    ardupilot = plan_flight(paper, "visibility", [0], here, "ardupilot")
    path_items = [ardupilot.mission.mission[int(s)] for s in ardupilot.mission.point_seq if s >= 0]
    assert len(path_items) >= 3 and all(math.isnan(it.param4) for it in path_items)
    # a heading the scenario gives is kept
    fixed = dataclasses.replace(paper, mission=dataclasses.replace(paper.mission, yaw=90.0))
    told = plan_flight(fixed, "visibility", [0], here, "px4")
    assert {told.mission.mission[int(s)].param4 for s in told.mission.point_seq if s >= 0} == {90.0}


def test_the_hop_to_a_tight_goal_and_the_metres_before_it_are_flown_slowly(paper):
    """PX4 SIH ran 1.3 m past a hop's start when it came at 3 m/s. The mission slows to
    HOP_SPEED on a point on the last leg HOP_APPROACH_M before the hop (the path is unchanged),
    flies the hop slowly, and takes its own speed again after the goal."""
    from mavplan.fly.plan import HOP_APPROACH_M, HOP_SPEED
    from mavplan.dialect import MAV

    plan = plan_flight(paper, "visibility", [0, 1, 2, 3, 4], np.asarray(paper.queries[0].start, float), "px4")
    items = plan.mission.mission
    seq = [int(s) for s in plan.mission.point_seq]
    query1 = next(leg for leg in plan.legs if leg.kind == "query" and leg.query == 1)
    goal, entry, slow = query1.last, query1.last - 1, query1.slow_from
    assert slow == entry - 1 and np.allclose(plan.path[goal], paper.queries[1].goal)
    # the slow point lies on the straight way to the hop's start, HOP_APPROACH_M before it, or
    # is the corner before that when the last leg is shorter than HOP_APPROACH_M + 1 m
    before, w, e = plan.path[slow - 1], plan.path[slow], plan.path[entry]
    added = bool(np.isclose(np.hypot(*(e - w)), HOP_APPROACH_M))
    if added:
        (ux, uy), (vx, vy) = w - before, e - before
        assert abs(ux * vy - uy * vx) < 1e-6 * np.hypot(vx, vy) ** 2  # collinear
    else:
        assert np.hypot(*(e - w)) <= HOP_APPROACH_M + 1.0

    def speed_between(a: int, b: int) -> list[float]:
        return [it.param2 for it in items[seq[a] + 1:seq[b]] if it.command == MAV.MAV_CMD_DO_CHANGE_SPEED]

    assert speed_between(slow, entry) == [HOP_SPEED]  # from the slow point on
    assert speed_between(entry, goal) == []  # the hop too
    assert speed_between(slow - 1, slow) == []  # not before
    assert speed_between(goal, goal + 1) == [3.0]  # PX4's mission speed again after the goal
    changes = [it.param2 for it in items if it.command == MAV.MAV_CMD_DO_CHANGE_SPEED]
    assert changes == [3.0, HOP_SPEED, 3.0]  # query 1's goal is the map's only tight end
    if added:  # the flight's path is the planned one: the slow point adds no corner (and no stop)
        assert items[seq[slow]].param1 == 0.0
