"""Where two fleet members' routes come within the separation of each other: the stretches
they share, found on the geometry alone, whatever the timing.

A *run* of route A with respect to route B is an interval of A's arc length whose points are
within the separation (plus the tracking tolerance) of some point of B's route; two runs, one
of each, are *linked* when some point of one is that close to some point of the other. Two
vehicles can only come that close while each is inside a run of a linked pair, so a schedule
that never has both inside the two runs of any linked pair at once keeps them separated -
however fast or slow each of them flies. Routes are sampled every ``step`` metres and the pairs
found with scipy's k-d tree; the tolerance absorbs the sampling.

A *gate* is where a vehicle is held before a run: outside every run it has with anyone, far
enough before the run for it to stop in time (a vehicle held there is in nobody's way, which
also keeps holds free of deadlock).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mavplan.planning.fleet.route import Route

SAMPLE_M = 0.25
GATE_MARGIN_M = 0.5  # beyond the stopping distance


@dataclass(frozen=True)
class Run:
    vehicle: int
    s0: float
    s1: float


@dataclass(frozen=True)
class Link:
    """Two linked runs, and the nearest their routes come there."""

    a: Run
    b: Run
    distance: float  # horizontal, m, between the routes' nearest sampled points
    where_a: tuple[float, float]  # the nearest points, local metres
    where_b: tuple[float, float]


@dataclass(frozen=True)
class Gate:
    """Where a vehicle waits before a run: ``s`` on its route; ``stop``: it must come to rest
    there (a new stop on its route), having no room to stop from speed in time."""

    s: float
    stop: bool


def shared_stretches(routes: list[Route], horizontal: float, vertical: float | None = None,
                     step: float = SAMPLE_M) -> list[Link]:
    """Every linked pair of runs between every two routes, each pair's distance widened by both
    vehicles' tracking errors (their kinematics') and the sampling step."""
    from scipy.spatial import cKDTree

    samples = [r.sample(step) for r in routes]
    trees = [cKDTree(p[:, :2]) for _, p in samples]
    links: list[Link] = []
    for i in range(len(routes)):
        for j in range(i + 1, len(routes)):
            tolerance = routes[i].kin.track_error + routes[j].kin.track_error
            reach = horizontal + tolerance + step
            (si, pi), (sj, pj) = samples[i], samples[j]
            pairs = trees[i].sparse_distance_matrix(trees[j], reach, output_type="ndarray")
            if not len(pairs):
                continue
            a, b, d = pairs["i"], pairs["j"], pairs["v"]
            if vertical is not None:
                keep = np.abs(pi[a, 2] - pj[b, 2]) < vertical + tolerance
                a, b, d = a[keep], b[keep], d[keep]
                if not len(a):
                    continue
            runs_i, id_i = _runs(si, a, step)
            runs_j, id_j = _runs(sj, b, step)
            ra, rb = id_i[a], id_j[b]
            for u, v in sorted(set(zip(ra.tolist(), rb.tolist()))):
                sel = np.flatnonzero((ra == u) & (rb == v))
                k = sel[np.argmin(d[sel])]
                links.append(Link(Run(i, *runs_i[u]), Run(j, *runs_j[v]), float(d[k]),
                                  (float(pi[a[k], 0]), float(pi[a[k], 1])), (float(pj[b[k], 0]), float(pj[b[k], 1]))))
    return links


def _runs(s: np.ndarray, hits: np.ndarray, step: float) -> tuple[list[tuple[float, float]], np.ndarray]:
    """Contiguous runs of the sample indices ``hits`` as arc-length intervals (widened by a step
    each way, within the route), and each sample's run index (-1 outside any)."""
    mask = np.zeros(len(s), bool)
    mask[hits] = True
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    ids = np.full(len(s), -1)
    runs = []
    for n, (a, b) in enumerate(zip(starts, stops)):
        ids[a:b + 1] = n
        runs.append((max(float(s[a]) - step, 0.0) if a > 0 else 0.0,
                     min(float(s[b]) + step, float(s[-1])) if b < len(s) - 1 else float(s[-1])))
    return runs, ids


def merged_runs(links: list[Link], vehicle: int) -> list[tuple[float, float]]:
    """The union of every run of ``vehicle``, as sorted disjoint intervals."""
    spans = sorted((r.s0, r.s1) for link in links for r in (link.a, link.b) if r.vehicle == vehicle)
    out: list[list[float]] = []
    for a, b in spans:
        if out and a <= out[-1][1] + 1e-9:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return [(a, b) for a, b in out]


def gate_before(route: Route, run: Run, merged: list[tuple[float, float]]) -> Gate | None:
    """Where to hold ``route``'s vehicle before ``run``: in the free stretch before the runs that
    ``run`` begins among, on its horizontal path; None where there is no room to stop."""
    kin = route.kin
    start = next((a for a, b in merged if a <= run.s0 + 1e-9 <= b + 1e-9), run.s0)
    before = [b for a, b in merged if b < start - 1e-9]
    free_from = max(before) if before else 0.0
    first_stop = float(route.s[1])  # the first waypoint, above home after the climb
    free_from = max(free_from, first_stop)
    speed = route.horizontal_speed(max(start - 1e-3, 0.0))
    setting_off = kin.setting_off_distance(speed) + GATE_MARGIN_M
    if start - free_from < setting_off:
        return None
    reach = kin.stopping_distance(speed) + GATE_MARGIN_M
    if start - reach >= free_from:
        return Gate(start - reach, stop=False)
    # no room to stop from speed: it comes to rest at the latest point it can, and is held there
    candidates = route.stop_positions()
    at_rest = candidates[(candidates >= free_from - 1e-9) & (candidates <= start - setting_off)]
    if len(at_rest):
        return Gate(float(at_rest.max()), stop=False)
    return Gate(max(free_from, start - setting_off), stop=True)


__all__ = ["Run", "Link", "Gate", "shared_stretches", "merged_runs", "gate_before", "SAMPLE_M"]
