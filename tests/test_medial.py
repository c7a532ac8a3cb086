"""The medial axis that the PRM samples narrow passages on: the Voronoi diagram, taken as the
dual of scipy's Delaunay triangulation, is scipy's own Voronoi diagram."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial import Delaunay, Voronoi

from mavplan.world.medial import boundary_sites, circumcircles, dual_ridges, site_spacing
from mavplan.scenario.files import load_scenario
from mavplan.world.free_space import World

MISSIONS = Path(__file__).resolve().parent.parent / "missions"


def test_a_circumcircle_passes_through_every_corner_of_its_triangle():
    rng = np.random.default_rng(3)
    triangles = rng.uniform(-100, 100, (500, 3, 2))
    centres, radii = circumcircles(triangles)
    corners = np.linalg.norm(triangles - centres[:, None, :], axis=2)
    assert np.allclose(corners, radii[:, None], rtol=1e-9, atol=1e-9)


def test_a_flat_triangle_has_no_finite_circumcircle():
    centres, radii = circumcircles(np.array([[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]]))
    assert not np.isfinite(centres).any() and not np.isfinite(radii).any()


def test_the_dual_of_the_triangulation_is_scipys_voronoi_diagram():
    world = World.from_scenario(load_scenario(MISSIONS / "maze.yaml"))
    sites = boundary_sites(world, site_spacing(world, base=1.0))
    tri, vor = Delaunay(sites), Voronoi(sites)
    centres, radii = circumcircles(sites[tri.simplices])

    lo, hi = world.bounds[:2], world.bounds[2:]  # (beyond the map, slivers on the hull have centres
    # millions of metres away, where rounding differs; narrow_points leaves them out)

    def inside(points):
        return np.all((points >= lo) & (points <= hi), axis=-1)

    def key(points):
        return {tuple(p) for p in np.round(points, 6).tolist()}

    assert inside(centres).sum() > 1000
    assert key(centres[inside(centres)]) == key(vor.vertices[inside(vor.vertices)])
    ridges = dual_ridges(tri.neighbors)
    theirs = np.array([r for r in vor.ridge_vertices if -1 not in r])
    assert len(ridges) == len(theirs)
    ours = ridges[inside(centres[ridges]).all(axis=1)]
    theirs = theirs[inside(vor.vertices[theirs]).all(axis=1)]
    assert {frozenset(map(tuple, np.round(centres[r], 6).tolist())) for r in ours} == \
        {frozenset(map(tuple, np.round(vor.vertices[r], 6).tolist())) for r in theirs}
    # and each vertex's room is its distance to the nearest site
    some = np.flatnonzero(inside(centres))[:200]
    nearest = np.min(np.linalg.norm(sites[None, :, :] - centres[some, None, :], axis=2), axis=1)
    assert np.allclose(radii[some], nearest, rtol=1e-9)
