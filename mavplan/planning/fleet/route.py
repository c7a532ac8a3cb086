"""A fleet member's route in three dimensions, as its mission flies it: the take-off climb at
home, the waypoints at cruise altitude (stopping where the mission stops), and the end (a
landing at the last waypoint, a return home at RTL speed and a landing there, or a hover).

Positions along it are measured by ``s``, the 3D arc length from the ground at home, so that
the climb and the descent have a length too: a vehicle that stands at home, climbs or hovers
there is at small ``s``. Before the fleet starts a vehicle stands at ``s`` = 0; after its end
it stays at the route's last point.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mavplan.planning.fleet.kinematics import Kinematics

LAND, RTL, HOVER = "land", "rtl", "hover"


@dataclass(frozen=True)
class Waypoint:
    """A point the mission flies to: local metres, m above home, the speed it is flown to at,
    whether the vehicle comes to rest there and how long it holds."""

    xy: tuple[float, float]
    z: float
    speed: float
    stop: bool = True
    hold: float = 0.0


@dataclass
class Route:
    """Vertices (x, y, z) with their cumulative 3D length ``s``, which ones the vehicle rests at
    and for how long, and the speed and kind (vertical or not) of each segment after a vertex."""

    name: str
    points: np.ndarray  # (N, 3)
    rest: np.ndarray  # (N,) bool
    dwell: np.ndarray  # (N,) seconds at rest there
    speed: np.ndarray  # (N - 1,) m/s on the segment after each vertex
    vertical: np.ndarray  # (N - 1,) bool
    kin: Kinematics = field(default_factory=Kinematics)
    end: str = LAND
    # the index of each mission waypoint's vertex (the first is the point above home after the climb)
    waypoint_vertex: np.ndarray = field(default_factory=lambda: np.zeros(0, int))

    def __post_init__(self) -> None:
        d = np.linalg.norm(np.diff(self.points, axis=0), axis=1) if len(self.points) > 1 else np.zeros(0)
        self.s = np.concatenate([[0.0], np.cumsum(d)])

    @property
    def length(self) -> float:
        return float(self.s[-1])

    @property
    def home(self) -> np.ndarray:
        return self.points[0, :2]

    def at(self, s: np.ndarray) -> np.ndarray:
        """Positions (x, y, z) at arc lengths ``s`` (clipped to the route)."""
        s = np.clip(np.asarray(s, float), 0.0, self.length)
        return np.stack([np.interp(s, self.s, self.points[:, k]) for k in range(3)], axis=-1)

    def sample(self, step: float) -> tuple[np.ndarray, np.ndarray]:
        """Arc lengths every ``step`` metres or less (every vertex included) and their positions."""
        parts = [np.array([0.0])]
        for a, b in zip(self.s[:-1], self.s[1:]):
            n = max(int(np.ceil((b - a) / step)), 1)
            parts.append(np.linspace(a, b, n + 1)[1:])
        s = np.concatenate(parts)
        return s, self.at(s)

    def horizontal_speed(self, s: float) -> float:
        """The speed flown on the horizontal segment at ``s`` (the cruise speed elsewhere)."""
        k = int(np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, len(self.speed) - 1))
        flat = np.flatnonzero(~self.vertical)
        if not self.vertical[k] or not len(flat):
            return float(self.speed[k])
        return float(self.speed[flat[np.argmin(np.abs(flat - k))]])

    def stop_positions(self) -> np.ndarray:
        """Arc lengths where the vehicle comes to rest on its horizontal path."""
        return self.s[self.rest]


class _Vertices:
    """Route vertices as they are added: each with whether the vehicle rests there, how long,
    and the speed and kind of the segment that leads to it."""

    def __init__(self, home: tuple[float, float], kin: Kinematics):
        self.pts = [(float(home[0]), float(home[1]), 0.0)]
        self.rest, self.dwell = [True], [kin.takeoff_overhead]
        self.speed: list[float] = []
        self.vertical: list[bool] = []
        self.kin = kin

    def add(self, x: float, y: float, z: float, speed: float, rest: bool, dwell: float) -> None:
        last = self.pts[-1]
        self.vertical.append(bool(np.hypot(x - last[0], y - last[1]) < 1e-6))
        self.pts.append((float(x), float(y), float(z)))
        self.speed.append(float(speed))
        self.rest.append(rest)
        self.dwell.append(dwell)

    def descend(self, x: float, y: float) -> None:
        """Land at (x, y): fast down to LAND_ALT_LOW, then slowly, then disarmed."""
        kin = self.kin
        if self.pts[-1][2] > kin.land_alt_low + 1e-6:
            self.add(x, y, kin.land_alt_low, kin.descent_high, False, 0.0)
        self.add(x, y, 0.0, kin.descent_low, True, kin.land_overhead)


def build_route(name: str, home: tuple[float, float], altitude: float, waypoints: list[Waypoint], end: str,
                kin: Kinematics) -> Route:
    """The route of a mission: climb at ``home`` to ``altitude``, the waypoints, then ``end``
    (LAND at the last waypoint, RTL home, or HOVER at the last waypoint)."""
    v = _Vertices(home, kin)
    v.add(home[0], home[1], altitude, kin.climb, True, kin.takeoff_settle)
    wp_vertex = []
    for w in waypoints:
        here = np.array([w.xy[0], w.xy[1], w.z])
        if np.linalg.norm(here - np.asarray(v.pts[-1])) < 1e-6:  # on the last vertex: its stop and hold
            v.rest[-1] = v.rest[-1] or w.stop
            v.dwell[-1] += w.hold + (kin.stop_dwell if w.stop else 0.0)
        else:
            climbing = np.hypot(*(here[:2] - np.asarray(v.pts[-1][:2]))) < 1e-6
            v.add(*here, kin.climb if climbing else w.speed, w.stop, w.hold + (kin.stop_dwell if w.stop else 0.0))
        wp_vertex.append(len(v.pts) - 1)
    last = np.asarray(v.pts[-1])
    v.rest[-1] = True
    if end == LAND:
        v.descend(last[0], last[1])
    elif end == RTL:
        up = kin.rtl_altitude(float(last[2]), float(np.hypot(*(last[:2] - np.asarray(home)))))
        if up > last[2] + 1e-6:
            v.add(last[0], last[1], up, kin.climb, True, 0.0)
        if np.hypot(*(last[:2] - np.asarray(home))) > 1e-6:
            v.add(home[0], home[1], up, kin.rtl_speed, True, kin.rtl_loiter)
        else:
            v.dwell[-1] += kin.rtl_loiter  # it loiters over home all the same
        v.descend(home[0], home[1])
    return Route(name, np.asarray(v.pts, float), np.asarray(v.rest, bool), np.asarray(v.dwell, float),
                 np.asarray(v.speed, float), np.asarray(v.vertical, bool), kin, end, np.asarray(wp_vertex, int))


def with_holds(route: Route, holds: dict[float, float]) -> Route:
    """The route with extra holds: ``holds`` maps an arc length on it to seconds held there; a
    hold between vertices adds a vertex (a stop on the straight segment)."""
    if not holds:
        return route
    pts, rest, dwell = [tuple(p) for p in route.points], list(route.rest), list(route.dwell)
    speed, vertical, s = list(route.speed), list(route.vertical), list(route.s)
    wp_vertex = list(route.waypoint_vertex)
    for at, seconds in sorted(holds.items()):
        k = int(np.searchsorted(np.asarray(s), at - 1e-6))
        if k < len(s) and abs(s[k] - at) <= 1e-6:
            dwell[k] += seconds + (0.0 if rest[k] else route.kin.stop_dwell)
            rest[k] = True
            continue
        k -= 1  # the segment (k, k + 1) holds ``at``
        f = (at - s[k]) / (s[k + 1] - s[k])
        p = tuple(np.asarray(pts[k]) + f * (np.asarray(pts[k + 1]) - np.asarray(pts[k])))
        pts.insert(k + 1, p)
        rest.insert(k + 1, True)
        dwell.insert(k + 1, seconds + route.kin.stop_dwell)
        speed.insert(k + 1, speed[k])
        vertical.insert(k + 1, vertical[k])
        s.insert(k + 1, at)
        wp_vertex = [w + 1 if w > k else w for w in wp_vertex]
    return Route(route.name, np.asarray(pts, float), np.asarray(rest, bool), np.asarray(dwell, float),
                 np.asarray(speed, float), np.asarray(vertical, bool), route.kin, route.end, np.asarray(wp_vertex, int))


__all__ = ["Route", "Waypoint", "build_route", "with_holds", "LAND", "RTL", "HOVER"]
