"""What the report holds a whole flight to, from arming to disarm (or to the loiter turns it was
followed for): how deep the track went into an obstacle (a closest approach below zero), how
far and how long it was outside the area, how near it passed every goal, the loiter it flew,
where a landing touched down and rolled out to, and the fence breaches the vehicle reported.

Distances are exact on the track as a polyline: a segment's distance to a polygon is shapely's;
inside a polygon, the depth is the largest distance to its boundary of the track's part inside
it (sampled every DEPTH_STEP_M along that part); inside a circle, the radius less the distance
of the track from its centre.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import shapely

from mavplan.scenario.model import CircleObstacle

DEPTH_STEP_M = 0.02
ON_GROUND_M = 0.3  # a plane this low after its landing began has touched down
GOAL_TOLERANCE_M = 15.0  # a plane passes each goal at least this near


def signed_distance(line, ob) -> tuple[float, tuple[float, float]]:
    """Distance from the track to an obstacle, negative by the depth the track reached inside
    it, and the track's point where that is."""
    if isinstance(ob, CircleObstacle):
        centre = shapely.Point(ob.center)
        d = float(line.distance(centre)) - ob.radius
        return d, tuple(shapely.shortest_line(line, centre).coords[0])
    poly = ob.polygon()
    d = float(line.distance(poly))
    if d > 0:
        return d, tuple(shapely.shortest_line(line, poly).coords[0])
    inside = shapely.segmentize(line.intersection(poly), DEPTH_STEP_M)
    pts = shapely.get_coordinates(inside)
    if not len(pts):
        return 0.0, tuple(shapely.shortest_line(line, poly).coords[0])
    depth = shapely.distance(poly.boundary, shapely.points(pts))
    k = int(np.argmax(depth))
    return -float(depth[k]), (float(pts[k, 0]), float(pts[k, 1]))


def outside_area(area, xy: np.ndarray) -> dict[str, Any]:
    """Metres of track outside the area, and the farthest out."""
    if len(xy) < 2:
        return {"outside_area_m": 0.0, "farthest_outside_m": 0.0}
    line = shapely.LineString(xy)
    out = line.difference(area)
    far = float(np.max(shapely.distance(area, shapely.points(shapely.get_coordinates(
        shapely.segmentize(out, 0.5)))))) if not out.is_empty else 0.0
    return {"outside_area_m": round(float(out.length), 3), "farthest_outside_m": round(far, 3)}


def goals_passed(scenario, plan, xy: np.ndarray) -> list[dict[str, Any]]:
    """How near the track passed each flown query's goal."""
    if len(xy) == 0:
        return []
    line = shapely.LineString(xy) if len(xy) > 1 else shapely.Point(xy[0])
    out = []
    for q in plan.queries:
        g = scenario.queries[q].goal
        out.append({"query": q, "goal": [float(g[0]), float(g[1])], "miss_m": round(float(line.distance(shapely.Point(g))), 3)})
    return out


def loiter_flown(plan, xy: np.ndarray, times: np.ndarray, since: float | None) -> dict[str, Any] | None:
    """The loiter as flown from when its item became current: radii, turns."""
    end = getattr(plan, "end", None)
    if end is None or end.kind != "loiter" or since is None:
        return None
    k = times >= since
    rel = xy[k] - np.asarray(end.centre, float)
    if len(rel) < 2:
        return {"centre": [float(c) for c in end.centre], "planned_radii_m": list(end.flown), "turns": 0.0}
    r = np.hypot(*rel.T)
    ang = np.unwrap(np.arctan2(rel[:, 1], rel[:, 0]))
    return {"centre": [float(c) for c in end.centre], "param3_m": end.radius, "planned_radii_m": list(end.flown),
            "flown_min_m": round(float(r.min()), 3), "flown_max_m": round(float(r.max()), 3),
            "turns": round(float(abs(ang[-1] - ang[0]) / (2 * math.pi)), 2)}


def landing_flown(plan, xy: np.ndarray, alt: np.ndarray, times: np.ndarray, since: float | None,
                  area) -> dict[str, Any] | None:
    """Touchdown (the first sample on the ground after the landing began) and where the plane
    stopped, from NAV_LAND along and across the final approach; whether both are in the area."""
    end = getattr(plan, "end", None)
    if end is None or end.kind != "land" or since is None:
        return None
    land = np.asarray(end.land_at, float)
    d = np.asarray(end.rollout_end, float) - land
    d = d / max(float(np.hypot(*d)), 1e-9)
    ground = np.flatnonzero((times >= since) & (alt < ON_GROUND_M))
    if not len(ground):
        return {"touched_down": False}
    k = int(ground[0])
    touch, stop = xy[k], xy[-1]
    roll = float(np.sum(np.hypot(*np.diff(xy[k:], axis=0).T)))

    def rel(p):
        v = p - land
        return round(float(v @ d), 3), round(float(d[0] * v[1] - d[1] * v[0]), 3)

    return {"touched_down": True, "touchdown_xy": [float(touch[0]), float(touch[1])],
            "touchdown_from_land_m": rel(touch), "stop_xy": [float(stop[0]), float(stop[1])],
            "stop_from_land_m": rel(stop), "rollout_m": round(roll, 3), "planned_rollout_m": round(
                float(np.hypot(*(np.asarray(end.rollout_end) - land))), 3),
            "in_area": bool(area.contains(shapely.LineString(xy[k:])) if len(xy) - k > 1 else area.contains(
                shapely.Point(touch)))}


def fence_report(result) -> dict[str, Any] | None:
    state = getattr(result, "fence", None)
    if state is None:
        return None
    return {**state, "breaches": max(result.fence_breaches - result.fence_breaches_before, 0),
            "breach_status": result.fence_breach_status}




def whole_flight(result, scenario, xy: np.ndarray, alt: np.ndarray, times: np.ndarray) -> tuple[dict, list[str]]:
    """The report's entries for the whole flight, and what it fails on (empty: nothing)."""
    plan = result.plan
    out: dict[str, Any] = {}
    faults: list[str] = []
    if plan is None:
        return out, faults
    area = scenario.area_polygon
    out["area"] = outside_area(area, xy)
    if out["area"]["outside_area_m"] > 0:
        faults.append(f"{out['area']['outside_area_m']:.1f} m of track outside the area, up to "
                      f"{out['area']['farthest_outside_m']:.1f} m out")
    out["goals"] = goals_passed(scenario, plan, xy)
    plane = getattr(plan, "guidance", None) is not None
    if plane:
        missed = [g for g in out["goals"] if g["miss_m"] > GOAL_TOLERANCE_M]
        if missed:
            faults.append("goal" + ("s" if len(missed) > 1 else "") + " passed farther than "
                          f"{GOAL_TOLERANCE_M:g} m: " + ", ".join(f"query {g['query']} by {g['miss_m']:.1f} m" for g in missed))
        g = plan.guidance
        out["guidance"] = {"airspeed_m_s": g.airspeed, "navl1_period": g.period, "l1_m": round(g.l1, 2),
                           "turn_radius_m": round(g.turn_radius, 2), "arc_acceptance_m": g.accept_m,
                           "margin_m": round(plan.margin, 3), "assumed": list(g.assumed),
                           "climb_out_heading_deg": plan.heading_deg}
        out["end"] = {"kind": plan.end.kind, "note": plan.end.note}
    since = getattr(result, "end_started", None)
    loiter = loiter_flown(plan, xy, times, since)
    if loiter is not None:
        out["loiter"] = loiter
        lo, hi = plan.end.flown
        if "flown_max_m" in loiter and (loiter["flown_max_m"] > hi + plan.margin or loiter["flown_min_m"] < lo - plan.margin):
            faults.append(f"the loiter was flown at {loiter['flown_min_m']:.0f} to {loiter['flown_max_m']:.0f} m from its "
                          f"centre, outside the {lo:.0f} to {hi:.0f} m planned (margin {plan.margin:.1f} m)")
    landing = landing_flown(plan, xy, alt, times, since, area)
    if landing is not None:
        out["landing"] = landing
        if not landing.get("touched_down"):
            faults.append("no touchdown was recorded")
        elif not landing["in_area"]:
            faults.append("the touchdown or the roll-out left the area")
    fence = fence_report(result)
    if fence is not None:
        out["fence"] = fence
        if fence["breaches"]:
            faults.append(f"{fence['breaches']} fence breach(es) reported (FENCE_STATUS)")
    changes = getattr(result, "param_changes", None)
    if changes is not None:
        out["param_changes"] = changes.as_list()
        out["params_restored"] = changes.restored or None
    return out, faults


__all__ = ["signed_distance", "outside_area", "goals_passed", "loiter_flown", "landing_flown", "fence_report",
           "whole_flight", "GOAL_TOLERANCE_M"]
