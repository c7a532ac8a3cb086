"""The segment broad phase must never call a blocked segment free."""

import numpy as np
import pytest
import shapely

from mavplan.scenario.generate import generate_scenario
from mavplan.scenario.files import load_scenario
from mavplan.world.free_space import World


def worlds():
    yield World.from_scenario(load_scenario(None))
    for seed in range(3):
        yield World.from_scenario(generate_scenario(40, 300.0, 2, seed=seed, coverage=0.3))


@pytest.mark.parametrize("world", list(worlds()), ids=lambda w: f"{len(w.obstacles)}obstacles")
def test_lower_bound_never_exceeds_true_distance(world):
    rng = np.random.default_rng(1)
    pts = rng.uniform(world.bounds[:2], world.bounds[2:], (4000, 2))
    bound = world.distance_field.lower_bound(pts)
    inside = world.points_free(pts)
    true = np.where(inside, shapely.distance(world.free.boundary, shapely.points(pts)), 0.0)
    assert (bound <= true + 1e-9).all()
    assert (bound[~inside] == 0).all()
    assert (bound > 0).mean() > 0.3  # the bound is useful, not trivially zero


@pytest.mark.parametrize("world", list(worlds()), ids=lambda w: f"{len(w.obstacles)}obstacles")
def test_broad_phase_agrees_with_exact_test(world):
    rng = np.random.default_rng(2)
    n = 6000
    a = rng.uniform(world.bounds[:2], world.bounds[2:], (n, 2))
    span = 0.1 * float(np.max(world.bounds[2:] - world.bounds[:2]))
    b = a + rng.normal(0.0, span, (n, 2))
    fast = world.segments_free(a, b)
    exact = world._segments_free_exact(a, b)
    assert fast.shape == (n,)
    np.testing.assert_array_equal(fast, exact)
    assert 0 < fast.sum() < n


@pytest.mark.parametrize("world", list(worlds()), ids=lambda w: f"{len(w.obstacles)}obstacles")
def test_cells_decided_by_blocks_are_the_cells_tested_one_by_one(world):
    import math

    field = world.distance_field
    inner = shapely.buffer(world.free, -field.h * math.sqrt(0.5), quad_segs=4)
    ys = field.lo[1] + (np.arange(field.shape[0]) + 0.5) * field.h
    xs = field.lo[0] + (np.arange(field.shape[1]) + 0.5) * field.h
    gx, gy = np.meshgrid(xs, ys)
    one_by_one = shapely.contains_xy(inner, gx.ravel(), gy.ravel()).reshape(field.shape)
    for block in (1, 3, 8, 64):
        np.testing.assert_array_equal(field._cells_inside(inner, field.shape, block), one_by_one)
    assert 0 < one_by_one.mean() < 1
