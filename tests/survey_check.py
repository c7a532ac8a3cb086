"""An independent check of a survey mission, used by the survey tests and benchmarks/check_survey*.py.

Nothing here imports mavplan: the .plan is read as JSON, its positions are turned into local
metres with pyproj's own azimuthal equidistant projection at the scenario's origin, the
obstacles come from the scenario's YAML (local [x, y] points, circles and polygons), and the
coverage is counted on a grid of sample points (every ``step`` metres) rather than with polygon
unions: a point of the target is covered when a camera-on leg passes within half the spacing.

- camera-on legs: the camera is on from the waypoint before a DO_SET_CAM_TRIGG_DIST with a
  distance > 0 to the waypoint before the next one with distance 0;
- the target: the survey polygon less every obstacle grown by the wingspan (circles exactly,
  polygons by shapely's buffer with 64 segments a quarter circle);
- clearance: the distance of every leg of the mission (home, take-off, waypoints, and the RTL
  leg home) from every raw obstacle.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
import yaml
from pyproj import Proj

NAV_WAYPOINT, NAV_TAKEOFF, NAV_RTL, NAV_LAND = 16, 22, 20, 21
CAM_TRIGG_DIST = 206


@dataclass
class Field:
    origin: tuple[float, float]
    wingspan: float
    polygon: shapely.Polygon
    circles: np.ndarray  # (K, 3)
    polygons: list
    spacing: float

    @classmethod
    def read(cls, scenario: str | Path, survey: int = 0) -> "Field":
        doc = yaml.safe_load(Path(scenario).read_text())
        circles, polygons = [], []
        for ob in doc.get("obstacles", []) or []:
            if "circle" in ob:
                c = ob["circle"]
                circles.append((c["center"][0], c["center"][1], c["radius"]))
            else:
                polygons.append(shapely.Polygon(ob["polygon"]))
        s = doc["surveys"][survey]
        return cls((doc["origin"]["lat"], doc["origin"]["lon"]), float(doc["vehicle"]["wingspan"]),
                   shapely.Polygon(s["polygon"]), np.asarray(circles, float).reshape(-1, 3), polygons,
                   float(s["spacing"]) if "spacing" in s else camera_spacing(s, doc["vehicle"]["altitude"]))

    def target(self):
        grown = [shapely.Point(x, y).buffer(r + self.wingspan, quad_segs=64) for x, y, r in self.circles] + \
                [p.buffer(self.wingspan, quad_segs=64) for p in self.polygons]
        return self.polygon.difference(shapely.union_all(grown)) if grown else self.polygon

    def clearance(self, xy: np.ndarray) -> float:
        """The least distance of the polyline ``xy`` from any raw obstacle."""
        best = math.inf
        line = shapely.LineString(xy)
        for p in self.polygons:
            best = min(best, float(line.distance(p)))
        a, b = xy[:-1], xy[1:]
        for cx, cy, r in self.circles:
            c = np.array([cx, cy])
            ab = b - a
            t = np.clip(np.sum((c - a) * ab, axis=1) / np.maximum(np.sum(ab * ab, axis=1), 1e-300), 0.0, 1.0)
            best = min(best, float(np.min(np.hypot(*(a + t[:, None] * ab - c).T))) - r)
        return best


@dataclass
class PlanLegs:
    points: np.ndarray  # (N, 2) local metres: home, then every located item flown to, home again after RTL
    camera: np.ndarray  # (N - 1,) bool: the camera on along leg i
    items: int
    trigger_m: list[float]

    @property
    def camera_legs(self) -> np.ndarray:
        return np.stack([self.points[:-1][self.camera], self.points[1:][self.camera]], axis=1)

    @property
    def length_m(self) -> float:
        return float(np.sum(np.hypot(*np.diff(self.points, axis=0).T)))


def camera_spacing(survey: dict, vehicle_altitude: float) -> float:
    """The lane spacing a camera survey gives, as QGC's CameraCalc works it out: the footprint
    across the lanes (image width x GSD; height in portrait) less the side overlap."""
    cam, alt = survey["camera"], float(survey.get("altitude", vehicle_altitude))
    gsd_m = alt * cam["sensor_width_mm"] / (cam["image_width_px"] * cam["focal_mm"])
    side_px = cam["image_width_px"] if cam.get("landscape", True) else cam["image_height_px"]
    return side_px * gsd_m * (100.0 - float(survey["side_overlap"])) / 100.0


def read_plan(path: str | Path, origin: tuple[float, float]) -> PlanLegs:
    doc = json.loads(Path(path).read_text())
    proj = Proj(proj="aeqd", lat_0=origin[0], lon_0=origin[1], ellps="WGS84")

    def local(lat, lon):
        x, y = proj(lon, lat)
        return np.array([x, y], float)

    m = doc["mission"]
    home = local(*m["plannedHomePosition"][:2])
    points, camera, on, triggers = [home], [], False, []
    for it in m["items"]:
        cmd, p = it["command"], it["params"]
        if cmd == CAM_TRIGG_DIST:
            on = (p[0] or 0) > 0
            if on:
                triggers.append(float(p[0]))
        elif cmd in (NAV_WAYPOINT, NAV_TAKEOFF, NAV_LAND):
            points.append(local(p[4], p[5]))
            camera.append(on)
        elif cmd == NAV_RTL:
            points.append(home)
            camera.append(on)
    return PlanLegs(np.asarray(points), np.asarray(camera, bool), len(m["items"]), triggers)


def raster_coverage(target, legs: np.ndarray, half_width: float, step: float = 0.5) -> tuple[float, int]:
    """(fraction of ``target``'s sample points within ``half_width`` of a leg, sample count)."""
    x0, y0, x1, y1 = target.bounds
    xs, ys = np.meshgrid(np.arange(x0 + step / 2, x1, step), np.arange(y0 + step / 2, y1, step))
    pts = np.c_[xs.ravel(), ys.ravel()]
    pts = pts[shapely.contains_xy(target, pts[:, 0], pts[:, 1])]
    near = np.zeros(len(pts), bool)
    a, b = legs[:, 0], legs[:, 1]
    ab = b - a
    den = np.maximum(np.sum(ab * ab, axis=1), 1e-300)
    chunk = max(500, 4_000_000 // max(len(legs), 1))
    for k in range(0, len(pts), chunk):
        c = pts[k:k + chunk]
        t = np.clip(((c[:, None, :] - a[None]) * ab[None]).sum(axis=2) / den[None], 0.0, 1.0)
        d = np.hypot(*(a[None] + t[..., None] * ab[None] - c[:, None, :]).transpose(2, 0, 1))
        near[k:k + chunk] = d.min(axis=1) <= half_width
    return float(near.mean()) if len(pts) else 0.0, len(pts)


def read_dataflash(log: str | Path, t0: float = -math.inf, t1: float = math.inf):
    """An ArduPilot dataflash log read with pymavlink's DFReader: POS (t, lat, lon) while
    airborne, and the MISE records of DO_SET_CAM_TRIGG_DIST (t, distance), within [t0, t1]."""
    from pymavlink import DFReader

    reader = DFReader.DFReader_binary(str(log), zero_time_base=False)
    pos, cam = [], []
    while True:
        m = reader.recv_match(type=["POS", "MISE"])
        if m is None:
            break
        t = m.TimeUS / 1e6
        if not t0 <= t <= t1:
            continue
        if m.get_type() == "POS" and m.RelHomeAlt >= 0.5:
            pos.append((t, m.Lat, m.Lng))
        elif m.get_type() == "MISE" and int(m.CId) == CAM_TRIGG_DIST:
            cam.append((t, float(m.Prm1)))
    return np.asarray(pos, float).reshape(-1, 3), cam


def camera_track(xy: np.ndarray, times: np.ndarray, cam: list[tuple[float, float]]) -> tuple[np.ndarray, int]:
    """The track's legs (K, 2, 2) while the camera was on (from each camera item with a distance
    to the next with none), and how many such stretches there were."""
    ons = [(a, b) for (a, da), (b, db) in zip(cam[::2], cam[1::2]) if da > 0 and db <= 0]
    parts = [xy[(times >= a) & (times <= b)] for a, b in ons]
    legs = [np.stack([p[:-1], p[1:]], axis=1) for p in parts if len(p) > 1]
    return (np.concatenate(legs) if legs else np.zeros((0, 2, 2))), len(ons)


def local_xy(origin: tuple[float, float], lat, lon) -> np.ndarray:
    proj = Proj(proj="aeqd", lat_0=origin[0], lon_0=origin[1], ellps="WGS84")
    return np.c_[proj(np.asarray(lon, float), np.asarray(lat, float))]


def print_bars(doc: dict, out: str | None) -> int:
    """Each bar's PASS or FAIL, the figures as JSON to ``out`` ('-': stdout); the exit status."""
    for bar, ok in doc["bars"].items():
        print(f"  {'PASS' if ok else 'FAIL'}: {bar}")
    if out:
        text = json.dumps(doc, indent=1)
        (print(text) if out == "-" else Path(out).write_text(text + "\n"))
    return 0 if all(doc["bars"].values()) else 1


__all__ = ["Field", "PlanLegs", "read_plan", "raster_coverage", "read_dataflash", "camera_track", "local_xy",
           "print_bars"]
