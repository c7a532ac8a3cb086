"""What a calibration flight flew, from its dataflash log (benchmarks/calibrate_plane.py): the
track in the mission's local metres, and the measures of each thing flown on it - a waypoint
flown through, an arc, a loiter, the take-off and the landing."""

from __future__ import annotations

import math
import re

import numpy as np
import shapely

from plane_sitl import circle_fit

TAKEOFF_ALT = 30.0  # the take-off altitude the calibration flights climb to


def rotate(body: np.ndarray, heading_deg: float) -> np.ndarray:
    """Body metres (x right, y forward) -> east/north for a plane heading ``heading_deg``."""
    h = math.radians(heading_deg)
    fwd, right = np.array([math.sin(h), math.cos(h)]), np.array([math.cos(h), -math.sin(h)])
    body = np.atleast_2d(np.asarray(body, float))
    return body[:, :1] * right + body[:, 1:] * fwd


def item_starts(texts: list[tuple[float, str]], t0: float, t1: float) -> dict[int, float]:
    """When each mission item started ("Mission: N ..." in the log's MSG), within one flight."""
    out = {}
    for ts, text in texts:
        m = re.match(r"Mission: (\d+)", text)
        if m and t0 <= ts <= t1:
            out.setdefault(int(m.group(1)), ts)
    return out


# ---------------------------------------------------------------- what was flown
class Flown:
    """One flight's dataflash track (POS) in the mission's local metres."""

    def __init__(self, log, frame, t0: float, t1: float):
        k = (log.t >= t0) & (log.t <= t1)
        self.t, self.alt = log.t[k], log.alt[k]
        self.xy = np.asarray(frame.to_local(log.lat[k], log.lon[k]), float).reshape(-1, 2)
        self.starts = item_starts(log.texts, t0, t1)
        rk = (log.roll[0] >= t0) & (log.roll[0] <= t1)
        self.roll_t, self.roll = log.roll[0][rk], log.roll[1][rk]
        ak = (log.aspd[0] >= t0) & (log.aspd[0] <= t1)
        self.aspd_t, self.aspd = log.aspd[0][ak], log.aspd[1][ak]

    def window(self, t0: float, t1: float) -> np.ndarray:
        return (self.t >= t0) & (self.t <= t1)

    def max_roll(self, t0: float, t1: float) -> float:
        k = (self.roll_t >= t0) & (self.roll_t <= t1)
        return float(np.max(np.abs(self.roll[k]))) if k.any() else math.nan

    def speeds(self, t0: float, t1: float) -> tuple[float, float]:
        """Median airspeed and ground speed between t0 and t1."""
        k = (self.aspd_t >= t0) & (self.aspd_t <= t1)
        w = self.window(t0, t1)
        gs = np.hypot(*np.diff(self.xy[w], axis=0).T) / np.maximum(np.diff(self.t[w]), 1e-3)
        return float(np.median(self.aspd[k])) if k.any() else math.nan, float(np.median(gs)) if len(gs) else math.nan


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def turn_radius_flown(xy: np.ndarray) -> tuple[float, float]:
    """The radius of a turn: a circle fitted to the samples where the heading changes at least
    60 % as fast as its fastest (per metre flown), and the tightest radius over 1 s (25
    samples of POS)."""
    d = np.diff(xy, axis=0)
    keep = np.hypot(*d.T) > 0.05
    d, p = d[keep], xy[1:][keep]
    h = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    s = np.cumsum(np.hypot(*d.T))
    k = 12
    if len(h) < 2 * k + 3:
        return math.nan, math.nan
    rate = np.abs((h[2 * k:] - h[:-2 * k]) / np.maximum(s[2 * k:] - s[:-2 * k], 1e-6))
    fast = np.flatnonzero(rate >= 0.6 * rate.max()) + k
    fit = circle_fit(p[fast])[1] if len(fast) >= 5 else math.nan
    return fit, float(1.0 / rate.max())


def corner(f: Flown, a, c, b, seq_c: int, seq_b: int) -> dict:
    """Waypoint ``c`` (item ``seq_c``) flown through on the way from ``a`` to ``b`` (item
    ``seq_b``): radius, how early the turn starts, overshoot of the next leg. The track from
    when the plane heads for c to when it has reached b."""
    a, c, b = (np.asarray(p, float) for p in (a, c, b))
    t0, t1 = f.starts.get(seq_c), f.starts.get(seq_b + 1)
    if t0 is None or t1 is None:
        return {}
    w = f.window(t0, t1) & (np.hypot(*(f.xy - c).T) < 250)
    xy = f.xy[w]
    u, v = _unit(c - a), _unit(b - c)
    turn = math.degrees(math.acos(float(np.clip(u @ v, -1, 1))))
    rel = xy - c
    fit, tightest = turn_radius_flown(xy)
    out = {"turn_deg": round(turn), "radius_m": fit, "tightest_m": tightest,
           "max_roll_deg": f.max_roll(f.t[w][0], f.t[w][-1])}
    # where the heading leaves the incoming leg's by 5 degrees, going back from the sample
    # nearest the corner: that far before the corner the turn starts
    d = np.diff(xy, axis=0)
    ang = np.degrees(np.abs(np.arctan2(_cross(u, d), d @ u)))
    near = int(np.argmin(np.hypot(*rel.T)))
    on_leg = np.flatnonzero(ang[:near] <= 5)
    out["turns_before_m"] = float((c - xy[on_leg[-1]]) @ u) if len(on_leg) else math.nan
    if turn < 150:
        side = -np.sign(_cross(v, a - c))
        out["overshoot_m"] = float(max(0.0, np.max(_cross(v, rel) * side)))
        out["corner_to_track_m"] = float(np.min(np.hypot(*rel.T)))
    else:  # a U-turn: how far past the corner, and how wide the loop
        lateral = _cross(u, rel)
        out["past_corner_m"] = float(np.max(rel @ u))
        out["loop_width_m"] = float(lateral.max() - lateral.min())
        out["crosses_back_m"] = float(min(abs(lateral.max()), abs(lateral.min())))
    return out


def arc_error(f: Flown, planned: np.ndarray, arc: np.ndarray, centre: np.ndarray, radius: float, back: float,
              ahead: float, t_min: float) -> dict:
    """The track round one planned arc (``arc``, centre, radius), from ``back`` metres before it
    to ``ahead`` metres after it (from ``t_min`` on), against the whole planned path ``planned``: the largest
    distance from it while rolling into the turn (before the arc and on its first 45
    degrees), on the rest of the arc (outside it and inside it), and after it."""
    d_in, d_out = _unit(arc[1] - arc[0]), _unit(arc[-1] - arc[-2])
    along_in = (f.xy - arc[0]) @ d_in
    along_out = (f.xy - arc[-1]) @ d_out
    near = np.hypot(*(f.xy - centre).T) < radius + back + ahead + 50
    started = np.flatnonzero(near & (along_in > -back) & (np.abs(_cross(d_in, f.xy - arc[0])) < back + 50)
                             & (f.t >= t_min))
    if not len(started):
        return {}
    k0 = started[0]
    ends = np.flatnonzero((np.arange(len(f.xy)) > k0) & (along_out > ahead))
    k1 = ends[0] if len(ends) else len(f.xy) - 1
    xy = f.xy[k0:k1 + 1]
    d = shapely.distance(shapely.LineString(planned), shapely.points(xy))
    rel = xy - centre
    r = np.hypot(*rel.T)
    after = along_out[k0:k1 + 1] > 0
    before = along_in[k0:k1 + 1] < 0
    a0 = math.atan2(*(arc[0] - centre)[::-1])
    swept = np.abs((np.arctan2(rel[:, 1], rel[:, 0]) - a0 + math.pi) % (2 * math.pi) - math.pi)
    on_arc = ~after & ~before
    entry = (on_arc & (swept <= math.radians(45))) | before
    rest = on_arc & ~entry

    def worst(k) -> float:
        return float(d[k].max()) if k.any() else 0.0

    return {"outside_m": worst(r > radius), "inside_m": worst(on_arc & (r <= radius)),
            "entry_out_m": worst(entry), "arc_out_m": worst(rest & (r > radius)), "exit_out_m": worst(after),
            "radius_flown_m": float(np.median(r[rest])) if rest.any() else math.nan,
            "max_roll_deg": f.max_roll(float(f.t[k0]), float(f.t[k1]))}


def loiter_flown(f: Flown, centre: np.ndarray, radius: float, t0: float, t1: float) -> dict:
    """Distance from the centre: over the whole loiter (capture included) and after the first turn."""
    w = f.window(t0, t1)
    xy, t = f.xy[w], f.t[w]
    r = np.hypot(*(xy - centre).T)
    ang = np.unwrap(np.arctan2(*(xy - centre).T[::-1]))
    inside = np.flatnonzero(r <= 1.2 * max(radius, 1.0))
    first = inside[0] if len(inside) else 0
    settled = np.flatnonzero(np.abs(ang - ang[first]) >= 2 * math.pi)
    s = settled[0] if len(settled) else first
    return {"planned_m": radius, "capture_max_m": float(r[first:].max()), "min_m": float(r[s:].min()),
            "mean_m": float(r[s:].mean()), "max_m": float(r[s:].max()), "turns": float(abs(ang[-1] - ang[first]) / 2 / math.pi),
            "max_roll_deg": f.max_roll(float(t[s]), float(t[-1]))}


def takeoff_flown(f: Flown, heading_deg: float) -> dict:
    fwd = rotate([[0.0, 1.0]], heading_deg)[0]
    rel = f.xy - f.xy[0]
    up = np.flatnonzero(f.alt >= TAKEOFF_ALT - 0.5)
    k = up[0] if len(up) else len(rel) - 1
    air = np.flatnonzero(f.alt >= 1.0)
    return {"ground_roll_m": float(rel[air[0]] @ fwd) if len(air) else math.nan,
            "to_takeoff_alt_m": float(rel[k] @ fwd), "lateral_m": float(np.max(np.abs(_cross(fwd, rel[:k + 1]))))}


def landing_flown(f: Flown, touch: np.ndarray, d: np.ndarray, t_land: float | None) -> dict:
    """Touchdown (first sample below 0.3 m after the landing began) and where it stopped,
    along and across the approach, from the NAV_LAND point."""
    if t_land is None:
        return {}
    after = np.flatnonzero((f.t >= t_land) & (f.alt < 0.3))
    if not len(after):
        return {}
    k = after[0]
    step = np.hypot(*np.diff(f.xy[k:], axis=0).T)
    moving = np.flatnonzero(step > 0.02)
    stop = k + (moving[-1] + 1 if len(moving) else 0)
    rel_t, rel_s = f.xy[k] - touch, f.xy[stop] - touch
    return {"touchdown_along_m": float(rel_t @ d), "touchdown_across_m": float(_cross(d, rel_t)),
            "stop_along_m": float(rel_s @ d), "rollout_m": float(np.sum(step)),
            "disarm_along_m": float((f.xy[-1] - touch) @ d)}
