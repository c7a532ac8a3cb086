"""The flight plan of `mavplan fly` (mavplan.fly.plan), without a vehicle: the tracking margin
holds everywhere but on the short hops to a start or goal that lies within it."""

from __future__ import annotations

import numpy as np
import pytest

from mavplan.fly.plan import FlightPlanError, Hops, plan_flight
from mavplan.scenario import load_scenario
from mavplan.world import World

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
        assert np.hypot(*(hop[1] - hop[0])) < plan.margin
        assert path_clearance_to_raw_obstacles(paper, hop) >= wingspan
    query1 = next(leg for leg in plan.legs if leg.kind == "query" and leg.query == 1)
    assert np.allclose(query1.path[-1], goal1) and np.allclose(query1.path[0], paper.queries[1].start)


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

    from mavplan.mavlink.dialect import MAV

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
    from mavplan.mavlink.dialect import MAV

    plan = plan_flight(paper, "visibility", [0, 1, 2, 3, 4], np.asarray(paper.queries[0].start, float), "px4")
    items = plan.mission.mission
    seq = [int(s) for s in plan.mission.point_seq]
    query1 = next(leg for leg in plan.legs if leg.kind == "query" and leg.query == 1)
    goal, entry, slow = query1.last, query1.last - 1, query1.slow_from
    assert slow == entry - 1 and np.allclose(plan.path[goal], paper.queries[1].goal)
    # the slow point lies on the straight way to the hop's start, HOP_APPROACH_M before it
    before, w, e = plan.path[slow - 1], plan.path[slow], plan.path[entry]
    assert np.hypot(*(e - w)) == pytest.approx(HOP_APPROACH_M)
    (ux, uy), (vx, vy) = w - before, e - before
    assert abs(ux * vy - uy * vx) < 1e-6 * np.hypot(vx, vy) ** 2  # collinear

    def speed_between(a: int, b: int) -> list[float]:
        return [it.param2 for it in items[seq[a] + 1:seq[b]] if it.command == MAV.MAV_CMD_DO_CHANGE_SPEED]

    assert speed_between(slow, entry) == [HOP_SPEED]  # from the slow point on
    assert speed_between(entry, goal) == []  # the hop too
    assert speed_between(slow - 1, slow) == []  # not before
    assert speed_between(goal, goal + 1) == [3.0]  # PX4's mission speed again after the goal
    changes = [it.param2 for it in items if it.command == MAV.MAV_CMD_DO_CHANGE_SPEED]
    assert changes == [3.0, HOP_SPEED, 3.0]  # query 1's goal is the map's only tight end
    # the flight's path is the planned one: the slow point adds no corner (and no stop)
    assert items[seq[slow]].param1 == 0.0
