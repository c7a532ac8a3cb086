"""Homotopy classes and alternative routes round obstacles."""

import numpy as np

from mavplan.planners.homotopy import same_class, winding_numbers
from mavplan.planning.pipeline import plan_scenario
from mavplan.scenario.files import load_scenario
from mavplan.world.free_space import World

OPTIMUM_Q2 = 100.181  # planner-anchors.md, query 2 of the paper scenario


def test_winding_numbers_of_a_square():
    square = np.array([[0, 0], [2, 0], [2, 2], [0, 2]], float)
    pts = np.array([[1, 1], [3, 1], [-1, -1]], float)
    assert winding_numbers(square, pts).tolist() == [1, 0, 0]
    assert winding_numbers(square[::-1], pts).tolist() == [-1, 0, 0]


def test_paths_either_side_of_an_obstacle_are_different_classes():
    obstacle = np.array([[5.0, 0.0]])
    below = np.array([[0, 0], [5, -2], [10, 0]], float)
    above = np.array([[0, 0], [5, 2], [10, 0]], float)
    far_below = np.array([[0, 0], [3, -4], [7, -5], [10, 0]], float)
    assert not same_class(below, above, obstacle)
    assert same_class(below, far_below, obstacle)
    assert same_class(below, above, np.zeros((0, 2)))


def test_voronoi_recovers_from_a_roadmap_that_ranks_the_wrong_side_first():
    """Seed 7, query 2: the Voronoi graph's shortest route goes the longer way round (3.7 %
    over the optimum after smoothing); the alternative route fixes it."""
    s = load_scenario(None)
    w = World.from_scenario(s)
    (r,) = plan_scenario(s, w, "voronoi", queries=[2], seed=7)
    assert r.found
    assert r.smoothed_length_m <= OPTIMUM_Q2 * 1.001
