"""The ``surveys:`` section of a scenario: areas to cover with lanes (a lawnmower pattern), each a
polygon (concave allowed) with either a lane spacing or a camera and its overlaps, and the
altitude, lane angle, turnaround, speed and take-off point it is flown with.

Everything that needs only the file is checked here (the polygon inside the area, the camera's
footprint, the overlaps); what needs the world model (a polygon with no free part left by the
obstacles, a start inside one) is checked by mavplan.planning.survey, with the same one-line
errors naming the field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import shapely
from shapely.geometry import Polygon

from mavplan.humanize import metres, number, point
from mavplan.scenario.camera import CAMERA_KEYS, Camera, lane_spacing, trigger_distance
from mavplan.scenario.fields import join, short, type_name
from mavplan.scenario.model import MAX_ALTITUDE_M, MAX_SPEED_MS, PolygonObstacle

if TYPE_CHECKING:  # pragma: no cover
    from mavplan.scenario.model import Vehicle
    from mavplan.scenario.parser import Parser

SURVEY_KEYS = {"name", "polygon", "spacing", "camera", "side_overlap", "front_overlap", "altitude", "angle",
               "turnaround_m", "speed", "trigger_m", "start"}
CAMERA_OPTIONAL = ("landscape",)
MAX_SURVEYS = 100
MIN_SPACING_M = 1.0  # closer lanes than this are a mistake in the file (a millimetre for a metre)
MIN_TRIGGER_M = 0.5
MAX_SPACING_M = 10_000.0
MAX_LANES = 20_000  # lanes across a polygon: beyond this no autopilot could hold the mission
MAX_OVERLAP_PCT = 95.0
MAX_TURNAROUND_M = 1_000.0
MAX_SENSOR_MM = 1_000.0
MAX_FOCAL_MM = 10_000.0
MAX_IMAGE_PX = 1_000_000.0
AREA_TOLERANCE_M = 1e-6


@dataclass(frozen=True)
class Survey:
    """One area to cover, its settings resolved against the vehicle (local metres)."""

    name: str
    source: str  # its field, for messages: "surveys[0]"
    polygon: np.ndarray = None  # type: ignore[assignment]  # (N, 2), no closing point
    altitude: float = 20.0  # m above home
    spacing: float = 10.0  # m between lanes
    trigger: float = 10.0  # m between photos along a lane (DO_SET_CAM_TRIGG_DIST param1)
    angle: float | None = None  # the lanes' direction, compass degrees in [0, 180); None: auto
    turnaround: float | None = None  # m flown straight beyond each lane end (None: the vehicle's default)
    speed: float | None = None  # m/s (None: the mission's or the vehicle's)
    start: tuple[float, float] | None = None  # take-off point (None: the first lane's entry)
    camera: Camera | None = None
    side_overlap: float | None = None  # %
    front_overlap: float | None = None  # %

    @property
    def polygon_shape(self) -> Polygon:
        return Polygon(self.polygon)

    @property
    def gsd_cm(self) -> float | None:
        """Ground sample distance at the survey's altitude, cm/px (None without a camera)."""
        return None if self.camera is None else self.camera.gsd_cm(self.altitude)

    @property
    def footprint_m(self) -> tuple[float, float] | None:
        return None if self.camera is None else self.camera.footprint_m(self.altitude)


def parse_surveys(p: "Parser", value: Any, area: Polygon, vehicle: "Vehicle") -> tuple[Survey, ...]:
    """The ``surveys:`` list, each checked whole."""
    if not isinstance(value, list) or not value:
        p.fail("surveys", f"expected a non-empty list of surveys, got {short(value)}")
    if len(value) > MAX_SURVEYS:
        p.fail("surveys", f"{len(value):,} surveys, more than the {MAX_SURVEYS} a scenario may have")
    out = [_survey(p, item, f"surveys[{i}]", area, vehicle) for i, item in enumerate(value)]
    names = [s.name for s in out]
    for i, name in enumerate(names):
        if name in names[:i]:
            p.fail(f"surveys[{i}].name", f"{name!r} is the name of surveys[{names.index(name)}] too: names must differ")
    return tuple(out)


def _survey(p: "Parser", item: Any, fld: str, area: Polygon, vehicle: "Vehicle") -> Survey:
    m = p.mapping(item, fld)
    p.keys(m, fld, SURVEY_KEYS, ("polygon",))
    name = m.get("name", fld.replace("[", "").replace("]", ""))
    if not isinstance(name, str) or not name.strip():
        p.fail(join(fld, "name"), f"expected a non-empty string, got {short(name)}")
    polygon = _polygon(p, m["polygon"], join(fld, "polygon"), area)
    altitude = vehicle.altitude
    if "altitude" in m:
        altitude = p.number(m["altitude"], join(fld, "altitude"), positive=True, hi=MAX_ALTITUDE_M - 1e-9,
                            why=" m above home (ArduPilot refuses items from 83 km up)")
    camera, spacing, trigger, overlaps = _lanes(p, m, fld, altitude)
    reach = float(np.hypot(*(polygon.max(axis=0) - polygon.min(axis=0))))
    if reach / spacing > MAX_LANES:
        p.fail(join(fld, "spacing" if camera is None else "camera"),
               f"lanes {metres(spacing)} apart across a polygon {metres(reach)} wide would be "
               f"{reach / spacing:,.0f} lanes, more than the {MAX_LANES:,} a survey may have: space them wider, "
               "or split the polygon")
    angle = _angle(p, m.get("angle", "auto"), join(fld, "angle"))
    turnaround = p.number(m["turnaround_m"], join(fld, "turnaround_m"), lo=0.0, hi=MAX_TURNAROUND_M, why=" m") \
        if "turnaround_m" in m else None
    speed = p.number(m["speed"], join(fld, "speed"), positive=True, hi=MAX_SPEED_MS, why=" m/s") \
        if "speed" in m else None
    start = p.point(m["start"], join(fld, "start")) if "start" in m else None
    return Survey(name=name, source=fld, polygon=polygon, altitude=altitude, spacing=spacing, trigger=trigger,
                  angle=angle, turnaround=turnaround, speed=speed, start=start, camera=camera,
                  side_overlap=overlaps[0], front_overlap=overlaps[1])


def _polygon(p: "Parser", value: Any, fld: str, area: Polygon) -> np.ndarray:
    """The survey polygon (points, or ``{geojson: FILE}`` holding one Polygon), inside the area."""
    if isinstance(value, dict):
        p.keys(value, fld, {"geojson"}, ("geojson",))
        found = p.geojson(value["geojson"], join(fld, "geojson"))
        if len(found) != 1 or not isinstance(found[0], PolygonObstacle):
            p.fail(join(fld, "geojson"), f"expected a file with one Polygon (the survey's outline), got "
                                         f"{len(found)} shapes{'' if len(found) != 1 else ' (a Point)'}")
        ring = found[0].points
    elif isinstance(value, list):
        ring = p.ring(value, fld)
    else:
        p.fail(fld, f"expected a list of points or {{geojson: FILE}}, got {type_name(value)}")
    poly = Polygon(ring)
    if not area.intersects(poly):
        p.fail(fld, "the survey polygon lies wholly outside the area")
    outside = shapely.difference(poly, area.buffer(AREA_TOLERANCE_M))
    if not outside.is_empty and outside.area > 0:
        coords = shapely.get_coordinates(outside)
        far = shapely.distance(area, shapely.points(coords))
        k = int(np.argmax(far))
        p.fail(fld, f"the survey polygon reaches {metres(float(far[k]))} outside the area (at {point(coords[k])}): "
                    "keep it inside the area")
    return ring


def _lanes(p: "Parser", m: dict, fld: str, altitude: float):
    """(camera, spacing, trigger distance, (side, front overlap)): from ``spacing`` (and
    ``trigger_m``, default the spacing), or from ``camera`` and its overlaps (QGC's CameraCalc)."""
    has_spacing, has_camera = "spacing" in m, "camera" in m
    if has_spacing == has_camera:
        p.fail(fld, "give either spacing (m between lanes) or camera with side_overlap and front_overlap"
               if not has_spacing else "give spacing or camera, not both (the camera's side_overlap sets the spacing)")
    if not has_camera:
        for key in ("side_overlap", "front_overlap"):
            if key in m:
                p.fail(join(fld, key), "an overlap needs a camera: give camera, or leave it out and set spacing")
        spacing = p.number(m["spacing"], join(fld, "spacing"), lo=MIN_SPACING_M, hi=MAX_SPACING_M, why=" m")
        trigger = p.number(m["trigger_m"], join(fld, "trigger_m"), lo=MIN_TRIGGER_M, hi=MAX_SPACING_M, why=" m") \
            if "trigger_m" in m else spacing
        return None, spacing, trigger, (None, None)
    if "trigger_m" in m:
        p.fail(join(fld, "trigger_m"), "the camera's front_overlap sets the trigger distance: leave trigger_m out")
    camera = _camera(p, m["camera"], join(fld, "camera"))
    overlaps = []
    for key in ("side_overlap", "front_overlap"):
        if key not in m:
            p.fail(join(fld, key), "missing required key (a camera needs side_overlap and front_overlap, in %)")
        overlaps.append(p.number(m[key], join(fld, key), lo=0.0, hi=MAX_OVERLAP_PCT, why=" %"))
    side, front = camera.footprint_m(altitude)
    spacing, trigger = lane_spacing(side, overlaps[0]), trigger_distance(front, overlaps[1])
    gsd = f"{number(camera.gsd_cm(altitude), digits=3)} cm/px at {metres(altitude)}"
    if spacing < MIN_SPACING_M:
        p.fail(join(fld, "camera"), f"the camera sees {metres(side)} across the lanes ({gsd}), so lanes with "
                                    f"{number(overlaps[0])} % side overlap are {metres(spacing)} apart, less than "
                                    f"{metres(MIN_SPACING_M)}: fly higher, or use less side_overlap")
    if trigger < MIN_TRIGGER_M:
        p.fail(join(fld, "camera"), f"the camera sees {metres(front)} along the lanes ({gsd}), so photos with "
                                    f"{number(overlaps[1])} % front overlap are {metres(trigger)} apart, less than "
                                    f"{metres(MIN_TRIGGER_M)}: fly higher, or use less front_overlap")
    return camera, spacing, trigger, (overlaps[0], overlaps[1])


def _camera(p: "Parser", value: Any, fld: str) -> Camera:
    c = p.mapping(value, fld)
    p.keys(c, fld, set(CAMERA_KEYS) | set(CAMERA_OPTIONAL), CAMERA_KEYS)
    bounds = {"sensor_width_mm": MAX_SENSOR_MM, "sensor_height_mm": MAX_SENSOR_MM, "focal_mm": MAX_FOCAL_MM,
              "image_width_px": MAX_IMAGE_PX, "image_height_px": MAX_IMAGE_PX}
    values = {k: p.number(c[k], join(fld, k), positive=True, hi=hi) for k, hi in bounds.items()}
    landscape = c.get("landscape", True)
    if not isinstance(landscape, bool):
        p.fail(join(fld, "landscape"), f"expected true or false, got {short(landscape)}")
    return Camera(**values, landscape=landscape)


def _angle(p: "Parser", value: Any, fld: str) -> float | None:
    """The lanes' direction as a compass heading in [0, 180) (a lane is flown both ways), or None
    for ``auto``."""
    if isinstance(value, str):
        if value != "auto":
            p.fail(fld, f"expected auto or a heading in degrees, got {short(value)}")
        return None
    heading = p.number(value, fld, lo=-360.0, hi=360.0, why=" degrees")
    return math.fmod(heading % 360.0, 180.0)


__all__ = ["Survey", "parse_surveys", "SURVEY_KEYS", "MIN_SPACING_M", "MIN_TRIGGER_M", "MAX_OVERLAP_PCT"]
