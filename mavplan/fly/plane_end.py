"""How a plane's flight ends: circling where its circle fits, or landing straight ahead.

A plane cannot stop. It ends circling (NAV_LOITER_UNLIM) or landing (NAV_LAND):

- **loiter**: the circle the autopilot will fly (mavplan.fly.plane: EAS2TAS^2 times param3,
  plus up to 0.13 L1) is placed tangent to the way the plane arrives, so that it flies straight
  on into it without a capture; the whole ring it may fly must keep the wingspan and margin from
  every obstacle and lie in the area. At the last goal first, turning to either side; where it
  fits on neither, at the nearest place where it does (tried outwards from the goal, ring by
  ring), with the way there planned like any other leg.
- **land**: NAV_LAND a little way straight on from the last goal (the goal is flown over on the
  final approach), and the roll-out past it (what was measured, mavplan.fly.plane) kept free
  and in the area too.

The default end tries a loiter, then a landing, and says which it chose; an explicit
``end: loiter`` with an explicit radius that fits nowhere is an error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from mavplan.fly.plane import PlaneGuidance
from mavplan.fly.plane_route import Router, length, turn_onto, unit

FINAL_M = 60.0  # NAV_LAND this far past the last goal, on the straight the plane arrives on
RING_SPACING = 0.5  # places for a loiter are tried on rings this many turn radii apart ...
RINGS = 8  # ... this many of them ...
PLACES_PER_RING = 16  # ... and this many places on each
PLANNED_PLACES = 12  # at most this many places get a way planned to them
CENTRE_GRID_M = 10.0  # where no place on the rings works: circles whose whole ring is free, on this grid ...
CENTRES = 8  # ... the nearest this many (at least half a turn radius apart) ...
ENTRIES = 16  # ... each joined at this many points, either way round, by a turn, a straight and a turn


@dataclass
class EndPlan:
    kind: str  # "loiter" | "land"
    way: np.ndarray  # the points flown after the last goal, to where the end begins (may be empty)
    note: str
    centre: np.ndarray | None = None  # loiter centre
    radius: float = 0.0  # NAV_LOITER_UNLIM param3: negative counter-clockwise
    flown: tuple[float, float] | None = None  # the radii the loiter is flown between
    land_at: np.ndarray | None = None  # NAV_LAND
    rollout_end: np.ndarray | None = None  # where the roll-out may end


class EndError(Exception):
    pass


def ring_free(world, centre: np.ndarray, flown: tuple[float, float]) -> bool:
    """Whether every circle between the flown radii round ``centre`` lies in free space."""
    inner, outer = flown
    ring = shapely.Point(*centre).buffer(outer + 0.5, quad_segs=32)
    if inner > 1.0:
        ring = ring.difference(shapely.Point(*centre).buffer(max(inner - 0.5, 0.0), quad_segs=32))
    return bool(world.free.contains(ring))


def free_ring_centres(world, flown: tuple[float, float], near: np.ndarray, within: float) -> np.ndarray:
    """Centres on a CENTRE_GRID_M grid within ``within`` of ``near`` whose every circle between
    the flown radii lies in free space (ring_free, for all of them at once), nearest first: a
    ring crosses none of the free space's boundary lines when each of them lies wholly inside
    its inner circle or wholly outside its outer one."""
    inner, outer = flown[0] - 0.5, flown[1] + 0.5
    g = np.arange(-within, within + CENTRE_GRID_M, CENTRE_GRID_M)
    xy = (near + np.stack(np.meshgrid(g, g), -1).reshape(-1, 2))
    xy = xy[np.hypot(*(xy - near).T) <= within]
    xy = xy[world.points_free(xy + np.array([0.5 * (inner + outer), 0.0]))]
    if not len(xy) or world.free.is_empty:
        return np.zeros((0, 2))
    pts = shapely.points(xy)
    ok = np.ones(len(xy), bool)
    for part in shapely.get_parts(world.free):
        for ring in [part.exterior, *part.interiors]:
            verts = np.asarray(ring.coords, float)
            far = np.max(np.hypot(xy[:, None, 0] - verts[None, :, 0], xy[:, None, 1] - verts[None, :, 1]), axis=1)
            ok &= (shapely.distance(pts, ring) > outer) | (far < max(inner, 0.0))
    xy = xy[ok]
    return xy[np.argsort(np.hypot(*(xy - near).T), kind="stable")]


def loiter_at(world, p: np.ndarray, d: np.ndarray, radius: float, guidance: PlaneGuidance):
    """A loiter entered at p, flying d: (centre, signed param3, flown radii), or None."""
    flown = guidance.loiter_flown(radius)
    r_c = 0.5 * (flown[0] + flown[1])
    for right in (True, False):
        n = np.array([d[1], -d[0]]) if right else np.array([-d[1], d[0]])
        centre = p + n * r_c
        if ring_free(world, centre, flown):
            return centre, (radius if right else -radius), flown
    return None


def _could_loiter(world, e: np.ndarray, radius: float, guidance: PlaneGuidance) -> bool:
    """Some direction of arrival at e has a free loiter: worth planning a way there."""
    for a in np.linspace(0, 2 * np.pi, 8, endpoint=False):
        if loiter_at(world, e, np.array([math.cos(a), math.sin(a)]), radius, guidance) is not None:
            return True
    return False


def choose_end(router: Router, p: np.ndarray, d: np.ndarray, guidance: PlaneGuidance, wanted: str,
               radius: float | None, explicit: bool) -> EndPlan:
    """The end of a flight whose last goal is p, reached flying d. ``wanted``: "loiter" or
    "land"; ``radius``: an explicit loiter radius (None: the plane's turn radius); ``explicit``:
    the end was asked for (not the plane's default)."""
    world = router.world
    r = float(radius) if radius else float(round(guidance.turn_radius))
    d = unit(d)
    tried = []
    if wanted == "loiter":
        end = _loiter_end(router, p, d, r, guidance)
        if end is not None:
            return end
        tried.append(f"no {r:g} m loiter circle (flown at {guidance.loiter_flown(r)[1]:.0f} m) fits at the last goal "
                     f"or within {RINGS * RING_SPACING * guidance.turn_radius:.0f} m of it")
        if explicit and radius:
            raise EndError("; ".join(tried) + ": set a smaller loiter_radius, or end with land")
    land = _landing(world, p, d, guidance)
    if land is not None:
        if tried:
            land.note = f"{tried[0]}: landing instead; {land.note}"
        return land
    tried.append(f"no straight landing of {FINAL_M + guidance.rollout_m:.0f} m (approach, touchdown and roll-out) "
                 f"is free past the last goal")
    raise EndError("; ".join(tried))


def _loiter_end(router: Router, p: np.ndarray, d: np.ndarray, r: float, guidance: PlaneGuidance) -> EndPlan | None:
    world = router.world
    here = loiter_at(world, p, d, r, guidance)
    if here is not None:
        c, signed, flown = here
        return EndPlan("loiter", np.zeros((0, 2)), f"circling the last goal ({'clockwise' if signed > 0 else 'counter-clockwise'}"
                       f", NAV_LOITER_UNLIM radius {r:g} m, flown at {flown[0]:.0f} to {flown[1]:.0f} m)",
                       c, signed, flown)
    step = RING_SPACING * guidance.turn_radius
    places = []
    for k in range(1, RINGS + 1):
        for a in np.linspace(0, 2 * np.pi, PLACES_PER_RING, endpoint=False):
            e = p + k * step * np.array([math.cos(a), math.sin(a)])
            if bool(world.points_free(e[None])[0]):
                places.append(e)
    planned = 0
    for e in places:
        if planned >= PLANNED_PLACES:
            break
        if not _could_loiter(world, e, r, guidance):
            continue
        planned += 1
        way = turn_onto(router, p, d, e, guidance.turn_radius)
        if way is None or len(way) < 2:
            continue
        there = loiter_at(world, e, unit(way[-1] - way[-2]), r, guidance)
        if there is None:
            continue
        c, signed, flown = there
        return _elsewhere(p, way, c, signed, flown, r)
    return _joined(router, p, d, r, guidance)


def _elsewhere(p, way, c, signed, flown, r) -> EndPlan:
    return EndPlan("loiter", way[1:], f"circling {float(np.hypot(*(c - p))):.0f} m from the last goal, where the "
                   f"circle fits ({length(way):.0f} m on from the goal; NAV_LOITER_UNLIM radius {r:g} m, flown at "
                   f"{flown[0]:.0f} to {flown[1]:.0f} m)", c, signed, flown)


def _joined(router: Router, p: np.ndarray, d: np.ndarray, r: float, guidance: PlaneGuidance) -> EndPlan | None:
    """A loiter on one of the nearest circles whose ring is free, joined along its tangent by a
    turn, a straight and a turn of the plane's radius (mavplan.fly.plane_legs), the nearest
    join first."""
    from mavplan.fly.plane_legs import arrive_at

    world = router.world
    flown = guidance.loiter_flown(r)
    r_c = 0.5 * (flown[0] + flown[1])
    chosen: list[np.ndarray] = []
    for c in free_ring_centres(world, flown, p, RINGS * RING_SPACING * guidance.turn_radius):
        if all(np.hypot(*(c - o)) >= RING_SPACING * guidance.turn_radius for o in chosen):
            chosen.append(c)
        if len(chosen) >= CENTRES:
            break
    a = np.linspace(0, 2 * np.pi, ENTRIES, endpoint=False)
    joins = []
    for c in chosen:
        for cw in (True, False):
            e = c + r_c * np.c_[np.cos(a), np.sin(a)]
            h = np.c_[np.sin(a), -np.cos(a)] if cw else np.c_[-np.sin(a), np.cos(a)]
            joins += [(float(np.hypot(*(ei - p))), ei, hi, c, cw) for ei, hi in zip(e, h)]
    for _, e, h, c, cw in sorted(joins, key=lambda j: j[0]):
        way = arrive_at(router, p, d, e, h, guidance.turn_radius, planned=False)
        if way is None or len(way) < 2:
            continue
        return _elsewhere(p, way, c, r if cw else -r, flown, r)
    return None


def _landing(world, p: np.ndarray, d: np.ndarray, guidance: PlaneGuidance) -> EndPlan | None:
    land = p + d * FINAL_M
    stop = land + d * guidance.rollout_m
    if not bool(world.segments_free(p[None], stop[None])[0]):
        return None
    return EndPlan("land", land[None], f"landing {FINAL_M:g} m past the last goal, on the line it arrives on; "
                   f"{guidance.rollout_m:.0f} m of roll-out kept free past the landing point", land_at=land,
                   rollout_end=stop)


__all__ = ["EndPlan", "EndError", "choose_end", "ring_free", "loiter_at", "FINAL_M"]
