"""Coverage: the part of the survey's target within half a lane spacing of a camera-on leg (the
legs buffered together in one union), its fraction, and where the rest is.

The same measure serves the plan (its lanes) and a flight (the flown track while the camera was
on, mavplan.fly.survey_report).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

UNCOVERED_MIN_M2 = 1.0  # smaller gaps are not listed (they are counted)
UNCOVERED_LISTED = 20


@dataclass(frozen=True)
class Coverage:
    fraction: float  # of the target's area
    covered: object  # the covered part of the target (shapely)
    uncovered: object  # the target less the covered part
    target_m2: float

    @property
    def uncovered_m2(self) -> float:
        return float(self.uncovered.area)

    def gaps(self, limit: int = UNCOVERED_LISTED) -> list[dict]:
        """The largest uncovered pieces: where (a point inside each) and how large."""
        parts = [p for p in shapely.get_parts(self.uncovered) if p.area >= UNCOVERED_MIN_M2]
        parts.sort(key=lambda p: -p.area)
        out = []
        for p in parts[:limit]:
            at = p.representative_point()
            out.append({"x": round(float(at.x), 2), "y": round(float(at.y), 2), "area_m2": round(float(p.area), 2)})
        return out


def swaths(segments: np.ndarray, half_width: float):
    """The ground within ``half_width`` of any of the (K, 2, 2) segments (or polylines: a list
    of (n, 2) arrays)."""
    if isinstance(segments, np.ndarray) and segments.ndim == 3:
        lines = shapely.linestrings(segments) if len(segments) else np.empty(0, dtype=object)
    else:
        lines = np.asarray([shapely.linestrings(np.asarray(s, float)) if len(s) > 1 else shapely.points(s[0])
                            for s in segments if len(s)], dtype=object)
    if not len(lines):
        return shapely.Polygon()
    return shapely.union_all(shapely.buffer(lines, half_width, quad_segs=8))


def coverage(target, segments, half_width: float) -> Coverage:
    """How much of ``target`` lies within ``half_width`` of the camera-on ``segments``."""
    seen = swaths(segments, half_width)
    covered = shapely.intersection(target, seen)
    uncovered = shapely.difference(target, seen)
    area = float(target.area)
    return Coverage(float(covered.area) / area if area > 0 else 0.0, covered, uncovered, area)


__all__ = ["Coverage", "coverage", "swaths"]
