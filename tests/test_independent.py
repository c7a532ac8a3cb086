"""The independent reference itself: its bounds bracket a length known in closed form, and its
pruned visibility graph (reflex vertices, tangent pairs) gives the same lengths as the full one."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

import independent as ind
from mavplan.scenario.files import parse_scenario
from mavplan.scenario.generate import generate_scenario

ORIGIN = {"lat": -35.363262, "lon": 149.165237, "alt": 584.0}


def one_disc(radius: float, wingspan: float, half_width: float):
    doc = {"name": "disc", "origin": ORIGIN, "vehicle": {"wingspan": wingspan},
           "area": [[-60, -60], [60, -60], [60, 60], [-60, 60]],
           "obstacles": [{"circle": {"center": [0, 0], "radius": radius}}],
           "queries": [{"start": [-half_width, 0], "goal": [half_width, 0]}]}
    return parse_scenario(doc)


@pytest.mark.parametrize("prune", [True, False])
def test_the_bounds_bracket_the_way_round_a_disc(prune):
    """Round a disc of radius R from (-D, 0) to (D, 0): two tangents and the arc between."""
    s = one_disc(radius=8.0, wingspan=2.0, half_width=30.0)
    big, d = 10.0, 30.0
    exact = 2 * math.sqrt(d * d - big * big) + big * (math.pi - 2 * math.acos(big / d))
    q = s.queries[0]
    lo, _ = ind.Reference(s, conservative=False, prune=prune).shortest(q.start, q.goal)
    hi, path = ind.Reference(s, conservative=True, prune=prune).shortest(q.start, q.goal)
    assert lo <= exact <= hi
    assert hi - lo < 2e-3 * exact  # 64-gons: the bounds are tight
    assert not ind.violations(s, path, q.start, q.goal)


def star_map(seed: int):
    """Non-convex star polygons: many vertices that are not reflex, and pairs that are not tangent."""
    rng = np.random.default_rng(seed)
    obstacles = []
    for c in rng.uniform(10, 50, (5, 2)):
        k = int(rng.integers(4, 9))
        ang = (np.arange(k) + rng.uniform(0.2, 0.8, k)) * 2 * math.pi / k
        rad = rng.uniform(1.5, 7.0, k)
        obstacles.append({"polygon": np.c_[c[0] + rad * np.cos(ang), c[1] + rad * np.sin(ang)].round(3).tolist()})
    obstacles.append({"circle": {"center": [30, 30], "radius": 3.0}})
    queries = [{"start": [1.5, 1.5], "goal": [58.5, 58.5]}, {"start": [58.5, 1.5], "goal": [1.5, 58.5]},
               {"start": [1.5, 30], "goal": [58.5, 30]}]
    return parse_scenario({"name": f"stars-{seed}", "origin": ORIGIN, "vehicle": {"wingspan": 1.0},
                           "area": [[0, 0], [60, 0], [60, 60], [0, 60]], "obstacles": obstacles, "queries": queries})


@pytest.mark.parametrize("scenario", [generate_scenario(8, 50, n_queries=4, seed=7, wingspan=1.5, coverage=0.3),
                                      generate_scenario(4, 40, n_queries=4, seed=11, wingspan=0.5, coverage=0.4),
                                      star_map(1), star_map(2)], ids=lambda s: s.name)
@pytest.mark.parametrize("conservative", [True, False], ids=["conservative", "generous"])
def test_the_pruned_graph_gives_the_full_graphs_lengths(scenario, conservative):
    pruned = ind.Reference(scenario, conservative=conservative, circle_segments=16, quad_segs=4)
    full = ind.Reference(scenario, conservative=conservative, circle_segments=16, quad_segs=4, prune=False)
    reached = 0
    for q in scenario.queries:
        a, path = pruned.shortest(q.start, q.goal)
        b, _ = full.shortest(q.start, q.goal)
        assert a == pytest.approx(b, rel=1e-12, abs=1e-9) or a == b == math.inf
        if path is not None:
            reached += 1
            assert pruned.free.buffer(1e-7).covers(shapely.LineString(path))
    assert reached >= 1
    # and the pruning does prune: fewer vertices and far fewer pairs to check
    assert pruned._reflex.sum() < len(pruned._reflex)

