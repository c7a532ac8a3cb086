"""Parts of a concave survey polygon, each flown at its own lane heading.

One heading for an L-shaped field runs the lanes along one arm and across the other, where they
are short (a turn, and the stops at both ends, for every few metres of lane) and cut by whatever
stands in that arm. The remedy (Choset's decomposition into regions, as Fields2Cover and Coombes
et al. use it) is to cut the polygon at a reflex vertex into parts, and give each part the
heading it is best flown at.

A cut runs from a reflex vertex along one of its two edges, extended into the polygon to the
boundary beyond (so that it leaves no new reflex vertex on that side). Each candidate cut is
rated on the polygon's shape alone (no obstacles: a few milliseconds a part) by
mavplan.planning.survey.angle's measure at each part's best edge direction (a convex shape is
narrowest across one of its edges, so no sweep is needed); the best cut is taken where the parts
together rate at least SPLIT_GAIN below the whole, and its parts are cut again, up to MAX_PARTS
(where the best cut's parts would all take one heading, the next best, up to CUT_TRIES).
Whether the parts are then flown at their own headings is decided on the real layouts
(mavplan.planning.survey.plan): only where that costs less than one heading for the whole.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
import shapely.ops
from shapely.geometry import LineString, Polygon
from shapely.geometry.polygon import orient

from mavplan.planning.survey.angle import SAME_DEG, apart_deg, candidate_headings, layout_cost, ranked_headings
from mavplan.planning.survey.region import SurveyRegion, region_part

MAX_PARTS = 4
CUT_TRIES = 2  # the cuts tried, best first, until one gives parts of different headings
SPLIT_GAIN = 0.03  # the parts must rate at least this fraction below the whole
MIN_PART_SPACINGS2 = 4.0  # no part smaller than this many square spacings
CUT_EXTEND_M = 1e-6  # a cut reaches this far past the boundary, so that it splits the polygon
PHASED_CUTS = 4  # a polygon with more cuts (three reflex vertices or more) is not tried in phased parts
REFLEX_SIN = 1e-3  # a vertex turns at least this much (the sine of its angle) to be reflex


def reflex_cuts(polygon: Polygon) -> list[tuple[Polygon, Polygon]]:
    """The two parts of each cut from a reflex vertex along one of its edges to the boundary."""
    ring = np.asarray(orient(polygon, sign=1.0).exterior.coords)[:-1]
    n = len(ring)
    if n < 4:
        return []
    reach = 2.0 * math.hypot(*np.ptp(ring, axis=0))
    out: list[tuple[Polygon, Polygon]] = []
    seen: set[tuple] = set()
    for i in range(n):
        prev, v, nxt = ring[i - 1], ring[i], ring[(i + 1) % n]
        d_in, d_out = v - prev, nxt - v
        cross = d_in[0] * d_out[1] - d_in[1] * d_out[0]
        if cross >= -REFLEX_SIN * np.hypot(*d_in) * np.hypot(*d_out):
            continue  # convex (counter-clockwise ring: a reflex vertex turns right)
        for d in (d_in, -d_out):
            u = d / np.hypot(*d)
            cut = _cut(polygon, v, u, reach)
            if cut is None:
                continue
            line, parts = cut
            key = tuple(sorted(tuple(np.round(p, 3)) for p in line))  # the same cut from its other end
            if key not in seen:
                seen.add(key)
                out.append(parts)
    return out


def _cut(polygon: Polygon, v: np.ndarray, u: np.ndarray,
         reach: float) -> tuple[tuple[np.ndarray, np.ndarray], tuple[Polygon, Polygon]] | None:
    """The polygon cut by the ray from vertex v along u, to where it first leaves the polygon:
    the cut's two ends and the two parts."""
    ray = LineString([v + 1e-7 * u, v + reach * u])
    inside = shapely.intersection(ray, polygon)
    first = None
    for g in shapely.get_parts(inside):
        if g.geom_type == "LineString" and g.length > 0 and shapely.distance(shapely.points(v), g) < 1e-6:
            first = g
    if first is None:
        return None
    end = np.asarray(first.coords)
    far = end[np.argmax(np.hypot(*(end - v).T))]
    line = LineString([v - CUT_EXTEND_M * u, far + CUT_EXTEND_M * u])
    pieces = [shapely.remove_repeated_points(p) for p in shapely.get_parts(shapely.ops.split(polygon, line))
              if p.geom_type == "Polygon"]
    if len(pieces) != 2:
        return None
    return (v, far), (pieces[0], pieces[1])


def shape_cost(polygon: Polygon, spacing: float, speed: float) -> float:
    """What a polygon costs at its best edge direction, by its shape alone."""
    headings = candidate_headings(polygon, spacing, sweep=False)
    return min((layout_cost(polygon, polygon, h, spacing, speed) for h in headings), default=math.inf)


def rated_cuts(polygon: Polygon, spacing: float, speed: float,
               cost: float | None = None) -> list[tuple[float, Polygon, Polygon]]:
    """The cuts whose two parts rate at least SPLIT_GAIN below the whole (``cost``: the whole's
    shape_cost), cheapest first: (the parts' cost, part, part)."""
    whole = shape_cost(polygon, spacing, speed) if cost is None else cost
    out = []
    for a, b in reflex_cuts(polygon):
        if min(a.area, b.area) < MIN_PART_SPACINGS2 * spacing ** 2:
            continue
        both = shape_cost(a, spacing, speed) + shape_cost(b, spacing, speed)
        if both < whole * (1 - SPLIT_GAIN):
            out.append((both, a, b))
    return sorted(out, key=lambda c: c[0])


def split_polygon(polygon: Polygon, spacing: float, speed: float, most: int = MAX_PARTS) -> list[Polygon]:
    """The polygon's parts by the best cut, each part cut again the same way (itself alone where
    no cut rates better), largest first."""
    cuts = rated_cuts(polygon, spacing, speed)
    if not cuts or most < 2:
        return [polygon]
    _, a, b = cuts[0]
    first = split_polygon(a, spacing, speed, most - 1)
    parts = first + split_polygon(b, spacing, speed, most - len(first))
    return sorted(parts, key=lambda p: -p.area)


def phased_parts(region: SurveyRegion, headings: list[float], spacing: float,
                 speed: float) -> tuple[list[SurveyRegion], float] | None:
    """The region's two parts by the reflex cut, and the one of ``headings``, whose parts flown
    at that heading, each with its lines centred on its own extent, rate best by
    mavplan.planning.survey.angle's measure (obstacles and all), where that is at least
    SPLIT_GAIN below the whole at the best of them; None where no cut is (or the polygon has
    more than PHASED_CUTS: each costs a quick layout of both parts at every heading). One set of
    lines across an L runs off the whole number of spacings that fits each arm (an arm 100 m
    wide at 20 m gets a sliver and a short lane to fill it); each arm's own lines fit it."""
    if region.polygon.geom_type != "Polygon" or not headings:
        return None
    found = reflex_cuts(region.polygon)
    if not found or len(found) > PHASED_CUTS:
        return None
    whole = min(layout_cost(region.target, region.flyable, h, spacing, speed) for h in headings)
    cuts = []
    for a, b in found:
        if min(a.area, b.area) >= MIN_PART_SPACINGS2 * spacing ** 2:
            subs = [region_part(region, p) for p in sorted((a, b), key=lambda p: -p.area)]
            if all(sub is not None for sub in subs):
                cuts.append(subs)
    best = None
    for h in headings:
        for subs in cuts:
            cost = sum(layout_cost(sub.target, sub.flyable, h, spacing, speed) for sub in subs)
            if cost < whole * (1 - SPLIT_GAIN) and (best is None or cost < best[0]):
                best = (cost, subs, h)
    return None if best is None else (best[1], best[2])


def part_headings(region: SurveyRegion, spacing: float, speed: float) -> list[tuple[SurveyRegion, float]] | None:
    """The parts of the region and the heading each rates best at (mavplan.planning.survey.angle,
    obstacles and all), largest first; None where the polygon is not cut or its parts would all
    be flown at one heading anyway."""
    if region.polygon.geom_type != "Polygon":
        return None
    for _, a, b in rated_cuts(region.polygon, spacing, speed)[:CUT_TRIES]:
        first = split_polygon(a, spacing, speed, MAX_PARTS - 1)
        pieces = sorted(first + split_polygon(b, spacing, speed, MAX_PARTS - len(first)), key=lambda p: -p.area)
        out = []
        for piece in pieces:
            sub = region_part(region, piece)
            ranked = ranked_headings(sub, spacing, speed) if sub is not None else []
            if ranked:
                out.append((sub, ranked[0]))
        if len(out) >= 2 and any(apart_deg(h, out[0][1]) >= SAME_DEG for _, h in out):
            return out
    return None


__all__ = ["part_headings", "phased_parts", "split_polygon", "rated_cuts", "reflex_cuts", "shape_cost", "MAX_PARTS"]
