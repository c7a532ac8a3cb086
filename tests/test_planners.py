"""The planners on the paper scenario and on small hand-built maps, checked independently.

Safety, lengths and "is there a path at all" are judged by tests/independent.py, which rebuilds
the geometry from the raw scenario shapes without mavplan.world.free_space or mavplan.world.visgraph. The
optimum lengths are the table in the planner anchors (three independent implementations).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import independent as ind
from mavplan.planners.graph import path_length
from mavplan.planning.pipeline import build_rng, plan_scenario, query_rng, run_planner
from mavplan.planners import available, get_planner
from mavplan.planners.base import PlannerError
from mavplan.scenario.files import load_scenario, parse_scenario
from mavplan.planning.smoothing.arcs import round_corners
from mavplan.planning.smoothing.legs import split_legs
from mavplan.planning.smoothing.smooth import SmoothOptions, smooth
from mavplan.world.free_space import SAFETY_EPS, World

# Exact optimum per query of the paper scenario (planner anchors, obstacles grown by 2 m).
OPTIMUM = [111.892, 67.868, 100.181, 93.218, 91.458]

# (planner, parameters): every planner, both Voronoi site modes.
CONFIGS = [("prm", {}), ("voronoi", {}), ("voronoi", {"sites": "boundary"}), ("visibility", {})]
CONFIG_IDS = ["prm", "voronoi-random", "voronoi-boundary", "visibility"]

ORIGIN = {"lat": -35.363262, "lon": 149.165237, "alt": 584.0}


def scenario_doc(obstacles, queries, size=100.0, wingspan=2.0, name="handmade"):
    return {"name": name, "origin": dict(ORIGIN), "area": [[0, 0], [size, 0], [size, size], [0, size]],
            "vehicle": {"wingspan": wingspan}, "obstacles": obstacles, "queries": queries}


def box(x0, y0, x1, y1):
    return {"polygon": [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]}


def make(obstacles, queries, **kw):
    s = parse_scenario(scenario_doc(obstacles, queries, **kw))
    return s, World.from_scenario(s)


@pytest.fixture(scope="module")
def paper():
    s = load_scenario()
    return s, World.from_scenario(s)


@pytest.fixture(scope="module")
def runs(paper):
    """One run per planner configuration, seed 0, all five queries."""
    s, w = paper
    return {cid: run_planner(s, w, name, seed=0, params=params) for cid, (name, params) in zip(CONFIG_IDS, CONFIGS)}


@pytest.fixture(scope="module")
def references(paper):
    s, _ = paper
    return ind.Reference(s, conservative=True), ind.Reference(s, conservative=False)


# --------------------------------------------------------------------------- paper scenario


def test_registry_has_the_three_planners():
    assert {"prm", "voronoi", "visibility"} <= set(available())
    for name in ("prm", "voronoi", "visibility"):
        assert get_planner(name).name == name
    with pytest.raises(PlannerError, match="unknown planner"):
        get_planner("rrt")


def test_the_reference_is_sound_on_the_paper(paper, references):
    """The references bracket the anchors' optimum, and their own paths pass the safety check."""
    s, _ = paper
    cons, gen = references
    for q, opt in zip(s.queries, OPTIMUM):
        hi, path = cons.shortest(q.start, q.goal)
        lo, _ = gen.shortest(q.start, q.goal)
        assert lo <= hi
        assert lo <= opt + 1e-3 and opt - 1e-3 <= hi, (lo, opt, hi)
        ind.assert_safe(s, path, q.start, q.goal, "reference path")


@pytest.mark.parametrize("cid", CONFIG_IDS)
def test_every_query_is_found_and_safe(paper, runs, cid):
    s, _ = paper
    for r, q in zip(runs[cid].results, s.queries):
        assert r.found, f"{cid} query {r.query}: {r.reason}"
        ind.assert_safe(s, r.path, q.start, q.goal, f"{cid} q{r.query} raw")
        ind.assert_safe(s, r.smoothed, q.start, q.goal, f"{cid} q{r.query} smoothed")


@pytest.mark.parametrize("cid", CONFIG_IDS)
def test_result_fields_are_consistent(paper, runs, cid):
    s, _ = paper
    run = runs[cid]
    name = CONFIGS[CONFIG_IDS.index(cid)][0]
    roadmap = run.planner.roadmap
    assert roadmap is not None
    for i, r in enumerate(run.results):
        q = s.queries[i]
        assert r.query == i and r.planner == name
        assert tuple(r.start) == tuple(q.start) and tuple(r.goal) == tuple(q.goal)
        assert r.reason is None
        assert r.length_m == pytest.approx(ind.length(r.path), rel=1e-12)
        assert r.smoothed_length_m == pytest.approx(ind.length(r.smoothed), rel=1e-12)
        # never longer than the raw path, but for what the short-leg merge adds (at most 0.1 %)
        assert 0.0 <= r.merge_added_m <= 1e-3 * r.length_m
        assert r.smoothed_length_m <= r.length_m + r.merge_added_m + 1e-9
        assert r.min_clearance_m == pytest.approx(ind.clearance(s, r.smoothed), abs=1e-6)
        assert r.min_clearance_m >= s.vehicle.wingspan - 1e-6
        assert r.build_s == run.build_s > 0
        assert r.query_s >= 0 and r.smooth_s >= 0
        assert r.roadmap == {"nodes": len(roadmap.nodes), "edges": len(roadmap.edges)}
        doc = r.to_json()
        assert set(doc) == {"query", "planner", "found", "start", "goal", "path", "smoothed", "length_m",
                            "smoothed_length_m", "min_clearance_m", "build_s", "query_s", "smooth_s", "roadmap"}
        assert doc["path"][0] == list(q.start) and doc["smoothed"][-1] == list(q.goal)
        assert np.array_equal(np.asarray(doc["smoothed"]), r.smoothed)


@pytest.mark.parametrize("cid", CONFIG_IDS)
def test_every_roadmap_edge_is_safe(paper, runs, cid):
    s, _ = paper
    rm = runs[cid].planner.roadmap
    assert len(rm.edges) > 0
    assert rm.edges.min() >= 0 and rm.edges.max() < len(rm.nodes)
    slack = ind.segment_slack(s, rm.nodes[rm.edges[:, 0]], rm.nodes[rm.edges[:, 1]])
    assert slack.min() >= -1e-6, f"{cid}: roadmap edge {int(slack.argmin())} is {slack.min():.3g} m too close"


def test_visibility_is_the_optimum(paper, runs, references):
    """Agrees with the anchors' table to 0.05 % and with the independent visibility graph."""
    s, _ = paper
    cons, gen = references
    for r, q, opt in zip(runs["visibility"].results, s.queries, OPTIMUM):
        assert abs(r.length_m - opt) <= 5e-4 * opt, (r.query, r.length_m, opt)
        hi, _ = cons.shortest(q.start, q.goal)
        lo, _ = gen.shortest(q.start, q.goal)
        assert lo - 1e-9 <= r.length_m, "shorter than the true optimum: cuts a corner"
        # the model keeps SAFETY_EPS more than the wingspan: up to that much per radian turned
        assert abs(r.length_m - hi) <= 1e-4 * hi + 2 * math.pi * SAFETY_EPS, (r.query, r.length_m, hi)
        # an optimal path cannot be shortened: smoothing only merges its short legs
        assert r.smoothed_length_m >= r.length_m - 1e-9
        assert r.smoothed_length_m == pytest.approx(r.length_m + r.merge_added_m, rel=1e-9)


@pytest.mark.parametrize("cid", CONFIG_IDS)
def test_no_planner_beats_the_optimum(paper, runs, references, cid):
    s, _ = paper
    _, gen = references
    for r, q in zip(runs[cid].results, s.queries):
        lo, _ = gen.shortest(q.start, q.goal)
        assert r.smoothed_length_m >= lo - 1e-9


# --------------------------------------------------------------------------- seeds


def _raw_paths(run):
    return [r.path for r in run.results]


@pytest.mark.parametrize("cid", ["prm", "voronoi-random"])
def test_same_seed_same_result_different_seed_different_roadmap(paper, runs, cid):
    s, w = paper
    name, params = CONFIGS[CONFIG_IDS.index(cid)]
    again = run_planner(s, World.from_scenario(s), name, seed=0, params=params)
    first = runs[cid]
    assert np.array_equal(again.planner.roadmap.nodes, first.planner.roadmap.nodes)
    assert np.array_equal(again.planner.roadmap.edges, first.planner.roadmap.edges)
    for a, b in zip(_raw_paths(again), _raw_paths(first)):
        assert np.array_equal(a, b)
    for a, b in zip(again.results, first.results):
        assert np.array_equal(a.smoothed, b.smoothed)
    other = run_planner(s, w, name, seed=1, params=params)
    n0, n1 = first.planner.roadmap.nodes, other.planner.roadmap.nodes
    assert n0.shape != n1.shape or not np.array_equal(n0, n1)
    assert any(a.shape != b.shape or not np.array_equal(a, b) for a, b in zip(_raw_paths(other), _raw_paths(first)))


def test_random_streams_are_derived_from_seed_planner_and_query():
    a = build_rng(3, "prm").random(4)
    assert np.array_equal(a, build_rng(3, "prm").random(4))
    assert not np.array_equal(a, build_rng(4, "prm").random(4))
    assert not np.array_equal(a, build_rng(3, "voronoi").random(4))
    assert not np.array_equal(query_rng(3, "prm", 0).random(4), query_rng(3, "prm", 1).random(4))


def test_one_query_alone_gives_the_same_path_as_in_the_full_run(paper, runs):
    s, w = paper
    for q in (0, 3):
        alone = plan_scenario(s, w, "prm", queries=[q], seed=0)[0]
        assert np.array_equal(alone.path, runs["prm"].results[q].path)


def test_deterministic_planners_ignore_the_seed(paper, runs):
    s, w = paper
    for cid in ("visibility", "voronoi-boundary"):
        name, params = CONFIGS[CONFIG_IDS.index(cid)]
        other = run_planner(s, w, name, seed=7, params=params)
        for a, b in zip(other.results, runs[cid].results):
            assert np.array_equal(a.path, b.path)


# --------------------------------------------------------------------------- parameters


@pytest.mark.parametrize("name,params", [
    ("prm", {"node": 100}),
    ("prm", {"nodes": 0}),
    ("prm", {"nodes": "many"}),
    ("prm", {"nodes": 1.5}),
    ("prm", {"nodes": True}),
    ("prm", {"max_edge": -1}),
    ("prm", {"max_edge": "nan"}),
    ("prm", {"neighbors": 0}),
    ("prm", {"skip_connected": "maybe"}),
    ("prm", {"skip_connected": 1.0}),
    ("prm", {"expand": -0.1}),
    ("prm", {"expand": 11}),
    ("voronoi", {"sites": "edges"}),
    ("voronoi", {"points": 2}),
    ("voronoi", {"points": None}),
    ("voronoi", {"connect": 0}),
    ("visibility", {"nodes": 10}),
])
def test_bad_parameters_raise_planner_error(paper, name, params):
    s, w = paper
    with pytest.raises(PlannerError):
        get_planner(name).from_dict(w, params)
    with pytest.raises(PlannerError):
        run_planner(s, w, name, params=params)


def test_parameters_from_text_and_scenario(paper):
    s, w = paper
    p = get_planner("prm").from_dict(w, {"nodes": "300", "skip_connected": "true", "max_edge": "auto"}).params
    assert p.nodes == 300 and p.skip_connected is True and p.max_edge is None
    p = get_planner("voronoi").from_dict(w, {"sites": "boundary", "spacing": "0.75"}).params
    assert p.sites == "boundary" and p.spacing == 0.75
    # the scenario's planners section applies, and overrides win over it
    run = run_planner(s, w, "prm", queries=[0], params={"nodes": 200, "expand": 0})
    assert run.planner.params.nodes == 200 and len(run.planner.roadmap.nodes) == 200
    run = run_planner(s, w, "voronoi", queries=[0])
    assert run.planner.params.points == 1000


def _components(n, edges):
    """Connected components by a plain union-find (not scipy's)."""
    parent = list(range(n))

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    cycles = 0
    for a, b in edges:
        ra, rb = find(int(a)), find(int(b))
        if ra == rb:
            cycles += 1
        else:
            parent[ra] = rb
    return len({find(i) for i in range(n)}), cycles


def test_skip_connected_builds_a_forest(paper, runs):
    s, w = paper
    forest = run_planner(s, w, "prm", seed=0, params={"skip_connected": True})
    full = runs["prm"]
    f_rm, full_rm = forest.planner.roadmap, full.planner.roadmap
    n_comp, cycles = _components(len(f_rm.nodes), f_rm.edges)
    assert cycles == 0
    assert len(f_rm.edges) == len(f_rm.nodes) - n_comp
    # same nodes, the forest's edges are a subset of the full roadmap's, with the same components
    assert np.array_equal(f_rm.nodes, full_rm.nodes)
    key = lambda e: set(map(tuple, np.sort(e, axis=1).tolist()))  # noqa: E731
    assert key(f_rm.edges) <= key(full_rm.edges)
    full_comp, full_cycles = _components(len(full_rm.nodes), full_rm.edges)
    assert full_comp == n_comp and full_cycles > 0
    for r, fr, q in zip(full.results, forest.results, s.queries):
        assert fr.found
        ind.assert_safe(s, fr.path, q.start, q.goal, "forest raw")
        ind.assert_safe(s, fr.smoothed, q.start, q.goal, "forest smoothed")
        # a subgraph never gives a shorter route
        assert fr.length_m >= r.length_m - 1e-9


def test_default_max_edge_connects_the_paper_roadmap(runs):
    planner = runs["prm"].planner
    # the PRM* radius, gamma * sqrt(log n / n), gamma = 2 sqrt(1.5 |free| / pi): 8.2 m here
    gamma = 2.0 * math.sqrt(1.5 * planner.world.free.area / math.pi)
    n = planner.params.nodes
    assert planner.max_edge == pytest.approx(gamma * math.sqrt(math.log(n) / n), rel=1e-12)
    assert planner.max_edge == pytest.approx(8.23, abs=0.05)
    rm = planner.roadmap
    n_comp, _ = _components(len(rm.nodes), rm.edges)
    assert n_comp <= 5
    lengths = np.linalg.norm(rm.nodes[rm.edges[:, 0]] - rm.nodes[rm.edges[:, 1]], axis=1)
    assert lengths.max() <= planner.max_edge + 1e-9


# --------------------------------------------------------------------------- no path


def _ring_of_bars(cx, cy, half=10.0, t=2.0):
    return [box(cx - half, cy - half, cx + half, cy - half + t), box(cx - half, cy + half - t, cx + half, cy + half),
            box(cx - half, cy - half, cx - half + t, cy + half), box(cx + half - t, cy - half, cx + half, cy + half)]


def _ring_of_circles(cx, cy, ring=12.0, n=12, r=3.0):
    # raw gaps of 0.28 m between neighbours: open in the raw map, closed once grown by the wingspan
    t = 2 * math.pi * np.arange(n) / n
    return [{"circle": {"center": [cx + ring * math.cos(a), cy + ring * math.sin(a)], "radius": r}} for a in t]


NO_PATH = {
    "goal-in-bar-ring": (_ring_of_bars(70, 70), [{"start": [10, 10], "goal": [70, 70]}]),
    "start-in-bar-ring": (_ring_of_bars(70, 70), [{"start": [70, 70], "goal": [10, 10]}]),
    "goal-in-circle-ring": (_ring_of_circles(60, 60), [{"start": [10, 10], "goal": [60, 60]}]),
    "wall": ([box(48, -5, 52, 105)], [{"start": [10, 50], "goal": [90, 50]}]),
    "wall-with-closed-gap": ([box(48, -5, 52, 49), box(48, 51.5, 52, 105)], [{"start": [10, 50], "goal": [90, 50]}]),
}


class Counting:
    """Counts the world's segment checks, to show that a query's work is bounded."""

    def __init__(self, world):
        self.world = world
        self.calls = 0
        self.segments = 0
        self.inner = world.segments_free

    def __enter__(self):
        def counted(a, b):
            self.calls += 1
            self.segments += len(np.asarray(a).reshape(-1, 2))
            return self.inner(a, b)
        self.world.segments_free = counted
        return self

    def __exit__(self, *exc):
        del self.world.segments_free


@pytest.mark.parametrize("case", sorted(NO_PATH))
@pytest.mark.parametrize("cid", CONFIG_IDS)
def test_no_path_is_reported_with_a_reason(case, cid):
    obstacles, queries = NO_PATH[case]
    s, w = make(obstacles, queries)
    q = s.queries[0]
    # truly no path: even the generous free space does not connect the ends
    assert not ind.Reference(s, conservative=False).connects(q.start, q.goal)
    name, params = CONFIGS[CONFIG_IDS.index(cid)]
    planner = get_planner(name).from_dict(w, params)
    planner.build(build_rng(0, name))
    with Counting(w) as count:
        outcome = planner.query(np.asarray(q.start), np.asarray(q.goal), query_rng(0, name, 0))
    assert not outcome.found and outcome.path is None
    assert isinstance(outcome.reason, str) and outcome.reason.strip()
    # bounded work: no unbounded retry loop (PRM: at most query_walks walks of walk_steps per end)
    assert count.calls <= 2 + 2 * 32 * 5 + 2, count.calls
    r = plan_scenario(s, w, name, params=params)[0]
    assert not r.found and r.path is None and r.smoothed is None and r.reason
    assert r.length_m is None and r.smoothed_length_m is None and r.min_clearance_m is None
    # free space, not the roadmap, decides: no path exists, and no advice to add nodes
    assert r.no_path_reason == "unreachable" and r.reason.startswith("no path exists: ")
    assert "nodes" not in r.reason and "points" not in r.reason
    doc = r.to_json()
    assert doc["found"] is False and doc["path"] is None and doc["smoothed"] is None and doc["reason"]
    assert doc["no_path_reason"] == "unreachable"


def test_prm_query_walks_bound_the_work():
    s, w = make(*NO_PATH["goal-in-bar-ring"])
    planner = get_planner("prm").from_dict(w, {"query_walks": 3, "walk_steps": 2, "nodes": 300})
    planner.build(build_rng(0, "prm"))
    # a point with no roadmap node in sight: enclosed, and the pocket holds no node
    with Counting(w) as count:
        out = planner.query(np.array([10.0, 10.0]), np.array([70.0, 70.0]), query_rng(0, "prm", 0))
    assert not out.found
    assert count.calls <= 2 + 2 * 3 * 3 + 2


def test_gap_just_wide_enough_is_found_by_every_planner():
    """Counterpart of the closed gap: a 6 m gap in the wall (2 m of room for the centre line)."""
    s, w = make([box(48, -5, 52, 47), box(48, 53, 52, 105)], [{"start": [10, 50], "goal": [90, 50]}])
    q = s.queries[0]
    assert ind.Reference(s).connects(q.start, q.goal)
    hi, _ = ind.Reference(s).shortest(q.start, q.goal)
    for cid, (name, params) in zip(CONFIG_IDS, CONFIGS):
        r = plan_scenario(s, w, name, params=params)[0]
        assert r.found, f"{cid}: {r.reason}"
        ind.assert_safe(s, r.path, q.start, q.goal, cid)
        ind.assert_safe(s, r.smoothed, q.start, q.goal, cid)
        if name == "visibility":
            assert r.length_m == pytest.approx(hi, rel=1e-4)


# --------------------------------------------------------------------------- turn radius, max leg


@pytest.mark.parametrize("options", [SmoothOptions(turn_radius=3.0), SmoothOptions(turn_radius=15.0),
                                     SmoothOptions(max_leg=2.5), SmoothOptions(turn_radius=6.0, max_leg=4.0)],
                         ids=["r3", "r15", "leg2.5", "r6-leg4"])
@pytest.mark.parametrize("cid", CONFIG_IDS)
def test_rounding_and_leg_splitting_keep_safety(paper, runs, cid, options):
    s, w = paper
    name, params = CONFIGS[CONFIG_IDS.index(cid)]
    base = runs[cid].results
    run = run_planner(s, w, name, seed=0, params=params, smoothing=options)
    for r, b, q in zip(run.results, base, s.queries):
        assert np.array_equal(r.path, b.path)
        ind.assert_safe(s, r.smoothed, q.start, q.goal, f"{cid} {options}")
        legs = np.linalg.norm(np.diff(r.smoothed, axis=0), axis=1)
        if options.max_leg:
            assert legs.max() <= options.max_leg * (1 + 1e-9)
        if options.turn_radius:
            # the radius is honoured (nearly always in full: see test_smoothing_quality.py),
            # taut planners included, at the price of swinging a little wide of the corners:
            # a longer path is accepted
            assert 0.75 * options.turn_radius <= r.min_turn_radius_m <= options.turn_radius
            assert r.to_json()["min_turn_radius_m"] == pytest.approx(r.min_turn_radius_m)
            assert r.smoothed_length_m <= 1.05 * r.length_m
        else:
            # splitting only inserts points on the legs
            assert r.smoothed_length_m == pytest.approx(b.smoothed_length_m, rel=1e-9)


def _heading(v):
    return math.atan2(v[1], v[0])


def test_round_corners_flies_the_requested_radius_in_open_space():
    s, w = make([], [{"start": [10, 10], "goal": [90, 10]}])
    path = np.array([[10.0, 10.0], [50.0, 60.0], [90.0, 10.0]])
    radius = 8.0
    out, used = round_corners(w, path, radius, arc_step_deg=10.0)
    assert used == pytest.approx(radius)
    assert np.array_equal(out[0], path[0]) and np.array_equal(out[-1], path[-1])
    assert path_length(out) < path_length(path)
    ind.assert_safe(s, out)
    # the fillet: tangent points at r * tan(turn / 2) from the corner, centre on the bisector
    c = path[1]
    u = (c - path[0]) / np.linalg.norm(c - path[0])
    v = (path[2] - c) / np.linalg.norm(path[2] - c)
    turn = abs(_heading(v) - _heading(u))
    t = radius * math.tan(turn / 2)
    p0, p1 = c - u * t, c + v * t
    arc = out[1:-1]
    assert np.allclose(arc[0], p0, atol=1e-9) and np.allclose(arc[-1], p1, atol=1e-9)
    bis = (v - u) / np.linalg.norm(v - u)
    centre = c + bis * radius / math.cos(turn / 2)
    # the waypoints swing outside the turn circle (never inside: every chord keeps the radius)
    # and stay within one step's sagitta of it; each waypoint turns by at most one step
    step = math.radians(10.0)
    dist = np.linalg.norm(arc - centre, axis=1)
    assert dist.min() >= radius - 1e-9 and dist.max() <= radius / math.cos(step / 2) + 1e-9
    chords = ind.point_segment_distance(arc[:-1], arc[1:], centre[None])[:, 0]
    assert chords.min() >= radius * (1 - 1e-9)
    heads = [_heading(d) for d in np.diff(out, axis=0)]
    steps = np.abs(np.diff(np.unwrap(heads)))
    assert steps.max() <= step + 1e-9
    assert steps.sum() == pytest.approx(turn, abs=1e-9)


@pytest.mark.parametrize("radius", [0.5, 3.0, 10.0, 40.0])
def test_round_corners_next_to_an_obstacle_stays_safe(radius):
    s, w = make([box(40, 40, 60, 60), box(64.5, 20, 70, 36)], [{"start": [30, 20], "goal": [80, 70]}])
    # a taut path round the first box's corner (60, 40) grown by 2 m plus a hair, with a
    # second box just below it that leaves little room to swing wide
    corner = np.array([62.0 + 1e-3, 38.0 - 1e-3])
    path = np.array([[30.0, 37.0], corner, [63.0, 70.0]])
    ind.assert_safe(s, path)
    out, used = round_corners(w, path, radius)
    ind.assert_safe(s, out, path[0], path[-1])
    assert 0.0 <= used <= radius


def test_split_legs_inserts_points_on_the_legs():
    path = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 3.0]])
    out = split_legs(path, 3.0)
    legs = np.linalg.norm(np.diff(out, axis=0), axis=1)
    assert legs.max() <= 3.0 + 1e-12
    assert path_length(out) == pytest.approx(13.0)
    assert len(out) == 1 + 4 + 1
    assert np.array_equal(out[0], path[0]) and np.array_equal(out[-1], path[-1])
    assert any(np.array_equal(p, path[1]) for p in out)
    assert np.allclose(out[:5, 1], 0.0)


def test_split_legs_keeps_every_vertex_exactly():
    # coordinates with no exact binary form: a + (b - a) is not always b
    rng = np.random.default_rng(5)
    path = np.round(rng.uniform(0, 60, size=(40, 2)), 3)
    out = split_legs(path, 1.7)
    kept = [i for i, p in enumerate(out) if any(np.array_equal(p, v) for v in path)]
    assert len(kept) >= len(path)
    assert np.array_equal(out[0], path[0]) and np.array_equal(out[-1], path[-1])
    j = 0
    for p in out:  # the original vertices appear, exactly and in order
        if j < len(path) and np.array_equal(p, path[j]):
            j += 1
    assert j == len(path)
    assert np.linalg.norm(np.diff(out, axis=0), axis=1).max() <= 1.7 * (1 + 1e-9)


def test_smooth_refuses_nothing_on_a_free_straight_line(paper):
    s, w = paper
    line = np.array([[5.0, 95.0], [95.0, 95.0]])
    out = smooth(w, line, SmoothOptions(turn_radius=5.0, max_leg=10.0))
    assert np.array_equal(out[0], line[0]) and np.array_equal(out[-1], line[-1])
    assert path_length(out) == pytest.approx(90.0)
    ind.assert_safe(s, out)


# --------------------------------------------------------------------------- quality bars


def _ratios(paper, name, params=None, seeds=range(10)):
    s, w = paper
    out = []
    for seed in seeds:
        for r in plan_scenario(s, w, name, seed=seed, params=params):
            assert r.found
            out.append((r.smoothed_length_m / OPTIMUM[r.query], seed, r.query))
    return out


@pytest.mark.parametrize("name, median_bar, worst_bar", [("prm", 1.005, 1.02), ("voronoi", 1.01, 1.03)])
def test_smoothed_quality_bar(paper, name, median_bar, worst_bar):
    """10 seeds x 5 queries: prm median within 0.5 % of the optimum and worst within 2 %;
    voronoi within 1 % and 3 %."""
    ratios = _ratios(paper, name)
    values = np.array([x[0] for x in ratios])
    worst = max(ratios)
    assert np.median(values) <= median_bar
    assert worst[0] <= worst_bar, f"worst {worst[0]:.4f} (seed {worst[1]}, query {worst[2]})"
