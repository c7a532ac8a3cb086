"""Honest no-path answers: free space decides whether a path exists, not the planner.

The truth is the independent reference (tests/independent.py): its conservative and generous
free spaces bracket the true one, so "conservative connects" means a path exists and
"generous does not connect" means none does.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import independent as ind
from mavplan.planning.pipeline import plan_scenario
from mavplan.planners import available
from mavplan.scenario.files import parse_scenario
from mavplan.world.free_space import World

ORIGIN = {"lat": -35.363262, "lon": 149.165237, "alt": 584.0}


def make(obstacles, queries, size=100.0):
    doc = {"name": "t", "origin": ORIGIN, "area": [[0, 0], [size, 0], [size, size], [0, size]],
           "vehicle": {"wingspan": 2.0}, "obstacles": obstacles, "queries": queries}
    s = parse_scenario(doc)
    return s, World.from_scenario(s)


def box(x0, y0, x1, y1):
    return {"polygon": [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]}


def ring(cx, cy, half=10.0, t=2.0):
    return [box(cx - half, cy - half, cx + half, cy - half + t), box(cx - half, cy + half - t, cx + half, cy + half),
            box(cx - half, cy - half, cx - half + t, cy + half), box(cx + half - t, cy - half, cx + half, cy + half)]


def test_walled_in_goal_names_the_walls_for_every_planner():
    s, w = make([box(10, 80, 20, 90), *ring(70, 70)], [{"start": [10, 10], "goal": [70, 70]}])
    q = s.queries[0]
    assert not ind.Reference(s, conservative=False).connects(q.start, q.goal)
    sep = w.regions.separation(q.start, q.goal)
    assert sep is not None and sep.obstacles == (1, 2, 3, 4) and not sep.area_boundary and sep.enclosed == "goal"
    for name in available():
        (r,) = plan_scenario(s, w, name)
        assert not r.found and r.no_path_reason == "unreachable", name
        assert r.reason == ("no path exists: the goal is walled in by obstacles[1].polygon, obstacles[2].polygon, "
                            "obstacles[3].polygon, obstacles[4].polygon (grown by the 2 m wingspan)")
        assert r.to_json()["no_path_reason"] == "unreachable"


def test_a_wall_across_the_area_is_named_with_the_boundary():
    s, w = make([box(30, 70, 35, 75), box(48, -5, 52, 49), box(48, 51.5, 52, 105)],
                [{"start": [10, 50], "goal": [90, 50]}])
    sep = w.regions.separation(*[s.queries[0].start, s.queries[0].goal])
    assert sep.obstacles == (1, 2) and sep.area_boundary and sep.enclosed is None
    assert sep.describe(w) == ("no path exists: obstacles[1].polygon, obstacles[2].polygon (grown by the 2 m "
                               "wingspan) and the area boundary cut the start off from the goal")


def test_nested_walls_name_the_inner_ones():
    s, w = make([*ring(50, 50, half=30.0), *ring(50, 50, half=12.0)], [{"start": [5, 5], "goal": [50, 50]}])
    sep = w.regions.separation((5, 5), (50, 50))
    assert sep.enclosed == "goal" and sep.obstacles == (4, 5, 6, 7)
    # between the rings: reachable from neither end
    assert not w.regions.connected((5, 5), (50, 27)) and not w.regions.connected((50, 50), (50, 27))
    assert w.regions.connected((50, 27), (27, 50))


def test_regions_that_touch_at_a_point_are_one():
    """Two free pockets meeting at one vertex: paths may run along the boundary, through it."""
    s, w = make([], [{"start": [10, 10], "goal": [90, 90]}])
    from shapely.geometry import MultiPolygon, Polygon
    touching = MultiPolygon([Polygon([(0, 0), (50, 0), (50, 50), (0, 50)]),
                             Polygon([(50, 50), (100, 50), (100, 100), (50, 100)])])
    w.free = touching
    w._regions = None
    assert w.regions.count == 1 and w.regions.connected((10, 10), (90, 90))


def test_outside_free_space_is_in_no_region():
    s, w = make([box(40, 40, 60, 60)], [{"start": [10, 10], "goal": [90, 90]}])
    assert w.regions.region_of((50, 50)) is None
    assert w.regions.separation((10, 10), (50, 50)) is not None


@pytest.mark.parametrize("planner, params", [("prm", {"preset": "paper", "nodes": 40, "expand": 0}),
                                             ("voronoi", {"preset": "paper", "points": 20})])
def test_a_missed_passage_is_the_planners(planner, params):
    s, w = make([box(48, -5, 52, 46.5), box(48, 53.5, 52, 105)], [{"start": [10, 20], "goal": [90, 80]}])
    q = s.queries[0]
    assert ind.Reference(s).connects(q.start, q.goal)  # conservative free space joins them
    (r,) = plan_scenario(s, w, planner, params=params)
    assert not r.found and r.no_path_reason == "planner"
    assert "a path exists in free space, so the roadmap missed it: try" in r.reason
    assert f"--param {planner}." in r.reason


def test_random_maps_agree_with_the_independent_reference():
    """Many random queries on dense maps: "unreachable" only where the generous free space
    does not connect, "connected" only where a path truly exists (the planner finds it)."""
    from mavplan.scenario.generate import generate_scenario
    checked, unreachable = 0, 0
    for seed in range(4):
        s = generate_scenario(80, 120.0, 6, seed=seed, coverage=0.8)
        w = World.from_scenario(s)
        gen, cons = ind.Reference(s, conservative=False), ind.Reference(s, conservative=True)
        (runs) = plan_scenario(s, w, "visibility")
        for r, q in zip(runs, s.queries):
            connected = w.regions.connected(q.start, q.goal)
            if not gen.connects(q.start, q.goal):
                assert not connected
            if cons.connects(q.start, q.goal):
                assert connected
            assert r.found == connected  # the exact planner and the regions agree
            assert r.found or r.no_path_reason == "unreachable"
            checked += 1
            unreachable += not connected
    assert checked == 24 and 3 <= unreachable <= 21  # both kinds were tested


def test_no_path_message_is_one_line_with_few_names():
    t = 2 * math.pi * np.arange(16) / 16
    circles = [{"circle": {"center": [60 + 12 * math.cos(a), 60 + 12 * math.sin(a)], "radius": 2.8}} for a in t]
    s, w = make(circles, [{"start": [10, 10], "goal": [60, 60]}])
    (r,) = plan_scenario(s, w, "prm")
    assert r.no_path_reason == "unreachable" and "\n" not in r.reason
    assert "obstacles[3].circle and 12 more (grown by" in r.reason
