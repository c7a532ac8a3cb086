"""Generated maps that are hard for roadmap planners: narrow passages, U-shaped traps, spirals
and dense fields. Reproducible from a seed; every query's ends are valid.

* ``passage``: a wall across the map with one gap whose free width (after the wall grows by
  the wingspan on both sides) is between one and three wingspans, at a random place;
  a second, wider gap far away makes the shortest way the narrow one for some queries.
* ``trap``: U-shaped obstacles with the start inside the U and the goal behind its base:
  the way out through the opening, then round the shorter arm (the arms differ in length).
* ``spiral``: a square spiral wall with the start at its centre and the goal outside; its
  corridor is one to three wingspans wide once the walls grow.
* ``field``: 55 random circles and convex polygons, about 35 % of the area, with queries
  across it: many ways round, several within a few per cent of each other.

Every map is a 100 m square with a 2 m wingspan. ``hard_scenario(kind, seed)`` returns a
validated Scenario; ``HARD_KINDS`` lists the kinds.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mavplan.scenario.generate import DEFAULT_ORIGIN, _convex_polygon, _r
from mavplan.scenario.files import parse_scenario
from mavplan.scenario.model import Scenario

HARD_KINDS = ("passage", "trap", "spiral", "field")
SIZE = 100.0
WINGSPAN = 2.0
GROW = WINGSPAN + 0.01  # what the world grows obstacles by (wingspan + its 1 cm margin)


def _box(x0: float, y0: float, x1: float, y1: float) -> dict[str, Any]:
    return {"polygon": [_r((x0, y0)), _r((x1, y0)), _r((x1, y1)), _r((x0, y1))]}


def _doc(name: str, obstacles: list, queries: list) -> dict[str, Any]:
    return {"name": name, "origin": dict(DEFAULT_ORIGIN),
            "area": [[0, 0], [SIZE, 0], [SIZE, SIZE], [0, SIZE]],
            "vehicle": {"wingspan": WINGSPAN, "altitude": 20.0, "speed": 5.0, "autopilot": "ardupilot"},
            "obstacles": obstacles, "queries": [{"start": _r(s), "goal": _r(g)} for s, g in queries]}


def _gap_for(free_width: float) -> float:
    """Raw gap that leaves ``free_width`` of room for the centre line once both sides grow."""
    return free_width + 2 * GROW


def passage(seed: int) -> dict[str, Any]:
    rng = np.random.default_rng([seed, 1])
    free = WINGSPAN * rng.uniform(1.0, 3.0)
    gap = _gap_for(free)
    x0, t = rng.uniform(40, 60), rng.uniform(2, 6)  # wall position and thickness
    y = rng.uniform(20, 80)  # centre of the narrow gap
    wide_y = 8.0 if y > 50 else 92.0  # a wide gap far from it
    wide = 14.0
    lo, hi = sorted([(y - gap / 2, y + gap / 2), (wide_y - wide / 2, wide_y + wide / 2)])
    walls = [_box(x0, -5, x0 + t, lo[0]), _box(x0, lo[1], x0 + t, hi[0]), _box(x0, hi[1], x0 + t, SIZE + 5)]
    queries = [((10, y + rng.uniform(-15, 15)), (90, y + rng.uniform(-15, 15))),
               ((rng.uniform(5, 20), rng.uniform(5, 95)), (rng.uniform(80, 95), rng.uniform(5, 95))),
               ((x0 - 6, y), (x0 + t + 6, y + rng.uniform(-3, 3)))]
    return _doc(f"passage-s{seed}", walls, queries)


def _u(cx: float, cy: float, width: float, depth: float, t: float, left: float, right: float,
       angle: float) -> list[dict[str, Any]]:
    """A U open towards +y (before rotation by ``angle``): base at the bottom, arms of lengths
    ``left`` and ``right`` (so that one way round is shorter)."""
    parts = [(-width / 2, -t, width / 2, 0.0),  # base
             (-width / 2, 0.0, -width / 2 + t, left),  # left arm
             (width / 2 - t, 0.0, width / 2, right)]  # right arm
    c, s = math.cos(angle), math.sin(angle)
    out = []
    for x0, y0, x1, y1 in parts:
        corners = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
        xy = corners @ np.array([[c, s], [-s, c]]) + [cx, cy]
        out.append({"polygon": [_r(p) for p in xy]})
    return out


def trap(seed: int) -> dict[str, Any]:
    rng = np.random.default_rng([seed, 2])
    angle = rng.choice([0.0, math.pi / 2, math.pi, 3 * math.pi / 2]) + rng.uniform(-0.3, 0.3)
    width, t = rng.uniform(24, 36), 3.0
    left, right = rng.uniform(20, 34), rng.uniform(20, 34)
    cx, cy = 50.0, 50.0
    obstacles = _u(cx, cy, width, 0.0, t, left, right, angle)
    c, s = math.cos(angle), math.sin(angle)

    def at(u: float, v: float) -> tuple[float, float]:  # U coordinates -> map
        return (cx + u * c - v * s, cy + u * s + v * c)

    inside = at(rng.uniform(-width / 4, width / 4), rng.uniform(3 + GROW, min(left, right) - 6))
    behind = at(rng.uniform(-width / 3, width / 3), -t - rng.uniform(10, 25))
    # a second, smaller trap in a corner, and a few boxes to make the way round uneven
    obstacles += _u(18.0, 18.0, 14.0, 0.0, 2.0, 10.0, 12.0, rng.uniform(0, 2 * math.pi))
    queries = [(inside, behind), (behind, inside), (at(0, min(left, right) / 2), (90.0, 90.0))]
    return _doc(f"trap-s{seed}", obstacles, queries)


def spiral(seed: int) -> dict[str, Any]:
    rng = np.random.default_rng([seed, 3])
    free = WINGSPAN * rng.uniform(1.2, 3.0)  # free corridor width
    t = 1.5  # wall thickness
    pitch = free + 2 * GROW + t  # wall centre to wall centre
    turns = 6  # at most: legs stop at the area's margin
    cx, cy = 50.0 + rng.uniform(-5, 5), 50.0 + rng.uniform(-5, 5)
    # A square spiral: legs of growing length, turning left; each leg is a bar.
    obstacles = []
    x, y = cx + pitch / 2, cy - pitch / 2
    direction = 0
    length = pitch
    for k in range(4 * turns):
        dx, dy = [(0, 1), (-1, 0), (0, -1), (1, 0)][direction]
        nx, ny = x + dx * length, y + dy * length
        if not (12 <= nx <= SIZE - 12 and 12 <= ny <= SIZE - 12):
            break  # the spiral ends where it would leave room for the way round it
        x0, x1 = sorted([x, nx])
        y0, y1 = sorted([y, ny])
        obstacles.append(_box(x0 - t / 2, y0 - t / 2, x1 + t / 2, y1 + t / 2))
        x, y = nx, ny
        direction = (direction + 1) % 4
        if k % 2 == 1:
            length += pitch
    outside = [(5.0, 5.0), (95.0, 95.0), (5.0, 95.0)]
    queries = [((cx, cy), outside[seed % 3]), (outside[(seed + 1) % 3], (cx, cy))]
    return _doc(f"spiral-s{seed}", obstacles, queries)


def field(seed: int) -> dict[str, Any]:
    rng = np.random.default_rng([seed, 4])
    n, coverage = 55, 0.35
    typical = math.sqrt(coverage * SIZE * SIZE / n / math.pi)
    ends = [((4.0, rng.uniform(10, 90)), (96.0, rng.uniform(10, 90))),
            ((rng.uniform(10, 90), 4.0), (rng.uniform(10, 90), 96.0)),
            ((4.0, 4.0), (96.0, 96.0)), ((4.0, 96.0), (96.0, 4.0))]
    points = np.array([p for q in ends for p in q])
    obstacles: list[dict[str, Any]] = []
    while len(obstacles) < n:
        c = rng.uniform(0, SIZE, 2)
        r = typical * rng.uniform(0.5, 1.3)
        if np.min(np.linalg.norm(points - c, axis=1)) <= r + WINGSPAN + 2.5:
            continue
        if rng.random() < 0.35:
            obstacles.append({"circle": {"center": _r(c), "radius": round(float(r), 3)}})
        else:
            obstacles.append({"polygon": _convex_polygon(rng, c, r)})
    return _doc(f"field-s{seed}", obstacles, ends)


_MAKERS = {"passage": passage, "trap": trap, "spiral": spiral, "field": field}


def hard_document(kind: str, seed: int = 0) -> dict[str, Any]:
    """The scenario document (the YAML schema as Python data) of one hard map."""
    if kind not in _MAKERS:
        raise ValueError(f"unknown hard map kind {kind!r} (choose from {', '.join(HARD_KINDS)})")
    return _MAKERS[kind](seed)


def hard_scenario(kind: str, seed: int = 0) -> Scenario:
    doc = hard_document(kind, seed)
    return parse_scenario(doc, label=f"<generated {doc['name']}>", default_name=doc["name"])
