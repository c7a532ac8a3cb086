"""A plane's default end that fits, for `mavplan plan` and `mavplan export`.

A plane ends circling its last goal by default (``loiter``, 1.5 turn radii: mavplan.legs). Where
that circle is not free - a goal near an obstacle or the area's edge - the default does not
fail: the circle is moved to touch the goal on the side it turns to, tangent to the way the
plane arrives (clockwise on the right, counter-clockwise on the left), where that one is free;
else the flight lands at the goal (the landing sequence, mavplan.profile). An end the scenario
or the command line asks for is kept as it is (and refused where it does not fit).
"""

from __future__ import annotations

import dataclasses

import numpy as np

RING_POINTS = 73


def circle(centre: np.ndarray, radius: float) -> np.ndarray:
    t = np.linspace(0.0, 2 * np.pi, RING_POINTS)
    return np.asarray(centre, float) + abs(radius) * np.c_[np.cos(t), np.sin(t)]


def settle_default_end(world, path: np.ndarray, last, vehicle):
    """(the last leg's settings, a note saying what was chosen, or None when nothing changed)."""
    if not (vehicle.is_plane and last.end == "loiter" and last.end_default and last.loiter_radius
            and last.loiter_center is None and len(path) > 1):
        return last, None
    goal = np.asarray(path[-1], float)
    r = abs(float(last.loiter_radius))
    if world.path_free(circle(goal, r)):
        return last, None
    arrive = goal - np.asarray(path[-2], float)
    arrive = arrive / max(float(np.hypot(*arrive)), 1e-12)
    for right in (True, False):
        n = np.array([arrive[1], -arrive[0]]) if right else np.array([-arrive[1], arrive[0]])
        centre = goal + n * r
        if world.path_free(circle(centre, r)):
            side = "clockwise, on the right" if right else "counter-clockwise, on the left"
            return dataclasses.replace(last, loiter_center=(float(centre[0]), float(centre[1])),
                                       loiter_radius=r if right else -r), \
                (f"the {r:g} m loiter circle round the goal is not free: circling beside it instead ({side} of the "
                 "way in, through the goal)")
    return dataclasses.replace(last, end="land"), \
        f"no {r:g} m loiter circle round or beside the goal is free: landing at the goal instead"


__all__ = ["settle_default_end"]
