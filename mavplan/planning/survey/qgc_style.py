"""A survey laid out as QGroundControl's Survey lays it (src/MissionManager/SurveyComplexItem.cc),
for comparison: parallel transects at the grid angle across the polygon, each from the first to
the last place its line crosses the polygon's edge (``_intersectLinesWithPolygon`` keeps the two
intersections farthest apart, so a transect spans any concavity), flown back and forth with
straight turns, obstacles ignored (QGC has no holes or exclusion zones in a survey).

The measures are mavplan's: coverage of the same target (the polygon less the obstacles grown
by the wingspan) by the camera-on transects widened by half the spacing, the length, and the
stretches of the path that come within the wingspan of an obstacle.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely

from mavplan.planning.survey.coverage import coverage
from mavplan.planning.survey.lanes import LaneFrame, line_offsets


@dataclass
class QgcStyle:
    path: np.ndarray  # (N, 2): the transects and the turns between them, in flying order
    transects: np.ndarray  # (K, 2, 2), camera on
    coverage: float
    uncovered_m2: float
    length_m: float
    through: list[np.ndarray] = field(default_factory=list)  # pieces of the path inside an obstacle's wingspan
    through_m: float = 0.0
    transects_through: int = 0  # transects that cross an obstacle's wingspan


def qgc_style(polygon, target, blocked, heading: float, spacing: float) -> QgcStyle:
    """The QGC-style layout of ``polygon`` at ``heading`` and ``spacing``; ``target`` is what
    coverage is measured against, ``blocked`` the obstacles grown by the wingspan."""
    frame = LaneFrame(heading)
    offsets = line_offsets(polygon, frame, spacing)
    ac = frame.to_frame(shapely.get_coordinates(polygon))
    lo, hi = float(ac[:, 0].min()) - 1.0, float(ac[:, 0].max()) + 1.0
    lines = shapely.linestrings(np.stack([frame.to_local(np.c_[np.full(len(offsets), lo), offsets]),
                                          frame.to_local(np.c_[np.full(len(offsets), hi), offsets])], axis=1))
    cuts = shapely.intersection(lines, polygon.boundary)
    transects = []
    for k, cut in enumerate(cuts):
        pts = shapely.get_coordinates(cut)
        if len(pts) < 2:
            continue
        along = frame.to_frame(pts)[:, 0]
        a, b = pts[int(np.argmin(along))], pts[int(np.argmax(along))]
        transects.append([a, b] if len(transects) % 2 == 0 else [b, a])
    segs = np.asarray(transects, float).reshape(-1, 2, 2)
    path = segs.reshape(-1, 2)
    cov = coverage(target, segs, spacing / 2)
    length = float(np.sum(np.hypot(*np.diff(path, axis=0).T))) if len(path) > 1 else 0.0
    inside = shapely.intersection(shapely.linestrings(path), blocked) if len(path) > 1 and not blocked.is_empty \
        else shapely.LineString()
    pieces = [np.asarray(g.coords) for g in shapely.get_parts(inside) if g.geom_type == "LineString" and g.length > 0]
    crossing = int(np.sum(shapely.intersects(shapely.linestrings(segs), blocked))) if len(segs) and \
        not blocked.is_empty else 0
    return QgcStyle(path, segs, cov.fraction, cov.uncovered_m2, length, pieces, float(inside.length), crossing)


__all__ = ["QgcStyle", "qgc_style"]
