"""How far apart predicted timelines keep the vehicles: the closest two come at one instant,
and every place where two could come within the separation once each is allowed its time
buffer (a vehicle at time t may be anywhere its timeline puts it within t +/- its buffer).

Timelines are sampled every ``dt`` seconds; between samples a vehicle moves at most its speed
times ``dt``, which ``slack`` adds to the distance a pair must keep. Pairs of samples near each
other are found with scipy's k-d tree, so that long flights cost what their near passes cost.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mavplan.planning.fleet.timeline import Timeline

DT_S = 0.1


@dataclass(frozen=True)
class Closest:
    """Where and when two vehicles come closest (horizontally, among the moments they are not
    vertically separated)."""

    distance: float
    pair: tuple[int, int]
    t: float
    where: tuple[tuple[float, float], tuple[float, float]]


@dataclass(frozen=True)
class Conflict:
    pair: tuple[int, int]
    t: tuple[float, float]  # the two vehicles' times
    where: tuple[tuple[float, float], tuple[float, float]]
    distance: float


def sample(timelines: list[Timeline], dt: float = DT_S, before: float = 0.0,
           after: float = 0.0) -> tuple[np.ndarray, list[np.ndarray]]:
    """A common time grid from ``-before`` to the last end plus ``after``, and each vehicle's
    (x, y, z) on it."""
    end = max(t.end_time for t in timelines) + after
    times = np.arange(-before, end + dt, dt)
    return times, [t.positions(times) for t in timelines]


def separated(pi: np.ndarray, pj: np.ndarray, horizontal: float, vertical: float | None) -> np.ndarray:
    """Horizontal distance of each pair of positions, infinite where they are vertically separated."""
    d = np.hypot(pi[..., 0] - pj[..., 0], pi[..., 1] - pj[..., 1])
    if vertical is not None:
        d = np.where(np.abs(pi[..., 2] - pj[..., 2]) >= vertical, np.inf, d)
    return d


def closest_approach(timelines: list[Timeline], vertical: float | None = None, dt: float = DT_S) -> Closest | None:
    """The closest two vehicles come at one instant (None with fewer than two)."""
    times, pos = sample(timelines, dt)
    best: Closest | None = None
    for i in range(len(timelines)):
        for j in range(i + 1, len(timelines)):
            d = separated(pos[i], pos[j], 0.0, vertical)
            k = int(np.argmin(d))
            if best is None or d[k] < best.distance:
                best = Closest(float(d[k]), (i, j), float(times[k]),
                               (tuple(map(float, pos[i][k, :2])), tuple(map(float, pos[j][k, :2]))))
    return best


def buffered_conflicts(timelines: list[Timeline], horizontal: float, vertical: float | None = None,
                       dt: float = DT_S, limit: int = 10) -> list[Conflict]:
    """Places where two vehicles could come within ``horizontal`` (and ``vertical``) of each
    other, each allowed its time buffer (the routes' kinematics): the nearest ``limit`` of them."""
    from scipy.spatial import cKDTree

    widest = max(t.route.kin.buffer(t.end_time) for t in timelines)
    times, pos = sample(timelines, dt, before=widest, after=widest)
    fastest = max(float(np.max(t.route.speed)) for t in timelines)
    slack = fastest * dt
    out: list[Conflict] = []
    for i in range(len(timelines)):
        ti = cKDTree(pos[i][:, :2])
        bi = timelines[i].route.kin.buffer
        for j in range(i + 1, len(timelines)):
            bj = timelines[j].route.kin.buffer
            pairs = ti.sparse_distance_matrix(cKDTree(pos[j][:, :2]), horizontal + slack, output_type="ndarray")
            if not len(pairs):
                continue
            a, b = pairs["i"], pairs["j"]
            near = np.abs(times[a] - times[b]) <= bi(times[a]) + bj(times[b])
            if vertical is not None:
                near &= np.abs(pos[i][a, 2] - pos[j][b, 2]) < vertical
            for k in np.flatnonzero(near)[np.argsort(pairs["v"][near])][:limit]:
                out.append(Conflict((i, j), (float(times[a[k]]), float(times[b[k]])),
                                    (tuple(map(float, pos[i][a[k], :2])), tuple(map(float, pos[j][b[k], :2]))),
                                    float(pairs["v"][k])))
    return sorted(out, key=lambda c: c.distance)[:limit]


__all__ = ["Closest", "Conflict", "closest_approach", "buffered_conflicts", "separated", "sample", "DT_S"]
