"""The exact planner's fast machinery against the plain versions it replaces.

* bitangent pairs by line-angle bins == every corner pair tested (visgraph.all_tangent_pairs);
* the sight-line grid == shapely's covers(), on random segments and on the awkward ones
  (along boundary edges, through vertices, along grid lines, between collinear corners);
* the reduced visibility graph == the all-pairs graph, and the planner's lengths == those of
  the planner on the all-pairs graph (``pairs: all``, the O(corners^2) original), to 1e-9;
* the planner's paths pass the independent safety check, and on a small map its optimum is
  bracketed by the independent reference.
The speed bars are measured in benchmarks/bench_exact.py, not here.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import shapely

import independent as ind
from mavplan.scenario.generate import generate_scenario
from mavplan.planning.pipeline import run_planner
from mavplan.scenario.files import load_scenario
from mavplan.world.sightlines import SightLines, cells_touched
from mavplan.world.visgraph import (all_pairs_corner_visibility_graph, all_tangent_pairs, bitangent_pairs, corner_nodes,
                              corner_visibility_graph, tangent_pairs)
from mavplan.world.free_space import SAFETY_EPS, World
from mavplan.world.geometry import Corners

BUILTIN = ["paper.yaml", "city.yaml", "maze.yaml"]


MISSIONS = Path(__file__).resolve().parent.parent / "missions"


def builtin(name):
    s = load_scenario(str(MISSIONS / name))
    return s, World.from_scenario(s)


def generated(seed, n=30, size=300.0, coverage=0.25):
    s = generate_scenario(n, size, 3, seed=seed, coverage=coverage)
    return s, World.from_scenario(s)


WORLDS = {**{n: (lambda n=n: builtin(n)) for n in BUILTIN},
          **{f"generated-{k}": (lambda k=k: generated(k)) for k in range(3)}}


@pytest.fixture(scope="module", params=sorted(WORLDS))
def case(request):
    return WORLDS[request.param]()


def _keys(pairs, n):
    pairs = np.sort(np.asarray(pairs).reshape(-1, 2), axis=1)
    return np.unique(pairs[:, 0] * n + pairs[:, 1])


def test_bitangent_pairs_are_every_tangent_pair(case):
    _, world = case
    c = world.corners
    n = len(c.xy)
    i, j = all_tangent_pairs(c.xy, np.ones(n, bool), c.prev, c.next)
    fast = bitangent_pairs(c)
    assert len(fast) == len(_keys(fast, n)), "a pair listed twice"
    np.testing.assert_array_equal(_keys(fast, n), _keys(np.stack([i, j], 1), n))
    assert len(fast) > n  # not trivially empty: boundary edges and bitangents


def test_tangent_pairs_with_other_nodes_are_the_all_pairs_ones(case):
    """The smoother's node sets: corners plus path vertices that accept any direction."""
    _, world = case
    rng = np.random.default_rng(8)
    c = world.corners
    pick = rng.choice(len(c.xy), min(len(c.xy), 300), replace=False)
    extra = world.sample_free(12, rng)
    xy, is_corner, prev, nxt = corner_nodes(Corners(c.xy[pick], c.prev[pick], c.next[pick]), extra)
    expected = _keys(np.stack(all_tangent_pairs(xy, is_corner, prev, nxt), 1), len(xy))
    got = np.stack(tangent_pairs(xy, is_corner, prev, nxt), 1)
    assert len(got) == len(_keys(got, len(xy)))
    np.testing.assert_array_equal(_keys(got, len(xy)), expected)


@pytest.mark.parametrize("bins", [1, 7, 64, 1024])
def test_bitangent_pairs_do_not_depend_on_the_binning(bins):
    _, world = generated(5)
    c = world.corners
    n = len(c.xy)
    np.testing.assert_array_equal(_keys(bitangent_pairs(c, bins=bins), n), _keys(bitangent_pairs(c), n))


def test_reduced_graph_is_the_all_pairs_graph(case):
    scenario, world = case
    n = len(world.corners.xy)
    fast, fast_len = corner_visibility_graph(world)
    plain = World.from_scenario(scenario)
    plain.sight_lines_min_work = math.inf
    slow, _ = all_pairs_corner_visibility_graph(plain)
    np.testing.assert_array_equal(_keys(fast, n), _keys(slow, n))
    np.testing.assert_allclose(fast_len, np.linalg.norm(world.corners.xy[fast[:, 0]] - world.corners.xy[fast[:, 1]],
                                                        axis=1))


def test_lengths_equal_the_all_pairs_planner(case):
    scenario, world = case
    run = run_planner(scenario, world, "visibility")
    plain = World.from_scenario(scenario)
    plain.sight_lines_min_work = math.inf  # shapely for every segment check, as originally
    reference = run_planner(scenario, plain, "visibility", params={"pairs": "all"})
    assert len(run.results) == len(scenario.queries) > 0
    for r, ref, q in zip(run.results, reference.results, scenario.queries):
        assert r.found == ref.found
        if not ref.found:
            continue
        assert r.length_m == pytest.approx(ref.length_m, rel=1e-9)
        ind.assert_safe(scenario, r.path, q.start, q.goal, f"visibility q{r.query}")
        ind.assert_safe(scenario, r.smoothed, q.start, q.goal, f"visibility q{r.query} smoothed")


def test_optimum_is_bracketed_by_the_independent_reference():
    scenario, world = generated(1, n=8, size=120.0)
    run = run_planner(scenario, world, "visibility")
    cons, gen = ind.Reference(scenario, conservative=True), ind.Reference(scenario, conservative=False)
    for r, q in zip(run.results, scenario.queries):
        hi, _ = cons.shortest(q.start, q.goal)
        lo, _ = gen.shortest(q.start, q.goal)
        assert r.found
        # the model keeps SAFETY_EPS more than the wingspan: up to that much per radian turned
        assert lo - 1e-9 <= r.length_m <= hi + 1e-4 * hi + 2 * math.pi * SAFETY_EPS


# --------------------------------------------------------------------------- sight lines


def _shapely(world, a, b):
    return shapely.covers(world.free, shapely.linestrings(np.stack([a, b], axis=1)))


def _awkward_segments(world, sight, rng):
    """Segments where rounding decides: between boundary vertices (along edges, through
    vertices, collinear runs), along grid lines, and short ones inside one cell."""
    coords = np.unique(shapely.get_coordinates(world.free.boundary), axis=0)
    k = min(len(coords), 160)
    v = coords[rng.choice(len(coords), k, replace=False)]
    i, j = np.triu_indices(k, 1)
    a, b = [v[i]], [v[j]]
    # boundary edges themselves, reversed, and extended through their far end
    rings = shapely.get_rings(shapely.get_parts(world.free))
    xy, ring = shapely.get_coordinates(rings, return_index=True)
    same = np.flatnonzero(ring[1:] == ring[:-1])[:400]
    c, d = xy[same], xy[same + 1]
    a += [c, d, c]
    b += [d, c, d + (d - c)]
    # along grid lines and through grid corners
    g, lo = sight.g, sight.lo
    n = 400
    gx = lo[0] + g * np.round((rng.uniform(*world.bounds[[0, 2]], n) - lo[0]) / g)
    gy = lo[1] + g * np.round((rng.uniform(*world.bounds[[1, 3]], n) - lo[1]) / g)
    a += [np.c_[gx, rng.uniform(*world.bounds[[1, 3]], n)], np.c_[gx, gy]]
    b += [np.c_[gx, rng.uniform(*world.bounds[[1, 3]], n)], np.c_[gx + 5 * g, gy + 5 * g]]
    # tiny segments
    p = rng.uniform(world.bounds[:2], world.bounds[2:], (n, 2))
    a += [p]
    b += [p + rng.normal(0, 0.1 * g, (n, 2))]
    return np.concatenate(a), np.concatenate(b)


def test_sight_lines_agree_with_shapely(case):
    _, world = case
    sight = world.sight_lines
    rng = np.random.default_rng(3)
    lo, hi = world.bounds[:2], world.bounds[2:]
    n = 4000
    a = rng.uniform(lo, hi, (n, 2))
    b = np.where(rng.random((n, 1)) < 0.5, rng.uniform(lo, hi, (n, 2)), a + rng.normal(0, 0.05 * (hi - lo), (n, 2)))
    corners = world.corners.xy
    ci, cj = rng.integers(0, len(corners), (2, n))
    for a_, b_ in ((a, b), (corners[ci], corners[cj]), (a, corners[cj]), _awkward_segments(world, sight, rng)):
        expected = _shapely(world, a_, b_)
        np.testing.assert_array_equal(sight.segments_free(a_, b_), expected)
    assert 0 < expected.sum() < len(expected)


def test_sight_lines_with_a_coarse_and_a_fine_grid_agree():
    _, world = builtin("city.yaml")
    rng = np.random.default_rng(4)
    corners = world.corners.xy
    i, j = rng.integers(0, len(corners), (2, 5000))
    a, b = corners[i], corners[j]
    expected = _shapely(world, a, b)
    for cell in (0.3, 7.0, 40.0):
        np.testing.assert_array_equal(SightLines(world.free, cell).segments_free(a, b), expected)


def test_cells_touched_covers_every_cell_a_segment_meets():
    """Each cell that a dense sampling of the segment visits is listed (and no far cell)."""
    rng = np.random.default_rng(6)
    p = rng.uniform(0, 20, (300, 2))
    q = p + rng.normal(0, 6, (300, 2))
    q[:40, 0] = p[:40, 0]  # vertical
    q[40:80, 1] = p[40:80, 1]  # horizontal
    p[80:100] = np.round(p[80:100])  # through grid corners
    q[80:100] = p[80:100] + np.array([3.0, 3.0])
    s, i, j = cells_touched(p, q, 1e-9)
    listed = set(zip(s.tolist(), i.tolist(), j.tolist()))
    t = np.linspace(0, 1, 2001)
    for k in range(len(p)):
        pts = p[k] + t[:, None] * (q[k] - p[k])
        for ci, cj in {(int(x), int(y)) for x, y in np.floor(pts)}:
            assert (k, ci, cj) in listed
        # nothing listed farther than a cell from the segment
        mine = [(ci, cj) for (kk, ci, cj) in listed if kk == k]
        centres = np.array(mine, float) + 0.5
        d = ind.point_segment_distance(p[k][None], q[k][None], centres)[0]
        assert d.max() <= np.sqrt(0.5) + 1e-6
