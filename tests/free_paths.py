"""Collision-free test polylines with an exact number of points, for mission and format tests.

A mission's fence must keep a margin from the route, so the paths these tests build missions
from must be real ones: the visibility planner's smoothed path for a query (it keeps the
wingspan from every obstacle), with points inserted on its longest legs until it has ``n``
(inserted points lie on the legs, so the polyline, and its clearance, stay the same).
"""

from __future__ import annotations

import numpy as np

from mavplan.planning.pipeline import plan_scenario
from mavplan.scenario.model import Scenario
from mavplan.world.free_space import World

_CACHE: dict[tuple, np.ndarray] = {}


def free_polyline(scenario: Scenario, n: int, query: int = 0) -> np.ndarray:
    key = (scenario.file, scenario.name, len(scenario.obstacles), query)
    if key not in _CACHE:
        result = plan_scenario(scenario, World.from_scenario(scenario), "visibility", queries=[query])[0]
        assert result.found, f"{scenario.file}: no path for query {query}"
        _CACHE[key] = np.asarray(result.smoothed, float)
    path = _CACHE[key].copy()
    assert len(path) <= n, f"{scenario.file} query {query}: the planned path has {len(path)} points, more than {n}"
    while len(path) < n:
        legs = np.linalg.norm(np.diff(path, axis=0), axis=1)
        k = int(np.argmax(legs))
        path = np.insert(path, k + 1, 0.5 * (path[k] + path[k + 1]), axis=0)
    return path
