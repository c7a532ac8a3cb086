"""The medial axis of free space, approximately: the Voronoi diagram of points sampled along
the obstacle and area boundaries.

Its vertices between two obstacles lie half-way between them, so the axis runs down the
middle of every passage, however narrow (if any room is left for the vehicle's centre, the
middle is in free space). The Voronoi planner's ``sites: boundary`` roadmap is built on it;
the PRM adds its vertices in narrow places to the uniform samples, which alone miss passages
narrower than their spacing (medial-axis sampling, after Wilmarth, Amato and Stiller 1999).
"""

from __future__ import annotations

import numpy as np
import shapely


MAX_SITES = 20_000  # boundary samples: on large maps the spacing grows to stay near this
NARROW_SITES = 8_000  # the same for narrow_points, whose axis only has to find the passages
JITTER = 1e-6  # of the spacing: points on one circle or line make Qhull 20 times slower


def site_spacing(world, spacing: float | None = None, base: float = 0.5, most: int = MAX_SITES) -> float:
    """``spacing`` if given; else ``base`` wingspans, widened so that the whole boundary takes at
    most ``most`` samples."""
    if spacing:
        return spacing
    rings = [world.area.exterior] + [ob.polygon().exterior for ob in world.obstacles]
    perimeter = float(np.sum(shapely.length(rings)))
    return max(base * world.inflation, perimeter / most)


def boundary_sites(world, spacing: float) -> np.ndarray:
    """Points every ``spacing`` metres (at least 8 per ring) along the area's and the raw
    obstacles' outlines, without duplicates, each moved by a millionth of the spacing (a fixed
    pseudo-random amount): exact sampling puts many sites on one circle or line, a degenerate
    case that Qhull resolves slowly, while the medial axis moves by as little."""
    rings = [world.area.exterior] + [ob.polygon().exterior for ob in world.obstacles]
    lengths = shapely.length(rings)
    counts = np.maximum(8, np.ceil(lengths / spacing).astype(int))
    ring = np.repeat(np.arange(len(rings)), counts)
    k = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
    along = (lengths[ring] / counts[ring]) * k  # as np.linspace(0, length, count, endpoint=False)
    pts = shapely.get_coordinates(shapely.line_interpolate_point(np.asarray(rings, dtype=object)[ring], along))
    pts = np.unique(pts, axis=0)
    return pts + np.random.default_rng(0).uniform(-JITTER, JITTER, pts.shape) * spacing


def narrow_points(world, room: float, thin: float, tight: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Medial-axis points in free space with at most ``room`` metres between the vehicle's
    centre line and the nearest obstacle (narrow passages), one per ``thin`` x ``thin`` cell;
    and, where the room is at most ``tight``, every axis vertex with the axis edges (Voronoi
    ridges) that join them, so that a chain runs through passages too narrow for straight
    edges from outside to reach into. Returns (points (N, 2), edges (E, 2) into points).

    The boundary is sampled every wingspan (coarser on large maps, to at most NARROW_SITES
    points): between two walls ``d`` apart (6 m for a wingspan of room), sites ``s`` apart put the
    Voronoi vertices within about s^2 / (8 d) of the middle, well inside a passage with a
    wingspan of room while s is under 2 d."""
    from scipy.spatial import QhullError

    none = (np.zeros((0, 2)), np.zeros((0, 2), np.int64))
    sites = boundary_sites(world, site_spacing(world, base=1.0, most=NARROW_SITES))
    if len(sites) < 4:
        return none
    try:
        vertices, radius, all_ridges = voronoi_diagram(sites)
    except QhullError:
        return none
    lo, hi = world.bounds[:2], world.bounds[2:]
    usable = np.all((vertices >= lo) & (vertices <= hi), axis=1)  # (False for a sliver's infinite centre)
    usable[usable] = world.points_free(vertices[usable])
    room_at = np.full(len(vertices), np.inf)
    room_at[usable] = radius[usable] - world.inflation
    narrow = np.flatnonzero(room_at <= room)
    # one point per cell, the narrowest: the axis through a passage, not every vertex along it
    order = narrow[np.argsort(room_at[narrow], kind="stable")]
    cell = np.floor((vertices[order] - lo) / thin).astype(np.int64)
    _, first = np.unique(cell, axis=0, return_index=True)
    keep = set(order[first].tolist())
    ridges = all_ridges[usable[all_ridges].all(axis=1) & (room_at[all_ridges] <= tight).any(axis=1)]
    ridges = ridges[world.segments_free(vertices[ridges[:, 0]], vertices[ridges[:, 1]])] if len(ridges) else ridges
    chosen = np.array(sorted(keep | set(np.unique(ridges).tolist())), np.int64)
    index = np.full(len(vertices), -1, np.int64)
    index[chosen] = np.arange(len(chosen))
    return vertices[chosen], index[ridges]


def voronoi_diagram(sites: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The Voronoi diagram of ``sites`` (N, 2): its vertices (M, 2), each vertex's distance to
    its nearest sites (M,), and its finite ridges as pairs of vertices (E, 2).

    Taken as the dual of the Delaunay triangulation (scipy's Qhull): the vertices are the
    triangles' circumcentres, in the order of scipy's Voronoi vertices, a finite ridge joins
    the centres of two neighbouring triangles, and the distance to the nearest sites is the
    circumradius. scipy's Voronoi gives the same, but also builds every ridge and region as a
    Python list, which takes as long again as the triangulation (45 against 25 ms on 8000
    sites). Raises scipy's QhullError as Voronoi does."""
    from scipy.spatial import Delaunay

    tri = Delaunay(sites)
    vertices, radius = circumcircles(np.asarray(sites, float)[tri.simplices])
    return vertices, radius, dual_ridges(tri.neighbors)


def circumcircles(triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Centres (M, 2) and radii (M,) of the circles through each triangle's corners (M, 3, 2);
    inf for a degenerate (collinear) triangle. Computed about the first corner, for precision."""
    a = triangles[:, 0]
    b, c = triangles[:, 1] - a, triangles[:, 2] - a
    d = 2.0 * (b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0])
    bb, cc = np.einsum("ij,ij->i", b, b), np.einsum("ij,ij->i", c, c)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.stack([(c[:, 1] * bb - b[:, 1] * cc) / d, (b[:, 0] * cc - c[:, 0] * bb) / d], axis=1)
    u[~np.isfinite(u).all(axis=1)] = np.inf
    return a + u, np.hypot(u[:, 0], u[:, 1])


def dual_ridges(neighbors: np.ndarray) -> np.ndarray:
    """The finite Voronoi ridges as pairs of neighbouring Delaunay triangles (E, 2), each once."""
    own = np.repeat(np.arange(len(neighbors)), neighbors.shape[1])
    other = neighbors.ravel()
    pair = (other >= 0) & (own < other)
    return np.stack([own[pair], other[pair]], axis=1).astype(np.int64)
