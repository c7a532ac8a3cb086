"""A survey camera and what it sees from an altitude, as QGroundControl's CameraCalc.cc works it
out (``_recalcTriggerDistance``), so that a survey planned here and one planned in QGC with the
same camera fly the same lanes and take the same photos:

- ground sample distance (cm/px) = altitude x sensor width x 100 / (image width x focal length);
- footprint (m): the image's width (landscape) or height (portrait) in pixels times the ground
  sample distance / 100 across the lanes, the other side along them;
- lane spacing = side footprint x (100 - side overlap) / 100;
- trigger distance = front footprint x (100 - front overlap) / 100.

QGC uses the sensor width alone (square pixels), as this does.
"""

from __future__ import annotations

from dataclasses import dataclass

CAMERA_KEYS = ("sensor_width_mm", "sensor_height_mm", "focal_mm", "image_width_px", "image_height_px")


@dataclass(frozen=True)
class Camera:
    sensor_width_mm: float
    sensor_height_mm: float
    focal_mm: float
    image_width_px: float
    image_height_px: float
    landscape: bool = True  # the image's long side across the lanes (QGC's default)

    def gsd_cm(self, altitude: float) -> float:
        """Ground sample distance at ``altitude`` m above the ground, cm per pixel."""
        return altitude * self.sensor_width_mm * 100.0 / (self.image_width_px * self.focal_mm)

    def footprint_m(self, altitude: float) -> tuple[float, float]:
        """The ground one image covers at ``altitude``: (across the lanes, along them), m."""
        gsd = self.gsd_cm(altitude)
        width, height = self.image_width_px * gsd / 100.0, self.image_height_px * gsd / 100.0
        return (width, height) if self.landscape else (height, width)


def lane_spacing(side_footprint_m: float, side_overlap_pct: float) -> float:
    """Metres between lanes whose images overlap sideways by ``side_overlap_pct``."""
    return side_footprint_m * (100.0 - side_overlap_pct) / 100.0


def trigger_distance(front_footprint_m: float, front_overlap_pct: float) -> float:
    """Metres between photos along a lane that overlap by ``front_overlap_pct``."""
    return front_footprint_m * (100.0 - front_overlap_pct) / 100.0


__all__ = ["Camera", "CAMERA_KEYS", "lane_spacing", "trigger_distance"]
