"""The vertical profile of a mission: what the vehicle flies over the ground, and how low it
can be on the way, checked against the obstacles it flies over.

A multicopter or VTOL climbs and descends vertically at the ends (points that keep the
wingspan from every obstacle) and flies the whole path at its cruise altitude, so nothing
below that altitude matters. A plane does not:

- It takes off climbing straight ahead along the first leg to its take-off altitude
  (mavplan.scenario.vehicles.takeoff_altitude: lower where the first leg is short, so that the plane
  can turn where the path does, but never below 12 m), reached ``climb_out_distance`` from the
  start. Where the first leg is shorter than that, the plane flies on past the first corner,
  and path points it would have to turn back for (within the climb-out plus one turn radius of
  the start) are left out; the line from the climb-out's end to the next point is checked. Its altitude is taken to be at least s * tan(PLANE_CLIMB_DEG) at ground
  distance s from the start, up to the cruise altitude.
- Landing, it glides down the end of the planned path at LANDING_SLOPE_DEG: the approach
  waypoints carry the glide's altitudes (legs longer than APPROACH_LEG_M are split), and the
  final glide to touchdown is the path's last leg. Between approach waypoints the plane may
  already be at the next one's altitude, and that is what is checked.

Every piece of the track is then checked against the overflown obstacles it passes (grown by
the wingspan): the vehicle must be at least ``vertical_clearance`` above each one's top.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from mavplan.scenario.vehicles import (APPROACH_LEG_M, LANDING_SLOPE_DEG, PLANE_CLIMB_DEG, approach_distance,
                              climb_out_distance, takeoff_altitude)

PIECE_M = 5.0  # climbs and glides are checked in pieces this long, each at its lower end's altitude


@dataclass
class Profile:
    """The ground track of a mission and its altitudes (m above home)."""

    waypoints: np.ndarray  # (W, 2) path points the mission flies to, in order (local m)
    waypoint_alt: np.ndarray  # (W,) the altitude each waypoint is given
    path_index: np.ndarray  # (W,) index of each waypoint in the planned path (-1: an inserted approach point)
    track: np.ndarray  # (K, 2) the ground track: take-off point, climb-out, waypoints
    takeoff_alt: float  # NAV_TAKEOFF altitude
    takeoff_xy: np.ndarray  # where NAV_TAKEOFF points (a plane: the end of its straight climb)
    skipped: int = 0  # path points after the start that a plane leaves out after its climb-out
    on_path: bool = True  # whether a plane's climb-out ends on the first leg (it then flies the path)
    land_start: int | None = None  # index into waypoints of the first one of the landing approach
    pieces: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None  # (a, b, lowest altitude) per piece
    # filled in by the mission builder: (lat, lon) of takeoff_xy and of each waypoint
    takeoff_latlon: tuple[float, float] | None = None
    waypoint_latlon: np.ndarray | None = None


def vertical_profile(vehicle, point_alt, path: np.ndarray, end: str) -> Profile:
    """The profile of a mission along ``path`` (local m), each point cruising at ``point_alt``
    (m above home: one number, or one per point)."""
    path = np.asarray(path, float).reshape(-1, 2)
    alt = np.broadcast_to(np.asarray(point_alt, float), (len(path),)).astype(float)
    if vehicle.type != "plane" or len(path) < 2:
        prof = Profile(path, alt, np.arange(len(path)), path, float(alt[0]), path[0])
        prof.pieces = (path[:-1], path[1:], np.minimum(alt[:-1], alt[1:]))
        return prof
    return _plane_profile(vehicle, alt, path, end)


def _plane_profile(vehicle, point_alt: np.ndarray, path: np.ndarray, end: str) -> Profile:
    radius = vehicle.turn_radius() or 0.0
    cruise = float(point_alt[0])
    start = path[0]
    # the first leg's direction, from the first point a metre or more away (a flight that starts
    # a few millimetres from its query's start has a leg that short first)
    away = np.flatnonzero(np.hypot(*(path - start).T) >= 1.0)
    first = path[int(away[0]) if len(away) else 1] - start
    first_leg = float(np.hypot(*first))
    # climb no higher before turning than the first leg leaves room for, turn included
    t_alt = takeoff_altitude(cruise, first_leg - radius)
    climb = climb_out_distance(t_alt)
    heading = first / max(first_leg, 1e-12)
    climb_end = start + heading * climb
    # Where the first leg is long enough, the plane reaches its take-off altitude on it and
    # flies the path from there; where it is not, it overshoots the first corner, and leaves
    # out the points it would have to turn back for (within the climb-out plus a turn radius).
    dist = np.hypot(*(path - start).T)
    keep = np.flatnonzero(dist >= (climb if first_leg >= climb else climb + radius))
    k0 = int(keep[0]) if len(keep) else len(path) - 1
    skipped = k0 - 1
    wps = path[k0:]
    index = np.arange(k0, len(path))
    alt = point_alt[k0:].copy()
    land_start = None
    if end == "land":
        wps, index, alt, land_start = _approach(wps, index, alt)
    track = np.vstack([start, climb_end, wps])
    prof = Profile(wps, alt, index, track, t_alt, climb_end, skipped=skipped, land_start=land_start,
                   on_path=first_leg >= climb)
    prof.pieces = _pieces(track, np.r_[0.0, alt[0], alt], end == "land")
    return prof


def _approach(wps: np.ndarray, index: np.ndarray, base_alt: np.ndarray):
    """The waypoints with the glide's altitudes: descending at LANDING_SLOPE_DEG to the last
    one (touchdown) along the waypoints, long approach legs split, and the glide's start
    inserted as a waypoint (DO_LAND_START goes before it)."""
    slope = math.tan(math.radians(LANDING_SLOPE_DEG))
    glide = approach_distance(float(base_alt[-1]))
    legs = np.hypot(*np.diff(wps, axis=0).T)
    to_go = np.r_[np.cumsum(legs[::-1])[::-1], 0.0]  # ground distance from each waypoint to touchdown
    out, out_index, out_base = [wps[0]], [index[0]], [base_alt[0]]
    for j in range(len(wps) - 1):
        a, b = wps[j], wps[j + 1]
        g_a, g_b = to_go[j], to_go[j + 1]
        final = j == len(wps) - 2
        cuts: list[float] = []
        if g_a > glide > g_b:
            cuts.append((g_a - glide) / legs[j])  # where the glide starts
        if not final:
            lo, hi = g_b, min(g_a, glide)
            if hi > lo:  # split the descending part into legs of at most APPROACH_LEG_M
                n = int(math.ceil((hi - lo) / APPROACH_LEG_M - 1e-9))
                cuts += [(g_a - (hi - (hi - lo) * k / n)) / legs[j] for k in range(1, n)]
        for t in sorted(set(round(c, 12) for c in cuts if 1e-9 < c < 1 - 1e-9)):
            out.append(a + t * (b - a))
            out_index.append(-1)
            out_base.append(base_alt[j + 1])
        out.append(b)
        out_index.append(index[j + 1])
        out_base.append(base_alt[j + 1])
    pts = np.asarray(out)
    legs = np.hypot(*np.diff(pts, axis=0).T)
    to_go = np.r_[np.cumsum(legs[::-1])[::-1], 0.0]
    alt = np.minimum(np.asarray(out_base, float), to_go * slope)
    alt[-1] = 0.0
    descending = np.flatnonzero(alt < np.asarray(out_base) - 1e-9)
    land_start = int(max(descending[0] - 1, 0)) if len(descending) else len(pts) - 1
    return pts, np.asarray(out_index), alt, land_start


def _pieces(track: np.ndarray, vertex_alt: np.ndarray, landing: bool):
    """Pieces of at most PIECE_M along the track, each with the lowest altitude the plane may
    have on it: climbing from the start at PLANE_CLIMB_DEG at least, between waypoints at the
    lower of the two waypoint altitudes, on the final glide linearly down to touchdown."""
    climb_slope = math.tan(math.radians(PLANE_CLIMB_DEG))
    seg = np.diff(track, axis=0)
    lengths = np.hypot(*seg.T)
    s0 = np.r_[0.0, np.cumsum(lengths)[:-1]]
    n = np.maximum(1, np.ceil(lengths / PIECE_M).astype(int))
    seg_id = np.repeat(np.arange(len(seg)), n)
    k = np.arange(len(seg_id)) - np.repeat(np.cumsum(n) - n, n)
    t0, t1 = k / n[seg_id], (k + 1) / n[seg_id]
    a = track[seg_id] + seg[seg_id] * t0[:, None]
    b = track[seg_id] + seg[seg_id] * t1[:, None]
    s_lo = s0[seg_id] + lengths[seg_id] * t0
    climb = s_lo * climb_slope
    lo_alt = np.minimum(vertex_alt[seg_id], vertex_alt[seg_id + 1])
    if landing:
        final = seg_id == len(seg) - 1  # the glide from the last approach waypoint to touchdown
        lo_alt = np.where(final, vertex_alt[seg_id] * (1 - t1), lo_alt)
    # the climb-out (first segment) climbs from the ground: its waypoint altitudes do not apply
    lo_alt = np.where(seg_id == 0, np.inf, lo_alt)
    return a, b, np.minimum(climb, lo_alt)


@dataclass(frozen=True)
class Conflict:
    """A piece of the track lower over an obstacle than its top plus the vertical clearance."""

    obstacle: int  # index into world.overflown
    where: np.ndarray  # a point of the piece
    altitude: float  # the lowest the vehicle may be there, m above home
    needed: float  # the obstacle's top plus the vertical clearance


def conflicts(world, profile: Profile, clearance: float) -> list[Conflict]:
    """Where the track passes lower over an overflown obstacle (grown by the wingspan) than its
    top plus ``clearance``; the worst piece per obstacle, lowest first."""
    if not world.overflown or profile.pieces is None or len(profile.pieces[0]) == 0:
        return []
    a, b, alt = profile.pieces
    heights = np.array([ob.height for ob in world.overflown], float)
    need = heights + clearance
    # only pieces lower than the tallest overflown obstacle's need can conflict
    low = np.flatnonzero(alt < need.max())
    if not len(low):
        return []
    lines = shapely.linestrings(np.stack([a[low], b[low]], axis=1))
    p_idx, o_idx = world.overflown_tree.query(lines, predicate="intersects")
    bad = alt[low[p_idx]] < need[o_idx] - 1e-9
    found: dict[int, Conflict] = {}
    for p, o in zip(low[p_idx[bad]], o_idx[bad]):
        c = found.get(int(o))
        if c is None or alt[p] < c.altitude:
            found[int(o)] = Conflict(int(o), 0.5 * (a[p] + b[p]), float(alt[p]), float(need[o]))
    return sorted(found.values(), key=lambda c: c.altitude - c.needed)


__all__ = ["Profile", "vertical_profile", "Conflict", "conflicts"]
