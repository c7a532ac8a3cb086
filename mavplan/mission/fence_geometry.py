"""The shapes a fence is fitted with, in local metres: a route to keep off, counter-clockwise
rings, hulls, enclosing circles, and the fence shape being fitted."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, MultiLineString, Point, Polygon

CIRCLE_HULL_SIDES = 32  # a circle takes part in a merge as its circumscribed 32-gon


def route_geometry(lines: list[np.ndarray], points: list[tuple[float, float]] = ()) -> shapely.Geometry:
    """The route fence shapes must keep off: polylines (path, return legs) and points (rally)."""
    parts = [LineString(np.asarray(line, float)) for line in lines if len(line) >= 2]
    singles = [np.asarray(line, float)[0] for line in lines if len(line) == 1] + [np.asarray(p, float) for p in points]
    geoms = [MultiLineString(parts)] if parts else []
    geoms += [Point(p) for p in singles]
    return shapely.union_all(geoms) if geoms else shapely.GeometryCollection()


def ccw(ring: np.ndarray) -> np.ndarray:
    """The ring counter-clockwise, without a closing point (shoelace sign, no shapely)."""
    ring = np.asarray(ring, float)
    if len(ring) >= 2 and ring[0, 0] == ring[-1, 0] and ring[0, 1] == ring[-1, 1]:
        ring = ring[:-1]
    x, y = ring[:, 0], ring[:, 1]
    twice_area = float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
    return ring if twice_area >= 0 else ring[::-1].copy()


def turn_cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (b[..., 0] - o[..., 0])


def circle_points(center, radius, sides: int = CIRCLE_HULL_SIDES) -> np.ndarray:
    """Vertices of a regular polygon that contains the disc (edges tangent to it)."""
    r = radius / math.cos(math.pi / sides) + 1e-9
    t = np.linspace(0, 2 * math.pi, sides, endpoint=False)
    return np.c_[center[0] + r * np.cos(t), center[1] + r * np.sin(t)]


def hull_ring(points: np.ndarray) -> np.ndarray:
    hull = shapely.convex_hull(shapely.multipoints(points))
    return ccw(np.asarray(hull.exterior.coords))


def enclosing_circle(points: np.ndarray) -> tuple[tuple[float, float], float]:
    mp = shapely.multipoints(points)
    c = shapely.minimum_bounding_circle(mp).centroid
    center = np.array([c.x, c.y])
    radius = float(np.linalg.norm(points - center, axis=1).max()) * (1 + 1e-12) + 1e-6
    return (float(center[0]), float(center[1])), radius


@dataclass
class FenceShape2D:
    """A fitted fence shape in local metres: an exclusion polygon (CCW ring) or circle, or
    (while fitting) ``parts``: obstacles that touch one another, each still as drawn."""

    kind: str  # "polygon" | "circle" | "parts"
    members: tuple[int, ...]  # obstacle indices it contains
    ring: np.ndarray | None = None
    center: tuple[float, float] | None = None
    radius: float | None = None
    parts: tuple["FenceShape2D", ...] = ()

    @property
    def items(self) -> int:
        if self.kind == "parts":
            return sum(p.items for p in self.parts)
        return 1 if self.kind == "circle" else len(self.ring)

    def geometry(self) -> shapely.Geometry:
        """The shape as a shapely geometry (a circle as a polygon that contains it)."""
        if self.kind == "parts":
            return shapely.union_all([p.geometry() for p in self.parts])
        if self.kind == "circle":
            return Polygon(circle_points(self.center, self.radius, 128))
        return Polygon(self.ring)

    @property
    def area(self) -> float:
        if self.kind == "circle":
            return math.pi * self.radius ** 2
        return float(self.geometry().area)


def outline_of(rings: list[np.ndarray], members: tuple[int, ...]) -> FenceShape2D | None:
    """The outline of the union of touching polygons (holes filled; collinear vertices dropped)."""
    union = shapely.union_all([Polygon(r) for r in rings])
    if union.geom_type != "Polygon":  # they touch only at points: their hull holds them all
        return FenceShape2D("polygon", members, ring=hull_ring(shapely.get_coordinates(union)))
    outline = shapely.simplify(Polygon(union.exterior.coords), 0.0)
    return FenceShape2D("polygon", members, ring=ccw(np.asarray(outline.exterior.coords)))


__all__ = ["route_geometry", "ccw", "turn_cross", "circle_points", "hull_ring", "outline_of", "enclosing_circle", "FenceShape2D",
           "CIRCLE_HULL_SIDES"]
