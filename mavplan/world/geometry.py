"""Conservative geometry for the world model: shapely approximates arcs by polygons whose
vertices lie on the arc, so its chords cut inside; here every arc is approximated from
outside (circles by circumscribed polygons, buffers by a slightly larger distance), so what is
free here keeps at least the inflation distance in truth. And the reflex corners of free
space, where a shortest path may bend."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon

from mavplan.scenario.model import CircleObstacle

ARC_QUAD_SEGS = 16  # segments per quarter circle of every arc
CIRCLE_SEGMENTS = 4 * ARC_QUAD_SEGS


def circumscribed_radius(radius: float, segments: int) -> float:
    """Vertex radius of a regular polygon whose edges are tangent to a circle of ``radius``."""
    return radius / math.cos(math.pi / segments)


def conservative_circle(center: tuple[float, float], radius: float, segments: int = CIRCLE_SEGMENTS) -> Polygon:
    """A regular polygon that contains the disc: its edges touch the circle, never cut it."""
    r = circumscribed_radius(radius, segments)
    t = np.linspace(0.0, 2 * math.pi, segments, endpoint=False) + math.pi / segments
    return Polygon(np.c_[center[0] + r * np.cos(t), center[1] + r * np.sin(t)])


def conservative_buffer(geom, distance: float, quad_segs: int = ARC_QUAD_SEGS):
    """shapely buffer whose every edge keeps at least ``|distance|`` from ``geom``'s boundary.

    GEOS places fillet vertices on the arc, so chords dip inside it, by an amount that depends
    on how GEOS happens to subdivide each fillet. Rather than rely on that, buffer, measure the
    closest approach of every edge of the result to the original boundary (one vectorised
    distance call), and grow the radius by exactly the shortfall ratio until none is left.
    Negative distances erode, and the same correction keeps the result inside the true erosion.
    """
    return conservative_buffers([geom], distance, quad_segs)[0]


def conservative_buffers(geoms, distance: float, quad_segs: int = ARC_QUAD_SEGS) -> list:
    """:func:`conservative_buffer` of each geometry, all in the same few vectorised calls: a
    map's obstacles are buffered together, not one Python round trip each."""
    geoms = np.asarray(geoms, dtype=object).ravel()
    target = abs(distance)
    boundaries = shapely.boundary(geoms)
    radii = np.full(len(geoms), distance / math.cos(math.pi / (4 * quad_segs)))
    out = np.empty(len(geoms), dtype=object)
    todo = np.arange(len(geoms))
    for _ in range(8):
        if not len(todo):
            break
        out[todo] = shapely.buffer(geoms[todo], radii[todo], quad_segs=quad_segs)
        closest = min_edge_distances(out[todo], boundaries[todo])
        short = closest < target
        radii[todo[short]] *= (target / np.maximum(closest[short], 1e-12)) * (1 + 1e-9)
        todo = todo[short]
    if len(todo):
        raise RuntimeError("conservative buffer did not converge")
    return list(out)


def min_edge_distances(polygons, boundaries) -> np.ndarray:
    """For each polygon, the smallest distance from any edge of it (all rings) to its boundary
    geometry in ``boundaries`` (inf for an empty polygon)."""
    polygons = np.asarray(polygons, dtype=object).ravel()
    rings, ring_of = shapely.get_rings(polygons, return_index=True)
    closest = np.full(len(polygons), math.inf)
    if len(rings) == 0:
        return closest
    coords, ring_idx = shapely.get_coordinates(rings, return_index=True)
    same = ring_idx[1:] == ring_idx[:-1]
    owner = ring_of[ring_idx[:-1][same]]
    segs = shapely.linestrings(np.stack([coords[:-1][same], coords[1:][same]], axis=1))
    np.minimum.at(closest, owner, shapely.distance(np.asarray(boundaries, dtype=object).ravel()[owner], segs))
    return closest


def inflate(obstacles, grow: float) -> list:
    """Each obstacle grown by ``grow``, conservatively: circles as circumscribed polygons,
    polygons by :func:`conservative_buffers` (together)."""
    out: list = [None] * len(obstacles)
    polygons = [i for i, o in enumerate(obstacles) if not isinstance(o, CircleObstacle)]
    for i, o in enumerate(obstacles):
        if isinstance(o, CircleObstacle):
            out[i] = conservative_circle(o.center, o.radius + grow)
    if polygons:
        for i, grown in zip(polygons, conservative_buffers([obstacles[i].polygon() for i in polygons], grow)):
            out[i] = grown
    return out


@dataclass(frozen=True)
class Corners:
    """Reflex vertices of free space (convex corners of the obstacles): the only places a
    shortest path can bend. ``prev``/``next`` are the neighbouring boundary vertices, used
    for tangency tests."""

    xy: np.ndarray  # (M, 2)
    prev: np.ndarray  # (M, 2)
    next: np.ndarray  # (M, 2)


def polygonal(geom) -> Polygon | MultiPolygon:
    """Keep only the polygonal part of a GEOS result (differences can return collections)."""
    if isinstance(geom, (Polygon, MultiPolygon)):
        return geom
    parts = [g for g in shapely.get_parts(geom) if isinstance(g, (Polygon, MultiPolygon))]
    return shapely.union_all(parts) if parts else Polygon()


def segment_point_distance(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Distance from points p to segments a-b, broadcasting over leading axes."""
    ab = b - a
    denom = np.maximum(np.sum(ab * ab, axis=-1), 1e-300)
    t = np.clip(np.sum((p - a) * ab, axis=-1) / denom, 0.0, 1.0)
    return np.linalg.norm(a + t[..., None] * ab - p, axis=-1)


def reflex_corners(free: Polygon | MultiPolygon) -> Corners:
    """Vertices where free space is locally non-convex, with their boundary neighbours."""
    xy, prv, nxt = [], [], []
    polys = [free] if isinstance(free, Polygon) else list(free.geoms)
    for poly in polys:
        if poly.is_empty:
            continue
        poly = shapely.geometry.polygon.orient(poly, sign=1.0)  # free space on the left of every ring
        for ring in [poly.exterior, *poly.interiors]:
            pts = np.asarray(ring.coords)[:-1]
            if len(pts) < 3:
                continue
            p, n = np.roll(pts, 1, axis=0), np.roll(pts, -1, axis=0)
            cross = (pts[:, 0] - p[:, 0]) * (n[:, 1] - pts[:, 1]) - (pts[:, 1] - p[:, 1]) * (n[:, 0] - pts[:, 0])
            scale = np.linalg.norm(pts - p, axis=1) * np.linalg.norm(n - pts, axis=1)
            keep = cross < -1e-12 * np.maximum(scale, 1e-300)  # right turn with free space on the left
            xy.append(pts[keep]); prv.append(p[keep]); nxt.append(n[keep])
    if not xy:
        z = np.zeros((0, 2))
        return Corners(z, z, z)
    return Corners(np.concatenate(xy), np.concatenate(prv), np.concatenate(nxt))
