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
