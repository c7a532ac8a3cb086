"""Random scenarios for growth measurements and property tests, reproducible from a seed.

Obstacles are circles and convex polygons scattered over a square area to cover about
``coverage`` of it (overlaps allowed: they merge into larger shapes); none comes within the
wingspan (plus a margin) of any query's start or goal, so every query is valid, although
some may have no path at high coverage.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mavplan.scenario.files import parse_scenario
from mavplan.scenario.model import MAX_AREA_REACH_M, Scenario

DEFAULT_ORIGIN = {"lat": -35.363262, "lon": 149.165237, "alt": 584.0}


def generate_document(n_obstacles: int, size: float, n_queries: int = 5, seed: int = 0,
                      wingspan: float = 2.0, coverage: float = 0.2, shapes: str = "mixed") -> dict[str, Any]:
    """A scenario document (the YAML schema as Python data) with random obstacles: circles and
    convex polygons (``shapes="mixed"``), or rotated rectangles like building footprints
    (``shapes="rectangles"``)."""
    if shapes not in ("mixed", "rectangles"):
        raise ValueError(f"shapes must be mixed or rectangles, got {shapes!r}")
    if n_obstacles < 0 or n_queries < 1:
        raise ValueError("need n_obstacles >= 0 and n_queries >= 1")
    low, high = size_range(wingspan)
    if not low <= size <= high:  # also rejects nan and inf
        raise ValueError(f"the area's side must be {low:g} to {high:,.0f} m for a {wingspan:g} m wingspan, got {size:g}")
    rng = np.random.default_rng(seed)
    margin = 2.0 * wingspan
    ends = _query_ends(rng, n_queries, size, margin)
    typical = math.sqrt(coverage * size * size / max(n_obstacles, 1) / math.pi)
    obstacles: list[dict[str, Any]] = []
    tries = 0
    while len(obstacles) < n_obstacles and tries < 50:
        tries += 1
        m = 2 * (n_obstacles - len(obstacles)) + 8
        centre = rng.uniform(0.0, size, (m, 2))
        radius = typical * rng.uniform(0.5, 1.3, m)
        # Reject candidates whose bounding circle, grown by the wingspan and a margin, covers a query end.
        d = np.linalg.norm(centre[:, None, :] - ends[None, :, :], axis=2).min(axis=1)
        ok = d > radius + wingspan + margin
        ok &= (centre - radius[:, None] > -0.5 * radius[:, None]).all(1) & (centre + radius[:, None] < size + 0.5 * radius[:, None]).all(1)
        for c, r, circle in zip(centre[ok], radius[ok], rng.random(ok.sum()) < 0.35):
            if len(obstacles) == n_obstacles:
                break
            if shapes == "rectangles":
                obstacles.append({"polygon": _rectangle(rng, c, r)})
            elif circle:
                obstacles.append({"circle": {"center": _r(c), "radius": round(float(r), 3)}})
            else:
                obstacles.append({"polygon": _convex_polygon(rng, c, r)})
    queries = [{"start": _r(ends[2 * i]), "goal": _r(ends[2 * i + 1])} for i in range(n_queries)]
    return {"name": f"random-{n_obstacles}x{int(size)}m-s{seed}", "origin": dict(DEFAULT_ORIGIN),
            "area": [[0, 0], [size, 0], [size, size], [0, size]],
            "vehicle": {"wingspan": wingspan, "altitude": 20.0, "speed": 5.0, "autopilot": "ardupilot"},
            "obstacles": obstacles, "queries": queries}


def generate_scenario(n_obstacles: int, size: float, n_queries: int = 5, seed: int = 0,
                      wingspan: float = 2.0, coverage: float = 0.2, shapes: str = "mixed") -> Scenario:
    """A validated random Scenario (see generate_document)."""
    doc = generate_document(n_obstacles, size, n_queries, seed, wingspan, coverage, shapes)
    return parse_scenario(doc, label=f"<generated {doc['name']}>", default_name=doc["name"])


def size_range(wingspan: float = 2.0) -> tuple[float, float]:
    """Sides a generated square may have: room for query ends half a side apart, 2 wingspans
    in from the edges; and the whole area within the local frame's reach of the origin
    (which sits at one corner)."""
    return 10.0 * wingspan, math.floor(MAX_AREA_REACH_M / math.sqrt(2.0))


def _query_ends(rng: np.random.Generator, n: int, size: float, margin: float) -> np.ndarray:
    """Start/goal pairs at least half the area's side apart, away from the boundary (for a
    side in size_range, a random pair qualifies often enough for this loop to end quickly)."""
    out = []
    while len(out) < 2 * n:
        a, b = rng.uniform(margin, size - margin, (2, 2))
        if np.linalg.norm(a - b) >= 0.5 * size:
            out.extend([a, b])
    return np.asarray(out)


def _convex_polygon(rng: np.random.Generator, centre: np.ndarray, radius: float) -> list[list[float]]:
    k = int(rng.integers(3, 8))
    # Jittered, evenly spread angles on one circle: always convex, never a sliver.
    angles = np.linspace(0, 2 * math.pi, k, endpoint=False) + rng.uniform(0, 2 * math.pi / k * 0.6, k)
    angles += rng.uniform(0, 2 * math.pi)
    pts = centre + radius * np.c_[np.cos(angles), np.sin(angles)]
    return [_r(p) for p in pts]


def _rectangle(rng: np.random.Generator, centre: np.ndarray, radius: float) -> list[list[float]]:
    """A rotated rectangle inside the circle of ``radius``, 1:1 to 1:3, like a building."""
    angle = rng.uniform(0, math.pi)
    aspect = rng.uniform(1.0, 3.0)
    half_diag = radius * rng.uniform(0.8, 1.0)
    a = half_diag * aspect / math.hypot(aspect, 1.0)
    b = half_diag / math.hypot(aspect, 1.0)
    u = np.array([math.cos(angle), math.sin(angle)])
    v = np.array([-u[1], u[0]])
    return [_r(centre + sx * a * u + sy * b * v) for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1))]


def _r(p) -> list[float]:
    return [round(float(p[0]), 3), round(float(p[1]), 3)]
