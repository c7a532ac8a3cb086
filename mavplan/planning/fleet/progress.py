"""How far along its route a vehicle is, from where it is: its position projected onto the
route's segments near where it was last (in 3D, so that the climb at home and the descent at
the end are told apart from the path above them), never going back by more than a tolerance.

The fleet's coordinator uses it at run time to tell whether a vehicle has left a stretch or is
about to enter one, and the calibration to compare flights with their timelines.
"""

from __future__ import annotations

import numpy as np

from mavplan.planning.fleet.route import Route

BACK_M = 1.0  # the estimate may go back this far from the farthest it was (the track wobbles about the route)
AHEAD_M = 40.0  # and jump ahead at most this far between two positions
# Where the route passes the same place twice (a way back along the path), the nearer pass in
# arc length wins: a candidate this much farther from the route per metre ahead is as good.
AHEAD_COST = 0.1


class Progress:
    def __init__(self, route: Route, back: float = BACK_M, ahead: float = AHEAD_M):
        self.route = route
        self.a = route.points[:-1]
        self.d = np.diff(route.points, axis=0)
        self.len2 = np.maximum(np.einsum("ij,ij->i", self.d, self.d), 1e-12)
        self.s = 0.0
        self.top = 0.0  # the farthest it has been
        self.back, self.ahead = back, ahead
        self.off = 0.0  # distance of the last position from the route

    def update(self, xyz) -> float:
        """The arc length of position ``xyz`` (local x, y and m above home)."""
        p = np.asarray(xyz, float).reshape(3)
        r = self.route
        length = np.sqrt(self.len2)
        # the foot on each segment, within the part of it that the window allows
        lo = np.clip((self.top - self.back - r.s[:-1]) / length, 0.0, 1.0)
        hi = np.clip((self.top + self.ahead - r.s[:-1]) / length, 0.0, 1.0)
        f = np.clip(np.einsum("ij,ij->i", p - self.a, self.d) / self.len2, lo, hi)
        foot = self.a + f[:, None] * self.d
        dist = np.linalg.norm(foot - p, axis=1)
        at = r.s[:-1] + f * length
        near = (r.s[1:] >= self.top - self.back) & (r.s[:-1] <= self.top + self.ahead)
        cost = np.where(near, dist + AHEAD_COST * np.maximum(at - self.top, 0.0), np.inf)
        k = int(np.argmin(cost))
        self.off = float(dist[k])
        self.s = max(float(np.clip(at[k], self.top - self.back, self.top + self.ahead)), 0.0)
        self.top = max(self.top, self.s)
        return self.s

    def track(self, xyz: np.ndarray) -> np.ndarray:
        """Arc lengths of a whole track, in order, made non-decreasing."""
        out = np.array([self.update(p) for p in np.asarray(xyz, float).reshape(-1, 3)])
        return np.maximum.accumulate(out) if len(out) else out


__all__ = ["Progress"]
