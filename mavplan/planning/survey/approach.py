"""A plane's way into and out of a lane where the planned join meets it head-on.

A transit planned from point to point knows nothing of the heading the plane must have at its
ends: it may arrive at a lane's entry flying the other way, and no arc of the plane's radius
turns round on the few metres of turnaround there. Such a join is flown instead through a few
points beside the lane's end (a turn in from the side, or a hook from ahead of it), chosen
among a handful of shapes as the shortest that is free and turns no tighter than the radius.
"""

from __future__ import annotations

import itertools
from typing import Callable

import numpy as np

from mavplan.world.free_space import World

SIDE_RADII = 2.2  # the offset beside the lane's end, in turn radii (over 2: its legs are not merged away)


def approaches(end: np.ndarray, heading: np.ndarray, radius: float) -> list[np.ndarray]:
    """Chains of points (flown in order, then ``end``) that reach ``end`` flying along the unit
    vector ``heading`` after quarter turns only: none, from either side, and from either side
    by a hook from ahead of ``end`` or from behind it."""
    normal = np.array([-heading[1], heading[0]])
    step = SIDE_RADII * radius
    out = [np.zeros((0, 2))]
    for s in (1.0, -1.0):
        side = end + s * step * normal
        out.append(side[None])
        out.append(np.array([side + step * heading, side]))
        out.append(np.array([side - step * heading, side]))
    return out


def direction(a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    d = np.asarray(b, float) - np.asarray(a, float)
    n = float(np.hypot(*d))
    return d / n if n > 1e-9 else None


def best_approach(world: World, a: np.ndarray, b: np.ndarray, into: np.ndarray | None, out: np.ndarray | None,
                  radius: float, plan: Callable[[np.ndarray, np.ndarray], np.ndarray | None],
                  fly: Callable[[np.ndarray], np.ndarray | None]) -> np.ndarray | None:
    """The shortest join from ``a`` (reached flying along ``into``) to ``b`` (left flying along
    ``out``) through the approaches at either end, planned between them by ``plan`` (None where
    there is no path); ``fly`` rounds a candidate with its neighbouring legs and returns it, or
    None where it is not free or turns too tight. Ends without a heading get no approach. Tried
    at one end first, then at both; None where no shape flies."""
    from mavplan.planning.survey.joins import length

    starts = [c[::-1] for c in approaches(a, -into, radius)] if into is not None else [np.zeros((0, 2))]
    ends = approaches(b, out, radius) if out is not None else [np.zeros((0, 2))]
    pairs = list(itertools.product(range(len(starts)), range(len(ends))))
    tiers = ([p for p in pairs if (p[0] == 0) != (p[1] == 0)], [p for p in pairs if p[0] and p[1]])
    for tier in tiers:
        found: list[tuple[float, np.ndarray]] = []
        for i, j in tier:
            head, tail = starts[i], ends[j]
            if (len(head) and not world.points_free(head).all()) or (len(tail) and not world.points_free(tail).all()):
                continue
            middle = plan(head[-1] if len(head) else a, tail[0] if len(tail) else b)
            if middle is None:
                continue
            path = np.vstack([a[None], head, middle, tail, b[None]])
            path = path[np.r_[True, np.hypot(*np.diff(path, axis=0).T) > 1e-9]]
            flown = fly(path)
            if flown is not None:
                found.append((length(flown), path))
        if found:
            return min(found, key=lambda f: f[0])[1]
    return None




def climb_room(radius: float) -> float:
    """The straight first leg a plane needs after take-off: the climb-out to its least take-off
    altitude (mavplan.planning.profile) and a turn radius."""
    from mavplan.scenario.vehicles import PLANE_MIN_TAKEOFF_ALT_M, climb_out_distance

    return climb_out_distance(PLANE_MIN_TAKEOFF_ALT_M) + radius


def departures(world: World, start: np.ndarray, toward: np.ndarray, goal: np.ndarray,
               radius: float) -> list[np.ndarray]:
    """Where a plane taking off at ``start`` may end its straight climb-out (climb_room, and
    a turn more, ahead): along the first leg (to ``toward``), towards the lane (``goal``), then
    every 30 degrees round from it, nearest first; only those reached by a free straight line."""
    reach = climb_room(radius) + radius
    to_goal = float(np.arctan2(*(goal - start)[::-1]))
    headings = np.array([float(np.arctan2(*(toward - start)[::-1])), to_goal] +
                        [to_goal + np.radians(s * a) for a in range(30, 181, 30) for s in (1, -1)])
    ends = start + reach * np.c_[np.cos(headings), np.sin(headings)]
    ok = world.points_free(ends) & world.segments_free(np.repeat(start[None], len(ends), axis=0), ends)
    return [e for e, k in zip(ends, ok) if k]

__all__ = ["approaches", "best_approach", "climb_room", "departures", "direction"]
