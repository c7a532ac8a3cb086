"""Smoothing quality: taut paths on large maps, few waypoints round rounded corners, and the
turn radius honoured (also on taut paths) and reported.

* Tautening: on maps kilometres across (where roadmap nodes sit 100 m from the obstacles) a
  smoothed prm or voronoi path is the shortest of its homotopy class: as long as the visibility
  planner's optimum when it goes the same way round the obstacles, and otherwise taut at every
  vertex (no corner can be cut, checked here directly against the world's free space).
* Short-leg merge: the many-sided approximation of a rounded corner becomes a few waypoints,
  safe by the independent check, adding at most 0.1 % of the path's length.
* Turn radius: the radius achieved, from the waypoints alone (the largest radius whose fillets
  fit every corner), is at least the one reported as min_turn_radius_m.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import independent as ind
from mavplan.scenario.generate import generate_scenario
from mavplan.planners.graph import path_length
from mavplan.planners.homotopy import same_class
from mavplan.planning.pipeline import plan_scenario
from mavplan.scenario.files import load_scenario, parse_scenario
from mavplan.planning.smoothing.merge import merge_short_legs
from mavplan.planning.smoothing.smooth import SmoothOptions, smooth
from mavplan.world.free_space import World

ORIGIN = {"lat": 45.0, "lon": -100.0, "alt": 0.0}
TAUT = SmoothOptions(min_leg=None)  # tautening alone, no merge


def huge_doc(wingspan: float) -> dict:
    """The audit's 5 km map: two walls and two large circles."""
    return {"name": f"huge-{wingspan:g}", "origin": dict(ORIGIN),
            "area": [[0, 0], [5000, 0], [5000, 5000], [0, 5000]], "vehicle": {"wingspan": wingspan},
            "obstacles": [{"circle": {"center": [1000, 1000], "radius": 300}},
                          {"polygon": [[2000, 0], [2200, 0], [2200, 4000], [2000, 4000]]},
                          {"polygon": [[3000, 1000], [3200, 1000], [3200, 5000], [3000, 5000]]},
                          {"circle": {"center": [4000, 2500], "radius": 500}}],
            "queries": [{"start": [100, 100], "goal": [4900, 4900]}, {"start": [100, 4900], "goal": [4900, 100]}]}


LSHAPE = {"name": "lshape", "origin": {"lat": 47.0, "lon": 8.0, "alt": 400.0},
          "area": [[0, 0], [200, 0], [200, 60], [60, 60], [60, 200], [0, 200]], "vehicle": {"wingspan": 2.0},
          "obstacles": [{"polygon": [[20, 20], [40, 20], [40, 40], [20, 40]]},
                        {"circle": {"center": [120, 30], "radius": 10}},
                        {"polygon": [[0, 100], [30, 100], [30, 110], [0, 110]]}],
          "queries": [{"start": [180, 30], "goal": [30, 180]}, {"start": [10, 10], "goal": [50, 190]}]}


def world_of(doc):
    s = parse_scenario(doc)
    return s, World.from_scenario(s)


def legs(path):
    return np.linalg.norm(np.diff(path, axis=0), axis=1)


def cuttable(world: World, path: np.ndarray) -> list[int]:
    """Interior vertices whose corner can be cut: the chord between points a little way along
    both legs is free. A path with none is locally, hence globally in its class, shortest."""
    out = []
    for i in range(1, len(path) - 1):
        a, v, b = path[i - 1], path[i], path[i + 1]
        step = 0.25 * min(np.linalg.norm(a - v), np.linalg.norm(b - v), 1e-2)
        u = v + (a - v) * step / np.linalg.norm(a - v)
        w = v + (b - v) * step / np.linalg.norm(b - v)
        if world.segments_free(u[None], w[None])[0]:
            out.append(i)
    return out


def flyable_radius(path: np.ndarray) -> float:
    """The largest radius whose fillets fit every corner of the polyline: at each leg, the
    tangent lengths r * tan(turn / 2) of its two corners must add up to at most the leg.
    Straight-through vertices (the tangent points where arcs begin and end) are dropped."""
    pts = [path[0]]
    for i in range(1, len(path) - 1):
        u, v = path[i] - pts[-1], path[i + 1] - path[i]
        turn = math.atan2(u[0] * v[1] - u[1] * v[0], float(np.dot(u, v)))
        if abs(turn) > 1e-7:
            pts.append(path[i])
    pts.append(path[-1])
    pts = np.asarray(pts)
    tan_half = np.zeros(len(pts))
    for i in range(1, len(pts) - 1):
        u, v = pts[i] - pts[i - 1], pts[i + 1] - pts[i]
        tan_half[i] = math.tan(abs(math.atan2(u[0] * v[1] - u[1] * v[0], float(np.dot(u, v)))) / 2)
    need = tan_half[:-1] + tan_half[1:]
    have = legs(pts)
    ok = need > 0
    return float(np.min(have[ok] / need[ok])) if ok.any() else math.inf


# --------------------------------------------------------------------------- tautening on large maps


def check_taut(s, w, params, options=TAUT):
    """Every prm and voronoi path: optimal when it goes the visibility planner's way round, and
    taut at every vertex in any case. Returns how many were compared with the optimum."""
    best = plan_scenario(s, w, "visibility", smoothing=options)
    compared = 0
    for name in ("prm", "voronoi"):
        for r in plan_scenario(s, w, name, params=params.get(name), smoothing=options):
            assert r.found, (name, r.query, r.reason)
            ind.assert_safe(s, r.smoothed, r.start, r.goal, f"{s.name} {name} q{r.query}")
            opt = best[r.query]
            assert r.smoothed_length_m >= opt.smoothed_length_m * (1 - 1e-9)
            if same_class(r.smoothed, opt.smoothed, w.obstacle_points):
                compared += 1
                assert r.smoothed_length_m == pytest.approx(opt.smoothed_length_m, rel=1e-9), (name, r.query)
            if options.min_leg is None:
                assert cuttable(w, r.smoothed) == [], (name, r.query)
    return compared


@pytest.mark.parametrize("wingspan", [5.0, 0.01])
def test_large_map_paths_reach_the_optimum(wingspan):
    """The audit's 5 km map (wingspan 5 m, and 0.01 m): prm and voronoi, smoothed, are as short
    as the visibility planner's optimum (they were up to 3 % longer)."""
    s, w = world_of(huge_doc(wingspan))
    assert check_taut(s, w, {}) == 4
    # and with the merge (the default), the same corners merged the same way
    assert check_taut(s, w, {}, SmoothOptions()) == 4


@pytest.mark.parametrize("seed", [0, 1])
def test_generated_large_map_paths_are_taut(seed):
    s = generate_scenario(60, 2000.0, n_queries=5, seed=seed)
    w = World.from_scenario(s)
    assert check_taut(s, w, {"prm": {"nodes": 3000}, "voronoi": {"points": 2000}}) >= 4


def test_paper_paths_stay_optimal():
    s = load_scenario()
    w = World.from_scenario(s)
    assert check_taut(s, w, {}) >= 9


# --------------------------------------------------------------------------- short-leg merge


def test_merge_cuts_the_paper_waypoints_and_adds_under_a_thousandth():
    s = load_scenario()
    w = World.from_scenario(s)
    taut = plan_scenario(s, w, "visibility", smoothing=TAUT)
    merged = plan_scenario(s, w, "visibility")
    assert [len(r.smoothed) for r in taut] == [14, 11, 22, 10, 8]
    counts = [len(r.smoothed) for r in merged]
    assert sum(counts) <= 32, counts  # was 65
    for t, r in zip(taut, merged):
        ind.assert_safe(s, r.smoothed, r.start, r.goal, f"visibility q{r.query}")
        assert t.smoothed_length_m == pytest.approx(r.length_m, rel=1e-12)  # the taut path is the raw one
        assert r.merge_added_m == pytest.approx(r.smoothed_length_m - t.smoothed_length_m, abs=1e-9)
        assert 0.0 <= r.merge_added_m <= 1e-3 * t.smoothed_length_m
        assert (legs(r.smoothed) < 1.0).sum() <= 1  # (the 0.1 % budget keeps one 0.8 m leg on q2)
        assert (legs(r.smoothed) < 0.7).sum() == 0
    for name in ("prm", "voronoi"):
        for seed in range(3):
            for r in plan_scenario(s, w, name, seed=seed):
                assert r.merge_added_m <= 1e-3 * r.smoothed_length_m
                assert r.smoothed_length_m <= r.length_m + r.merge_added_m + 1e-9
                assert (legs(r.smoothed) < 0.7).sum() == 0


def test_merge_on_an_l_shaped_area():
    """The audit's L-shaped area: 12 legs of 0.2 m round the box and area corners become 3."""
    s, w = world_of(LSHAPE)
    taut = plan_scenario(s, w, "visibility", smoothing=TAUT)[0]
    r = plan_scenario(s, w, "visibility")[0]
    assert (legs(taut.smoothed) < 0.5).sum() >= 10
    assert len(r.smoothed) <= 5 and legs(r.smoothed).min() >= 1.0
    ind.assert_safe(s, r.smoothed, r.start, r.goal, "lshape")
    assert r.smoothed_length_m <= taut.smoothed_length_m * (1 + 1e-3)


def test_merge_options_off_and_without_budget():
    s = load_scenario()
    w = World.from_scenario(s)
    for r in plan_scenario(s, w, "visibility", smoothing=SmoothOptions(merge_budget=0.0)):
        assert r.smoothed_length_m == pytest.approx(r.length_m, rel=1e-12) and r.merge_added_m == 0.0
    for r in plan_scenario(s, w, "visibility", smoothing=TAUT):
        assert np.array_equal(r.smoothed, r.path) and r.merge_added_m == 0.0


BOX = {**LSHAPE, "area": [[0, 0], [100, 0], [100, 100], [0, 100]],
       "obstacles": [{"polygon": [[40, 40], [60, 40], [60, 60], [40, 60]]}]}


def _corner_path():
    """A taut path round the rounded corner (60, 40) of the grown box: its many short legs."""
    c = world_of(BOX)[1].corners.xy
    arc = c[(np.linalg.norm(c - [60.0, 40.0], axis=1) < 2.1) & (c[:, 0] >= 60 - 1e-9) & (c[:, 1] <= 40 + 1e-9)]
    arc = arc[np.argsort(np.arctan2(arc[:, 1] - 40, arc[:, 0] - 60))]
    return np.vstack([[20.0, arc[0, 1]], arc, [arc[-1, 0], 80.0]])


def test_merge_of_one_corner_is_as_the_formula_says():
    s, w = world_of(BOX)
    path = _corner_path()
    assert w.path_free(path) and (legs(path) < 0.3).sum() >= 15
    for min_leg in (0.5, 1.0, 2.0):
        out = merge_short_legs(w, path, min_leg)
        ind.assert_safe(s, out, path[0], path[-1])
        inner = legs(out)[1:-1]
        assert len(out) < len(path) and (len(inner) == 0 or inner.min() >= min_leg * (1 - 1e-9))
        k = len(out) - 2  # corners for a 90 degree turn on a 2 m radius
        added = path_length(out) - path_length(path)
        # the excess of a circumscribed k-gon over a quarter circle of 2 m (the lines pass through
        # the 64-gon's vertices, a little off the ideal tangent points: 5 % slack)
        assert 0 < added <= 1.05 * 2.0 * (2 * k * math.tan(math.pi / 4 / k) - math.pi / 2)
    # the fewest corners: one, at the meeting point of the two straight legs
    one = merge_short_legs(w, path, 2.0, max_turn=math.radians(170), fewest=True)
    assert len(one) == 3 and np.allclose(one[1], [62.0, 38.0], atol=2e-2)  # 1 cm of it: SAFETY_EPS


def test_merge_falls_back_where_a_new_corner_would_not_be_free():
    """A small obstacle just outside the rounded corner: the preferred corners would enter it,
    so the merge uses more corners, closer to the arc (and the path stays safe)."""
    doc = {**BOX, "obstacles": BOX["obstacles"] + [
        {"circle": {"center": [60 + 4.1 * math.sqrt(0.5), 40 - 4.1 * math.sqrt(0.5)], "radius": 0.05}}]}
    s, w = world_of(doc)
    path = _corner_path()
    assert w.path_free(path)
    unchecked = merge_short_legs(w, path, 1.0, checked=False)
    assert not w.path_free(unchecked)
    out = merge_short_legs(w, path, 1.0)
    assert w.path_free(out) and len(unchecked) < len(out) < len(path)
    ind.assert_safe(s, out, path[0], path[-1])
    # smooth() takes the same way out
    smoothed = smooth(w, path, SmoothOptions(shortcut=False, tauten=False))
    assert np.array_equal(smoothed, out)


# --------------------------------------------------------------------------- turn radius


@pytest.mark.parametrize("name", ["visibility", "prm"])
def test_turn_radius_is_honoured_on_the_paper(name):
    """With --turn-radius 10 every paper query flies 10 m turns (visibility used to keep sharp
    corners and report 0; prm reached 0.625 m on q0)."""
    s = load_scenario()
    w = World.from_scenario(s)
    for r in plan_scenario(s, w, name, smoothing=SmoothOptions(turn_radius=10.0)):
        ind.assert_safe(s, r.smoothed, r.start, r.goal, f"{name} q{r.query}")
        assert r.min_turn_radius_m == pytest.approx(10.0)
        assert r.to_json()["min_turn_radius_m"] == pytest.approx(10.0)
        assert flyable_radius(r.smoothed) >= 10.0 * (1 - 1e-6)


def test_turn_radius_short_of_the_request_is_reported():
    """80 m turns do not fit between the paper's obstacles: the radius flown is smaller, and
    the report says how small (never more than the waypoints allow)."""
    s = load_scenario()
    w = World.from_scenario(s)
    results = plan_scenario(s, w, "visibility", smoothing=SmoothOptions(turn_radius=80.0))
    got = [r.min_turn_radius_m for r in results]
    assert all(0 < g <= 80.0 for g in got) and min(got) < 40.0, got
    for r in results:
        ind.assert_safe(s, r.smoothed, r.start, r.goal, f"q{r.query}")
        assert flyable_radius(r.smoothed) >= r.min_turn_radius_m * (1 - 1e-6)
        assert r.smoothed_length_m > r.length_m  # swinging wide costs length, and that is accepted


def test_turn_radius_on_a_large_map():
    s, w = world_of(huge_doc(5.0))
    for r in plan_scenario(s, w, "visibility", smoothing=SmoothOptions(turn_radius=50.0)):
        ind.assert_safe(s, r.smoothed, r.start, r.goal, f"q{r.query}")
        assert r.min_turn_radius_m == pytest.approx(50.0)
        assert flyable_radius(r.smoothed) >= 50.0 * (1 - 1e-6)


@pytest.mark.parametrize("radius", [200.0, 1000.0])
def test_a_larger_turn_radius_never_leaves_corners_sharp(radius):
    """Asking for more than fits narrows the radius corner by corner; it must not give up and
    leave a corner sharp (0 m) where a smaller request gets a real turn."""
    s = load_scenario()
    w = World.from_scenario(s)
    for r in plan_scenario(s, w, "visibility", smoothing=SmoothOptions(turn_radius=radius)):
        ind.assert_safe(s, r.smoothed, r.start, r.goal, f"q{r.query}")
        assert r.min_turn_radius_m >= 1.0, r.min_turn_radius_m  # never a corner left sharp (0 m)
        assert r.min_turn_radius_m <= radius
        assert flyable_radius(r.smoothed) >= r.min_turn_radius_m * (1 - 1e-6)


@pytest.mark.parametrize("min_leg", [1.0, 30.0, 50.0, 200.0])
def test_merge_budget_holds_for_any_min_leg(min_leg):
    """A long --min-leg makes runs that span whole legs; the 0.1 % cap still holds."""
    s = load_scenario()
    w = World.from_scenario(s)
    for r in plan_scenario(s, w, "visibility", smoothing=SmoothOptions(min_leg=min_leg)):
        ind.assert_safe(s, r.smoothed, r.start, r.goal, f"q{r.query}")
        assert r.smoothed_length_m <= r.length_m * (1 + 1e-3) + 1e-9
        assert r.merge_added_m == pytest.approx(r.smoothed_length_m - r.length_m, abs=1e-9)
