"""Roadmap planners with their defaults on hard maps; the paper's settings by name.

Lean on purpose (one seed of each hard kind, one planner seed): the full sweep of the bar
(3 map seeds x 3 planner seeds, built-in maps too) is benchmarks/bench_roadmaps.py.
Safety is judged by tests/independent.py; the optimum is the visibility planner's.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import shapely

import independent as ind
from mavplan.planners.graph import ClassRoutes, Graph
from mavplan.scenario.hardmaps import HARD_KINDS, GROW, hard_document, hard_scenario
from mavplan.planners.homotopy import class_weights, ray_crossings, same_class
from mavplan.world.medial import boundary_sites, narrow_points
from mavplan.planning.pipeline import build_rng, plan_scenario, query_rng, run_planner
from mavplan.planners import get_planner
from mavplan.planners.base import PlannerError, parse_params
from mavplan.scenario.files import load_scenario, parse_scenario
from mavplan.world.free_space import World

ROADMAPS = ("prm", "voronoi")
# The original planners' results on the paper scenario (raw, smoothed length; seed 0), as
# computed before the new defaults: `preset: paper` must still give them.
PAPER_SEED0 = {
    "prm": [(113.84236, 112.014271), (72.022425, 67.886665), (103.175726, 100.256881), (94.667311, 93.241287),
            (93.207192, 91.466327)],
    "voronoi": [(131.746129, 112.014271), (83.183336, 67.886665), (123.369085, 100.256881),
                (112.96047, 93.241287), (108.780697, 91.466327)],
}


@pytest.fixture(scope="module", params=HARD_KINDS)
def hard(request):
    s = hard_scenario(request.param, 0)
    w = World.from_scenario(s)
    optimum = [r.length_m for r in run_planner(s, w, "visibility").results]
    return s, w, optimum


@pytest.mark.parametrize("planner", ROADMAPS)
def test_defaults_find_every_path_close_to_the_optimum_on_hard_maps(hard, planner):
    s, w, optimum = hard
    assert all(o is not None for o in optimum)  # every hard-map query has a path
    for r, q, best in zip(plan_scenario(s, w, planner), s.queries, optimum):
        assert r.found, f"{s.name} q{r.query}: {r.reason}"
        ind.assert_safe(s, r.path, q.start, q.goal, f"{planner} {s.name} q{r.query} raw")
        ind.assert_safe(s, r.smoothed, q.start, q.goal, f"{planner} {s.name} q{r.query} smoothed")
        assert r.smoothed_length_m <= 1.02 * best, (s.name, r.query, r.smoothed_length_m / best)


@pytest.mark.parametrize("planner", ROADMAPS)
def test_a_passage_one_wingspan_wide_is_found(planner):
    """The narrowest passage the defaults promise: one wingspan of room for the centre line."""
    gap = 2.0 + 2 * GROW  # free width 2 m = one wingspan
    for y in (23.0, 51.7, 78.2):
        doc = hard_document("passage", 0)
        doc["obstacles"] = [{"polygon": [[48, -5], [52, -5], [52, y - gap / 2], [48, y - gap / 2]]},
                            {"polygon": [[48, y + gap / 2], [52, y + gap / 2], [52, 105], [48, 105]]}]
        doc["queries"] = [{"start": [10, y + 12 if y < 50 else y - 12], "goal": [90, y - 15 if y > 50 else y + 15]}]
        s = parse_scenario(doc)
        w = World.from_scenario(s)
        assert w.regions.connected(s.queries[0].start, s.queries[0].goal)
        (r,) = plan_scenario(s, w, planner)
        assert r.found, f"gap at y={y}: {r.reason}"
        ind.assert_safe(s, r.smoothed, s.queries[0].start, s.queries[0].goal, f"{planner} gap {y}")


def test_hard_maps_are_what_they_claim():
    for kind in HARD_KINDS:
        for seed in range(3):
            assert hard_document(kind, seed) == hard_document(kind, seed)  # reproducible
    # the passage's free width is one to three wingspans
    for seed in range(5):
        w = World.from_scenario(hard_scenario("passage", seed))
        wall = hard_document("passage", seed)["obstacles"][0]["polygon"]
        x = (wall[0][0] + wall[1][0]) / 2  # down the middle of the wall
        ys = np.linspace(0, 100, 20001)
        inside = w.points_free(np.c_[np.full_like(ys, x), ys])
        runs = np.diff(np.r_[0, inside.astype(int), 0])
        widths = (np.flatnonzero(runs == -1) - np.flatnonzero(runs == 1)) * (ys[1] - ys[0])
        assert len(widths) == 2  # the narrow gap and the wide one
        assert 2.0 - 0.02 <= widths.min() <= 6.0 + 0.02, widths
    with pytest.raises(ValueError, match="unknown hard map kind"):
        hard_document("maze")


# --------------------------------------------------------------------------- presets


def test_paper_preset_gives_the_original_planners_results():
    s = load_scenario(None)
    assert s.planners == {"prm": {"preset": "paper", "nodes": 1500}, "voronoi": {"preset": "paper", "points": 1000}}
    w = World.from_scenario(s)
    for planner, expected in PAPER_SEED0.items():
        got = [(r.length_m, r.smoothed_length_m) for r in run_planner(s, w, planner, seed=0).results]
        np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-6)


def test_presets_expand_and_explicit_parameters_win():
    prm = get_planner("prm")
    p = parse_params(prm, {"preset": "paper"}, "x")
    assert (p.nodes, p.narrow, p.alternatives, p.alternative_search) == (1500, False, 2, "via")
    p = parse_params(prm, {"preset": "paper", "nodes": 300}, "x")
    assert p.nodes == 300 and p.narrow is False
    assert parse_params(get_planner("voronoi"), {"preset": "paper"}, "x").sites == "random"
    defaults = parse_params(prm, {}, "x")
    assert defaults.narrow and defaults.alternative_search == "classes"
    with pytest.raises(PlannerError, match="unknown preset 'fast'.*presets: paper"):
        parse_params(prm, {"preset": "fast"}, "planners.prm")


def test_the_defaults_differ_from_the_paper_on_the_paper_map():
    """Without the pinned section, the paper map gets the new defaults (and still optimal paths)."""
    s = dataclasses.replace(load_scenario(None), planners={})
    w = World.from_scenario(s)
    optimum = [r.length_m for r in run_planner(s, w, "visibility").results]
    run = run_planner(s, w, "voronoi")
    assert run.planner.params.sites == "boundary"
    for r, best in zip(run.results, optimum):
        assert r.smoothed_length_m <= 1.02 * best


# --------------------------------------------------------------------------- homotopy classes


def test_ray_signatures_tell_classes_apart_as_winding_numbers_do():
    rng = np.random.default_rng(1)
    pts = rng.uniform(0, 10, (6, 2))
    w = class_weights(len(pts))
    s, g = np.array([0.0, 5.0]), np.array([10.0, 5.0])
    agree = 0
    for _ in range(500):
        a = np.concatenate([s[None], rng.uniform(-2, 12, (int(rng.integers(1, 6)), 2)), g[None]])
        b = np.concatenate([s[None], rng.uniform(-2, 12, (int(rng.integers(1, 6)), 2)), g[None]])
        sig_a = ray_crossings(a[:-1], a[1:], pts, w).sum(dtype=np.uint64)
        sig_b = ray_crossings(b[:-1], b[1:], pts, w).sum(dtype=np.uint64)
        agree += (sig_a == sig_b) == same_class(a, b, pts)
    assert agree == 500


def test_class_routes_are_the_shortest_route_then_other_classes():
    s = hard_scenario("field", 1)
    w = World.from_scenario(s)
    planner = get_planner("prm").from_dict(w, {})
    planner.build(build_rng(0, "prm"))
    q = s.queries[0]
    start, goal = np.asarray(q.start, float), np.asarray(q.goal, float)
    out = planner.query(start, goal, query_rng(0, "prm", 0))
    paths = [out.path, *out.alternatives]
    assert len(paths) == 1 + planner.params.alternatives
    for i in range(len(paths)):
        for j in range(i):
            assert not same_class(paths[i], paths[j], w.obstacle_points)
    lengths = [ind.length(p) for p in paths]
    assert lengths[0] == min(lengths) and max(lengths) <= planner.params.alternative_ratio * lengths[0] + 1e-6
    # the first is Dijkstra's shortest route
    links = [(planner._visible_nodes(p), None) for p in (start, goal)]
    links = [(n, np.linalg.norm(planner.nodes[n] - p, axis=1)) for (n, _), p in zip(links, (start, goal))]
    assert planner.graph.route(*links) == ClassRoutes(planner.graph, planner.nodes, w.obstacle_points).routes(
        links[0], links[1], start, goal, 0, 1.5)[0]


def test_class_routes_on_a_square_ring_find_both_sides():
    # a 4-cycle round one obstacle: two classes from corner 0 to corner 2
    xy = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], float)
    edges = np.array([[0, 1], [1, 2], [2, 3], [3, 0]])
    g = Graph(4, edges, np.linalg.norm(xy[edges[:, 0]] - xy[edges[:, 1]], axis=1))
    routes = ClassRoutes(g, xy, np.array([[5.0, 5.0]])).routes(
        (np.array([0]), np.array([1.0])), (np.array([2]), np.array([1.0])), np.array([-1.0, 0.0]),
        np.array([11.0, 10.0]), count=3, max_ratio=2.0)
    assert sorted(map(tuple, routes)) == [(0, 1, 2), (0, 3, 2)]


# --------------------------------------------------------------------------- medial axis


def test_narrow_points_lie_in_free_space_and_fill_the_passage():
    s = hard_scenario("passage", 2)
    w = World.from_scenario(s)
    pts, edges = narrow_points(w, room=3.0, thin=1.0, tight=4.0)
    assert len(pts) and w.points_free(pts).all()
    assert edges.min() >= 0 and edges.max() < len(pts)
    assert w.segments_free(pts[edges[:, 0]], pts[edges[:, 1]]).all()
    wall = hard_document("passage", 2)["obstacles"][0]["polygon"]
    x0, x1 = wall[0][0], wall[1][0]
    in_wall = pts[(pts[:, 0] > x0) & (pts[:, 0] < x1)]
    assert len(in_wall) >= 2  # the chain runs through the gap in the wall
    # sites: every metre along each outline, each within a millionth of a metre of it
    sites = boundary_sites(w, 1.0)
    outline = shapely.union_all([w.area.exterior, *[ob.polygon().exterior for ob in w.obstacles]])
    assert shapely.distance(outline, shapely.points(sites)).max() <= 2e-6
    assert len(sites) == len(np.unique(np.round(sites, 4), axis=0))
    assert len(sites) >= shapely.length(outline) / 1.0
