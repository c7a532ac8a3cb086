"""Property tests on many seeded random maps: zero collisions, and "no path" only when the
independent reference agrees that there is none.

Maps: mavplan.scenario.generate scenarios (circles and convex polygons, various sizes, counts,
coverages and wingspans) and hand-built ones (non-convex star polygons in L-shaped areas,
walls with gaps around the critical width, rings around a query end). Every planner answers
every query; every returned path, raw and smoothed, is checked by tests/independent.py.

"No path" is judged against the independent free space:
* visibility is exact, so it may say "no path" only when a conservative reference that lies
  inside its own (slightly grown) free space does not connect the ends either;
* prm and voronoi sample the map, so they may miss passages narrower than their sampling
  resolution; they may say "no path" only when the reference with the passage widened by
  that resolution (one node spacing) does not connect the ends.
A found path must also be possible: the generous reference (a superset of the true free
space) must connect the ends.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Point, Polygon

import independent as ind
from mavplan.errors import MavplanError
from mavplan.scenario.generate import generate_scenario
from mavplan.planners.graph import path_length
from mavplan.planning.pipeline import plan_scenario
from mavplan.scenario.files import parse_scenario
from mavplan.planning.smoothing.smooth import SmoothOptions, smooth
from mavplan.world.checks import check_queries
from mavplan.world.free_space import World

ORIGIN = {"lat": -35.363262, "lon": 149.165237, "alt": 584.0}
# The world grows circles to circumscribed 64-gons and buffers by at most this factor more;
# a reference grown by it lies inside the world's free space.
WORLD_GROWTH = 1.002


# --------------------------------------------------------------------------- maps


def random_ends(s_doc, rng, n, min_sep):
    """n start/goal pairs at least ``min_sep`` apart, each comfortably clear of everything."""
    m = ind.RawMap.of(parse_scenario(s_doc))
    lo, hi = m.area.min(axis=0), m.area.max(axis=0)
    pts = rng.uniform(lo, hi, size=(4000, 2))
    slack = ind.segment_slack(m, pts, pts)
    pts = pts[slack > 0.02 * m.wingspan + 0.01]
    out = []
    i = 0
    while len(out) < n and i + 1 < len(pts):
        a, b = pts[i], pts[i + 1]
        i += 2
        if np.linalg.norm(a - b) >= min_sep:
            out.append({"start": [float(a[0]), float(a[1])], "goal": [float(b[0]), float(b[1])]})
    return out


def star_polygon(rng, c, r_lo, r_hi):
    k = int(rng.integers(3, 10))
    ang = (np.arange(k) + rng.uniform(0.2, 0.8, size=k)) * (2 * math.pi / k)
    rad = rng.uniform(r_lo, r_hi, size=k)
    return (np.c_[c[0] + rad * np.cos(ang), c[1] + rad * np.sin(ang)]).round(3).tolist()


def handmade(seed):
    """A random hand-built map of one of three kinds; returns a scenario document."""
    rng = np.random.default_rng(10_000 + seed)
    kind = seed % 3
    w = float(rng.uniform(0.5, 2.0))
    size = float(rng.uniform(30, 60))
    obstacles = []
    if kind == 0:  # star polygons and circles in a square or an L-shaped area
        if rng.random() < 0.5:
            area = [[0, 0], [size, 0], [size, size], [0, size]]
        else:
            cx, cy = rng.uniform(0.45, 0.75, 2) * size
            area = [[0, 0], [size, 0], [size, cy], [cx, cy], [cx, size], [0, size]]
        region = Polygon(area)
        for _ in range(int(rng.integers(2, 8))):
            c = rng.uniform(0.1, 0.9, 2) * size
            if not region.contains(Point(c)):
                continue
            if rng.random() < 0.3:
                obstacles.append({"circle": {"center": c.round(3).tolist(), "radius": round(float(rng.uniform(1, 6)), 3)}})
            else:
                obstacles.append({"polygon": star_polygon(rng, c, 1.0, 0.15 * size)})
    elif kind == 1:  # a wall across the area with one gap near the critical width 2 w
        area = [[0, 0], [size, 0], [size, size], [0, size]]
        x = float(rng.uniform(0.35, 0.65) * size)
        gap = float(2 * w + rng.uniform(-1.0, 3.0))
        y = float(rng.uniform(0.2, 0.8) * size)
        t = float(rng.uniform(0.5, 3.0))
        obstacles.append({"polygon": [[x, -1], [x + t, -1], [x + t, y - gap / 2], [x, y - gap / 2]]})
        obstacles.append({"polygon": [[x, y + gap / 2], [x + t, y + gap / 2], [x + t, size + 1], [x, size + 1]]})
        for _ in range(int(rng.integers(0, 3))):
            c = rng.uniform(0.1, 0.9, 2) * size
            obstacles.append({"circle": {"center": c.round(3).tolist(), "radius": round(float(rng.uniform(1, 4)), 3)}})
    else:  # a ring of circles round the middle, with gaps near the critical width
        area = [[0, 0], [size, 0], [size, size], [0, size]]
        centre = np.array([size / 2, size / 2])
        ring = float(rng.uniform(0.2, 0.3) * size)
        k = int(rng.integers(6, 12))
        r = float(ring * math.sin(math.pi / k))  # neighbours touch in the raw map
        shrink = rng.uniform(0.0, 2.0 * w / 2 + 1.0, k)  # some gaps open, some closed once grown
        for j in range(k):
            a = 2 * math.pi * j / k
            rad = max(0.3, r - shrink[j] / 2)
            obstacles.append({"circle": {"center": (centre + ring * np.array([math.cos(a), math.sin(a)])).round(3).tolist(),
                                         "radius": round(rad, 3)}})
    doc = {"name": f"handmade-{seed}", "origin": dict(ORIGIN), "area": area, "vehicle": {"wingspan": round(w, 3)},
           "obstacles": obstacles, "queries": [{"start": [1, 1], "goal": [2, 2]}]}
    if kind == 2:  # one end inside the ring, one outside, plus random pairs
        inside = {"start": [size / 2, size / 2], "goal": [w * 1.5 + 0.5, w * 1.5 + 0.5]}
        doc["queries"] = [inside] + random_ends(doc, rng, 4, 0.3 * size)
    else:
        doc["queries"] = random_ends(doc, rng, 5, 0.4 * size)
    return doc


def generated(seed):
    rng = np.random.default_rng(seed)
    return generate_scenario(int(rng.integers(1, 14)), float(rng.uniform(25, 60)), n_queries=6, seed=seed,
                             wingspan=float(rng.uniform(0.5, 2.5)), coverage=float(rng.uniform(0.05, 0.45)))


# --------------------------------------------------------------------------- one map, every planner


def planner_configs(world):
    """Small planners for small maps: node and site counts from the free area."""
    free = world.free.area
    nodes = int(np.clip(0.15 * free, 300, 600))
    points = int(np.clip(0.1 * free, 100, 400))
    return [("prm", {"nodes": nodes}, math.sqrt(free / nodes)),
            ("voronoi", {"points": points}, math.sqrt(free / points)),
            ("voronoi", {"sites": "boundary"}, world.inflation / 2),
            ("visibility", {}, 0.0)]


def check_map(scenario, seed, tally, bounds_check=False):
    """Run every planner on every query of one map; return a list of problems found."""
    world = World.from_scenario(scenario)
    check_queries(world, scenario)
    problems = []
    generous = ind.Reference(scenario, conservative=False, circle_segments=16, quad_segs=4)
    inside_world = ind.Reference(scenario, conservative=True, scale=WORLD_GROWTH, circle_segments=16, quad_segs=4)
    widened = {}
    label = scenario.name
    for name, params, resolution in planner_configs(world):
        results = plan_scenario(scenario, world, name, seed=seed, params=params)
        for r in results:
            tag = f"{label} {name}{params} q{r.query}"
            tally["queries"] += 1
            if r.found:
                tally["found"] += 1
                for what, path in (("raw", r.path), ("smoothed", r.smoothed)):
                    bad = ind.violations(scenario, path, r.start, r.goal)
                    if bad:
                        problems.append(f"{tag} {what}: {bad}")
                # only the short-leg merge may add length, at most 0.1 % of the path
                if r.smoothed_length_m > r.length_m + r.merge_added_m + 1e-9 or r.merge_added_m > 1e-3 * r.length_m:
                    problems.append(f"{tag}: smoothed {r.smoothed_length_m} longer than raw {r.length_m} "
                                    f"+ merge {r.merge_added_m}")
                if not generous.connects(r.start, r.goal):
                    problems.append(f"{tag}: found a path where even the generous reference has none")
            else:
                tally["none"] += 1
                if not r.reason:
                    problems.append(f"{tag}: no path and no reason")
                if resolution == 0.0:
                    ref = inside_world
                else:
                    key = round(resolution, 6)
                    if key not in widened:
                        widened[key] = ind.Reference(scenario, conservative=True, scale=WORLD_GROWTH,
                                                     extra=resolution, circle_segments=16, quad_segs=4)
                    ref = widened[key]
                if ref.connects(r.start, r.goal):
                    problems.append(f"{tag}: no path ({r.reason}), but the reference connects the ends "
                                    f"with {resolution:.2f} m to spare")
            if name == "visibility" and bounds_check:
                lo, _ = generous.shortest(r.start, r.goal)
                hi, _ = inside_world.shortest(r.start, r.goal)
                got = r.length_m if r.found else math.inf
                if not (lo - 1e-6 <= got <= hi + 1e-6):
                    problems.append(f"{tag}: visibility length {got} outside the reference bounds [{lo}, {hi}]")
                tally["bounded"] += 1
    return problems


def _run(maps, tally, bounds_every=4):
    problems = []
    for i, (scenario, seed) in enumerate(maps):
        try:
            problems += check_map(scenario, seed, tally, bounds_check=i % bounds_every == 0)
        except MavplanError as exc:  # a planner or the smoother refusing is a failure too
            problems.append(f"{scenario.name}: {type(exc).__name__}: {exc}")
    return problems


GENERATED_CHUNKS = 5
GENERATED_PER_CHUNK = 12
HANDMADE_CHUNKS = 3
HANDMADE_PER_CHUNK = 10


@pytest.fixture(scope="module")
def tally():
    counts = {"queries": 0, "found": 0, "none": 0, "bounded": 0, "chunks": 0}
    yield counts
    if counts["chunks"] == GENERATED_CHUNKS + HANDMADE_CHUNKS:
        # the whole file ran: thousands of planner queries, both outcomes exercised in bulk
        assert counts["queries"] >= 2000, counts
        assert counts["found"] >= 1800 and counts["none"] >= 20, counts
        assert counts["bounded"] >= 120, counts


@pytest.mark.parametrize("chunk", range(GENERATED_CHUNKS))
def test_generated_maps(chunk, tally):
    seeds = range(chunk * GENERATED_PER_CHUNK, (chunk + 1) * GENERATED_PER_CHUNK)
    maps = [(generated(s), s) for s in seeds]
    problems = _run(maps, tally)
    tally["chunks"] += 1
    assert not problems, "\n".join(problems[:20])


@pytest.mark.parametrize("chunk", range(HANDMADE_CHUNKS))
def test_handmade_maps(chunk, tally):
    seeds = range(chunk * HANDMADE_PER_CHUNK, (chunk + 1) * HANDMADE_PER_CHUNK)
    maps = [(parse_scenario(handmade(s)), s) for s in seeds]
    problems = _run(maps, tally, bounds_every=3)
    tally["chunks"] += 1
    assert not problems, "\n".join(problems[:20])


@pytest.mark.parametrize("chunk", range(2))
def test_turn_radius_and_max_leg_on_random_maps(chunk):
    """Rounding and leg splitting on random maps: still safe, ends exact, legs short enough."""
    problems, count = [], 0
    for seed in range(100 + 12 * chunk, 112 + 12 * chunk):
        scenario = generated(seed) if seed % 2 else parse_scenario(handmade(seed))
        world = World.from_scenario(scenario)
        rng = np.random.default_rng(seed)
        for name, params, _ in planner_configs(world):
            options = SmoothOptions(turn_radius=float(rng.choice([0.5, 2.0, 5.0, 15.0])),
                                    max_leg=float(rng.choice([1.0, 3.0, 10.0])))
            try:
                results = plan_scenario(scenario, world, name, seed=seed, params=params, smoothing=options)
            except MavplanError as exc:
                problems.append(f"{scenario.name} {name} {options}: {type(exc).__name__}: {exc}")
                continue
            for r in results:
                if not r.found:
                    continue
                count += 1
                bad = ind.violations(scenario, r.smoothed, r.start, r.goal)
                legs = np.linalg.norm(np.diff(r.smoothed, axis=0), axis=1)
                if legs.max() > options.max_leg * (1 + 1e-9):
                    bad.append(f"leg of {legs.max():.3f} m > {options.max_leg} m")
                if r.min_turn_radius_m is not None and not 0 <= r.min_turn_radius_m <= options.turn_radius:
                    bad.append(f"turn radius {r.min_turn_radius_m}")
                if bad:
                    problems.append(f"{scenario.name} {name} q{r.query} r={options.turn_radius} "
                                    f"leg={options.max_leg}: {bad}")
    assert count >= 200
    assert not problems, "\n".join(problems[:20])


# --------------------------------------------------------------------------- smoother on arbitrary paths


def _free_walk(world, rng, start, steps):
    """A jagged raw path: random steps from ``start``, each leg free in the world."""
    pts = [np.asarray(start, float)]
    for _ in range(steps):
        for _ in range(20):
            cand = pts[-1] + rng.normal(0, 6, 2)
            if world.segments_free(pts[-1][None], cand[None])[0]:
                pts.append(cand)
                break
    return np.asarray(pts)


_SMOOTH_MAP = None


def _smooth_map():
    global _SMOOTH_MAP
    if _SMOOTH_MAP is None:
        s = generate_scenario(8, 50, n_queries=1, seed=4242, wingspan=1.5, coverage=0.3)
        _SMOOTH_MAP = (s, World.from_scenario(s))
    return _SMOOTH_MAP


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.integers(0, 2**31 - 1), st.integers(2, 25))
def test_smoother_on_random_free_paths(seed, steps):
    s, w = _smooth_map()
    rng = np.random.default_rng(seed)
    path = _free_walk(w, rng, w.sample_free(1, rng)[0], steps)
    assert w.path_free(path)
    if len(path) < 2:
        path = np.vstack([path, path])
    out = smooth(w, path)
    ind.assert_safe(s, out, path[0], path[-1], "smoothed")
    assert path_length(out) <= path_length(path) + 1e-9
