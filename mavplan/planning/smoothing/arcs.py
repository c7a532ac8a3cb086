"""Stage 4: corners rounded with circular arcs of a minimum turn radius, sampled into waypoints
that circumscribe each arc; a corner whose arc would touch an obstacle is pushed outward, and
where no push frees it, that corner's radius is reduced."""

from __future__ import annotations

import math

import numpy as np

from mavplan.planning.smoothing.merge import merge_short_turns
from mavplan.planning.smoothing.paths import CLEARANCE_TOL, MIN_ARC_RADIUS, dedupe
from mavplan.world.free_space import World


def round_corners(world: World, path: np.ndarray, radius: float,
                  arc_step_deg: float = 15.0) -> tuple[np.ndarray, float]:
    """Replace each corner by a tangent arc of ``radius``, sampled every ``arc_step_deg``.

    The rounded path is the fillet of a polyline of corners: each arc is tangent to the two
    legs of its corner, so arcs and legs join without a kink. A taut path touches the
    obstacles at its corners, and an arc tangent to both legs cuts inside the corner by
    radius * (1 / cos(turn / 2) - 1), into the obstacle. So, corner by corner, the corner is
    first pushed outward along its bisector by up to three times that depth (the vehicle
    swings wide round the obstacle, as a fixed-wing must), alone or with the next and/or the
    previous corner pushed outward too (at an S-bend the leg between two corners that wrap
    obstacles on opposite sides would otherwise swing into one of them); only if no push
    frees the arc is the radius reduced: halved until an arc fits
    (down to radius / 16 or MIN_ARC_RADIUS, whichever is smaller; then the corner stays sharp),
    then the largest radius that fits is
    narrowed down. An arc uses at most what the previous arc left of its incoming leg and
    half of its outgoing one. Every choice is checked on the stretch of path it changes.
    Returns the path and the smallest radius flown (inf when no corner needed rounding,
    0 when one stays sharp).
    """
    pts = merge_short_turns(world, np.array(path, float), radius)
    n = len(pts)
    radii = np.zeros(n)
    turning = np.zeros(n, bool)
    for k in range(1, n - 1):
        turn = _turn(pts[k - 1], pts[k], pts[k + 1])
        if turn is None or abs(turn) < 1e-6:
            continue
        turning[k] = True
        found = _round_corner(world, pts, radii, k, radius, arc_step_deg)
        if found is not None:
            pts, radii = found
    out = _filleted(pts, radii, arc_step_deg, 0, n - 1)
    if out is None:  # cannot happen: every corner was fitted with its final neighbours
        return dedupe(pts), 0.0
    return dedupe(out), float(radii[turning].min()) if turning.any() else math.inf


def _round_corner(world: World, pts: np.ndarray, radii: np.ndarray, k: int, radius: float, step_deg: float):
    """The corners and radii with corner k rounded by the largest radius that fits (see
    round_corners), or None where it stays sharp."""
    n = len(pts)
    turn0 = abs(_turn(pts[k - 1], pts[k], pts[k + 1]))
    out_c = _outward(pts[k - 1], pts[k], pts[k + 1])
    # The neighbours that may be pushed along with the corner: the next one, and the previous
    # one (already rounded) when it has a corner of its own, each outward of its own turn.
    out_n = out_p = None
    turn_n = turn_p = 0.0
    if k + 2 < n:
        t = _turn(pts[k], pts[k + 1], pts[k + 2])
        if t is not None and abs(t) >= 1e-6:
            out_n, turn_n = _outward(pts[k], pts[k + 1], pts[k + 2]), abs(t)
    if k >= 2:
        t = _turn(pts[k - 2], pts[k - 1], pts[k])
        if t is not None and abs(t) >= 1e-6:
            out_p, turn_p = _outward(pts[k - 2], pts[k - 1], pts[k]), abs(t)
    modes = [(p, q) for p in (False, True) for q in (False, True)  # (push previous, push next)
             if (out_p is not None or not p) and (out_n is not None or not q)]

    def attempt(r: float):
        depth = r * (1.0 / math.cos(turn0 / 2) - 1.0)
        depth_n = r * (1.0 / math.cos(turn_n / 2) - 1.0)
        depth_p = max(r, radii[k - 1]) * (1.0 / math.cos(turn_p / 2) - 1.0)
        for push in (0.0, 0.5, 1.0, 1.5, 2.0, 3.0):
            for push_prev, push_next in (modes[:1] if push == 0.0 else modes):
                trial, tr = pts.copy(), radii.copy()
                trial[k] = pts[k] + out_c * push * depth
                if push_next:
                    trial[k + 1] = pts[k + 1] + out_n * push * depth_n
                if push_prev:
                    trial[k - 1] = pts[k - 1] + out_p * push * depth_p
                tr[k] = r
                # the stretch the choice changes: from where the arc two (three) corners back
                # ends, to the next corner (or the one after it, when the next one moved)
                window = _filleted(trial, tr, step_deg, max(k - (3 if push_prev else 2), 0),
                                   k + 2 if push_next else k + 1)
                if window is not None and world.path_free(window) and \
                        world.path_clearance(window) >= world.inflation - CLEARANCE_TOL:
                    return trial, tr
        return None

    r = radius
    found = None
    # However large the request, keep halving down to a small absolute radius: a bigger
    # request must never end in a sharper corner than a smaller one would.
    floor = min(radius / 16, MIN_ARC_RADIUS)
    while r >= floor:
        found = attempt(r)
        if found is not None:
            break
        r /= 2
    if found is not None and r < radius:
        lo_r, hi_r = r, 2 * r
        for _ in range(6):
            mid = math.sqrt(lo_r * hi_r)
            better = attempt(mid)
            if better is not None:
                lo_r, found = mid, better
            else:
                hi_r = mid
    return found


def _filleted(pts: np.ndarray, radii: np.ndarray, step_deg: float, lo: int, hi: int) -> np.ndarray | None:
    """The path from corner ``lo`` (from where its arc ends) to corner ``hi`` (sharp), each
    corner between with radii > 0 replaced by its arc; None where arcs do not fit their legs
    (two arcs share a leg; an arc before an interior ``hi`` may use half of its leg)."""
    n = len(pts)
    tangent = np.zeros(hi + 1)
    turns = {}
    for j in range(max(lo, 1), min(hi, n - 2) + 1):
        if radii[j] > 0 and j < hi:
            t = _turn(pts[j - 1], pts[j], pts[j + 1])
            if t is not None and abs(t) >= 1e-6:
                turns[j] = t
                tangent[j] = radii[j] * math.tan(abs(t) / 2)
    legs = np.linalg.norm(np.diff(pts[lo:hi + 1], axis=0), axis=1)
    use = tangent[lo:hi] + tangent[lo + 1:hi + 1]
    if hi < n - 1:
        use[-1] = 2 * tangent[hi - 1]  # leave the undecided corner hi half of its leg
    if np.any(use > legs * (1 + 1e-12)):
        return None
    out = [pts[lo] + (pts[lo + 1] - pts[lo]) / legs[0] * tangent[lo]] if tangent[lo] > 0 else [pts[lo]]
    for j in range(lo + 1, hi):
        if j in turns:
            out.extend(_arc(pts[j - 1], pts[j], pts[j + 1], radii[j], turns[j], tangent[j], step_deg))
        else:
            out.append(pts[j])
    out.append(pts[hi])
    return np.asarray(out)


def _turn(a: np.ndarray, c: np.ndarray, b: np.ndarray) -> float | None:
    """Signed heading change at c (radians, left positive), None for degenerate legs."""
    u, v = c - a, b - c
    if np.linalg.norm(u) < 1e-9 or np.linalg.norm(v) < 1e-9:
        return None
    return math.atan2(u[0] * v[1] - u[1] * v[0], float(np.dot(u, v)))


def _outward(a: np.ndarray, c: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Unit vector at corner c pointing away from the inside of the turn."""
    u = (a - c) / np.linalg.norm(a - c)
    v = (b - c) / np.linalg.norm(b - c)
    inside = u + v
    norm = np.linalg.norm(inside)
    return -inside / norm if norm > 1e-12 else np.zeros(2)


def _arc(a: np.ndarray, c: np.ndarray, b: np.ndarray, r: float, turn: float, t: float,
         step_deg: float) -> np.ndarray:
    """Waypoints of the arc of radius r tangent to legs a-c and c-b (turning by ``turn``, with
    tangent points ``t`` from the corner)."""
    u = (c - a) / np.linalg.norm(c - a)
    v = (b - c) / np.linalg.norm(b - c)
    p0, p1 = c - u * t, c + v * t
    normal = np.array([-u[1], u[0]]) * (1.0 if turn > 0 else -1.0)
    centre = p0 + normal * r
    # Circumscribe the arc: vertices at mid-angles on radius r / cos(step / 2), so that every
    # chord is tangent to the arc and the waypoints swing outside it, never cutting inside.
    steps = max(1, int(math.ceil(math.degrees(abs(turn)) / step_deg)))
    step = turn / steps
    start_angle = math.atan2(p0[1] - centre[1], p0[0] - centre[0])
    angles = start_angle + step * (np.arange(steps) + 0.5)
    out = np.empty((steps + 2, 2))
    out[0], out[-1] = p0, p1
    reach = r / math.cos(abs(step) / 2)
    out[1:-1, 0] = centre[0] + reach * np.cos(angles)
    out[1:-1, 1] = centre[1] + reach * np.sin(angles)
    return out


__all__ = ["round_corners"]
