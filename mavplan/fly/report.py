"""The flight report: what was flown, and whether it kept the wingspan from every obstacle.

The clearance is measured on the flown track as a polyline (not only its samples) against the
raw obstacles (not the grown ones the planner used): the exact distance from each track segment
to each obstacle polygon, and to each circle. A flight passes when it reached every waypoint and
the track kept at least the wingspan from every raw obstacle. The cross-track error is the
distance of each track sample from the planned path (transits and fly-back included).
"""

from __future__ import annotations

import json
import textwrap
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import shapely

from mavplan.mavlink.control import Sample
from mavplan.dialect import command_name
from mavplan.mission.model import MAV

AIRBORNE_M = 0.5  # samples this high above home or more count as flown


@dataclass
class Approach:
    obstacle: str
    distance: float
    at_xy: tuple[float, float]
    at_t: float | None


def _track_xy(scenario, track: Sequence[Sample]) -> np.ndarray:
    if not track:
        return np.zeros((0, 2))
    lat = np.array([s.lat for s in track])
    lon = np.array([s.lon for s in track])
    return np.asarray(scenario.frame.to_local(lat, lon), float).reshape(-1, 2)


def closest_approaches(scenario, xy: np.ndarray, times: np.ndarray, obstacles=None) -> list[Approach]:
    """The nearest the track came to each raw obstacle (``obstacles``, default the scenario's:
    a flight is held to those that block at its altitude), and where; below zero inside one, by
    the depth the track reached (mavplan.fly.verdict)."""
    from mavplan.fly.verdict import signed_distance

    out = []
    if len(xy) == 0:
        return out
    line = shapely.LineString(xy) if len(xy) > 1 else shapely.Point(xy[0])
    for ob in (scenario.obstacles if obstacles is None else obstacles):
        d, nearest = signed_distance(line, ob)
        k = int(np.argmin(np.hypot(*(xy - np.asarray(nearest)).T)))
        out.append(Approach(ob.source, d, (float(nearest[0]), float(nearest[1])),
                            float(times[k]) if len(times) else None))
    return out


def cross_track(planned: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Distance of every track sample from the planned polyline."""
    if len(xy) == 0:
        return np.zeros(0)
    path = shapely.LineString(planned) if len(planned) > 1 else shapely.Point(planned[0])
    return shapely.distance(path, shapely.points(xy))


def build_report(result, scenario, track: Sequence[Sample] | None = None, track_source: str = "telemetry",
                 truth: tuple[Sequence[Sample], str] | None = None) -> dict[str, Any]:
    """The flight.json document (and what --json prints). ``truth``: the simulator's own record
    of where the vehicle was, with its source's name (SITL logs have one); reported beside the
    track, which is the autopilot's estimate."""
    plan = result.plan
    track = this_flight(result, result.track if track is None else track)
    wingspan = scenario.vehicle.wingspan
    planned = np.zeros((0, 2)) if plan is None else \
        (plan.path if getattr(plan, "expected_path", None) is None else plan.expected_path)
    air, xy, times, approaches, xt = _flown(result, scenario, track, planned)
    closest = min(approaches, key=lambda a: a.distance, default=None)
    k = int(np.argmax(xt)) if len(xt) else None
    distance = float(np.sum(np.hypot(*np.diff(xy, axis=0).T))) if len(xy) > 1 else 0.0
    items = []
    if plan is not None:
        for seq, it in enumerate(plan.mission.mission):
            if plan.mission.has_home_item and seq == 0:
                continue
            nav = it.command < 100 or it.command in (MAV.MAV_CMD_NAV_VTOL_TAKEOFF, MAV.MAV_CMD_NAV_VTOL_LAND)
            # PX4 reports only the latest of the items it reaches in one cycle (two waypoints
            # close together): an item the mission moved beyond counts as reached, then.
            t = result.reached.get(seq, result.passed.get(seq))
            items.append({"seq": seq, "command": command_name(it.command), "reached": t is not None, "t": t,
                          "reported": seq in result.reached, "navigation": nav})
    waypoints = [i for i in items if i["command"] == "MAV_CMD_NAV_WAYPOINT"]
    all_reached = bool(waypoints) and all(i["reached"] for i in waypoints)
    keeps = closest is None or closest.distance >= wingspan
    legs = _legs(result, scenario, air, xy, xt) if plan is not None else []
    from mavplan.fly.verdict import whole_flight

    whole, faults = whole_flight(result, scenario, xy, np.array([s.alt_rel for s in air]), times)
    doc = {
        "ok": bool(result.ok and all_reached and keeps and not faults),
        "flight_ok": bool(result.ok),
        "error": result.error,
        "failure": result.failure,
        "vehicle": result.vehicle,
        "autopilot": result.flavour,
        "track_source": track_source,
        "wingspan_m": wingspan,
        "tracking_margin_m": plan.margin if plan is not None else None,
        "plan_notes": list(plan.notes) if plan is not None else [],
        "corner_hold_s": plan.corner_hold_s if plan is not None else None,
        "all_waypoints_reached": all_reached,
        "kept_wingspan": keeps,
        "closest_approach_m": _num(closest.distance) if closest else None,
        "closest_approach": None if closest is None else {"obstacle": closest.obstacle, "distance_m": _num(closest.distance),
                                                          "x": closest.at_xy[0], "y": closest.at_xy[1], "t": closest.at_t},
        "obstacles": [{"obstacle": a.obstacle, "closest_m": _num(a.distance), "x": a.at_xy[0], "y": a.at_xy[1],
                       "t": a.at_t} for a in approaches],
        "max_cross_track_m": _num(float(xt[k])) if k is not None else None,
        "max_cross_track_at": None if k is None else {"x": float(xy[k][0]), "y": float(xy[k][1]), "t": float(times[k])},
        "distance_m": distance,
        "flight_time_s": (result.ended_at - result.armed_at) if (result.ended_at and result.armed_at) else None,
        "items": items,
        "legs": legs,
        "safe_action": result.safe_action,
        "ended_mode": result.ended_mode,
        "track": [[s.t, s.lat, s.lon, s.alt_rel] for s in track],
        "planned_path_xy": planned.tolist() if len(planned) else [],
        "statustext": [[t, text] for t, text in result.texts[-50:]],
        "simulator_truth": _truth_summary(result, scenario, truth, planned, wingspan) if truth else None,
        **whole,
        "faults": faults,
    }
    return doc


def this_flight(result, track: Sequence[Sample]) -> list[Sample]:
    """The samples of this flight alone, from its arming to its end: a SITL's log holds every
    flight since the SITL started (it starts no new .BIN when armed again)."""
    track = list(track)
    if result.armed_at is None:
        return track
    end = result.ended_at if result.ended_at is not None else float("inf")
    return [s for s in track if result.armed_at - 1e-6 <= s.t <= end + 1e-6]


def _flown(result, scenario, track: Sequence[Sample], planned: np.ndarray):
    """The airborne samples of this flight (for a plane every sample: its take-off run and its
    roll-out are on the ground), as local metres, with their times, the closest approach to
    each obstacle that blocks, and each sample's cross-track error."""
    track = this_flight(result, track)
    plane = result.plan is not None and getattr(result.plan, "guidance", None) is not None
    air = track if plane else [s for s in track if s.alt_rel >= AIRBORNE_M]
    xy = _track_xy(scenario, air)
    times = np.array([s.t for s in air])
    blocking = result.plan.world.obstacles if result.plan is not None else None
    approaches = closest_approaches(scenario, xy, times, blocking)
    xt = cross_track(planned, xy) if len(planned) else np.zeros(0)
    return air, xy, times, approaches, xt


def _truth_summary(result, scenario, truth, planned: np.ndarray, wingspan: float) -> dict[str, Any] | None:
    """Closest approach and cross-track error of the simulator's true track."""
    samples, source = truth
    air, _, _, approaches, xt = _flown(result, scenario, samples, planned)
    if not air:
        return None
    closest = min(approaches, key=lambda a: a.distance, default=None)
    return {"source": source, "samples": len(air),
            "closest_approach_m": _num(closest.distance) if closest else None,
            "closest_obstacle": closest.obstacle if closest else None,
            "max_cross_track_m": _num(float(xt.max())) if len(xt) else None,
            "kept_wingspan": closest is None or closest.distance >= wingspan}


def _legs(result, scenario, air, xy, xt) -> list[dict[str, Any]]:
    """Per transit and query: its part of the track (between the times its first and last
    waypoints were reached), closest approach, largest cross-track error and time."""
    plan = result.plan
    out = []
    for leg in plan.legs:
        t0 = _when(result, plan.seq_of_point(leg.first))
        t1 = _when(result, plan.seq_of_point(leg.last))
        entry: dict[str, Any] = {"kind": leg.kind, "query": leg.query, "reached": t0 is not None and t1 is not None,
                                 "time_s": (t1 - t0) if t0 is not None and t1 is not None else None}
        if getattr(leg, "passed_m", 0.0) > 1e-6:  # planned to pass its start or goal this far off
            entry["planned_miss_m"] = _num(leg.passed_m)
        if t0 is not None and t1 is not None and len(xy):
            times = np.array([s.t for s in air])
            sel = (times >= t0) & (times <= t1)
            if sel.sum() >= 1:
                part = xy[sel]
                ap = closest_approaches(scenario, part, times[sel], plan.world.obstacles)
                c = min(ap, key=lambda a: a.distance, default=None)
                entry["closest_approach_m"] = _num(c.distance) if c else None
                entry["closest_obstacle"] = c.obstacle if c else None
                entry["max_cross_track_m"] = _num(float(np.max(xt[sel]))) if len(xt) else None
        out.append(entry)
    return out


def _when(result, seq: int) -> float | None:
    return result.reached.get(seq, result.passed.get(seq))


def _num(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else round(float(x), 4)


def track_geojson(doc: dict[str, Any], scenario) -> dict[str, Any]:
    flown = [[lon, lat, alt] for _, lat, lon, alt in doc["track"]]
    planned = doc["planned_path_xy"]
    features = [{"type": "Feature", "properties": {"name": "flown track", "source": doc["track_source"]},
                 "geometry": {"type": "LineString", "coordinates": flown}}]
    if planned:
        lat, lon = scenario.frame.to_geodetic(np.asarray(planned, float))
        features.append({"type": "Feature", "properties": {"name": "planned path"},
                         "geometry": {"type": "LineString",
                                      "coordinates": [[float(b), float(a)] for a, b in zip(lat, lon)]}})
    if doc.get("closest_approach"):
        c = doc["closest_approach"]
        la, lo = scenario.frame.to_geodetic(np.array([c["x"], c["y"]]))
        features.append({"type": "Feature", "properties": {"name": "closest approach", "obstacle": c["obstacle"],
                                                           "distance_m": c["distance_m"]},
                         "geometry": {"type": "Point", "coordinates": [float(lo), float(la)]}})
    return {"type": "FeatureCollection", "features": features}


def write_report(doc: dict[str, Any], scenario, world, out_dir: str | Path) -> list[Path]:
    """flight.json, track.geojson and flight.png in ``out_dir`` (each written atomically)."""
    from mavplan.atomic import write_text

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    write_text(out / "flight.json", json.dumps(doc, indent=1) + "\n")
    write_text(out / "track.geojson", json.dumps(track_geojson(doc, scenario)) + "\n")
    flight_figure(doc, scenario, world, out / "flight.png")
    return [out / "flight.json", out / "track.geojson", out / "flight.png"]


def flight_figure(doc: dict[str, Any], scenario, world, target: Path) -> None:
    """The planned path, the flown track and the obstacles (raw and grown), laid out as the
    planner figures are: latitude and longitude on the far axes, the legend beside the map."""
    from matplotlib.lines import Line2D

    from mavplan.figures.map import draw_rally, draw_world, legend, map_axes, save

    title = f"{scenario.name}: flown track ({doc['track_source'].split(' ')[0]}), " \
            f"{'pass' if doc['ok'] else 'FAIL'}"
    fig, ax = map_axes(title, world, scenario)
    margin = doc.get("tracking_margin_m") or 0.0
    grown = f"grown by wingspan {doc['wingspan_m']:g} m + margin {margin:g} m" if margin else None
    handles = draw_world(ax, world, grown_label=grown)
    planned = np.asarray(doc["planned_path_xy"], float)
    if doc["track"]:
        lat = np.array([r[1] for r in doc["track"]])
        lon = np.array([r[2] for r in doc["track"]])
        xy = np.asarray(scenario.frame.to_local(lat, lon), float).reshape(-1, 2)
        ax.plot(xy[:, 0], xy[:, 1], "-", color="tab:orange", lw=2.5, alpha=0.8, zorder=3)
        handles.append(Line2D([], [], color="tab:orange", lw=2.5, label=f"flown track, {doc['distance_m']:.0f} m"))
    if len(planned):
        ax.plot(planned[:, 0], planned[:, 1], "--", color="tab:blue", lw=1.0, zorder=4)
        ax.plot(planned[:1, 0], planned[:1, 1], "o", color="tab:blue", ms=5, zorder=4)
        handles += [Line2D([], [], color="tab:blue", lw=1.0, ls="--", label="planned path"),
                    Line2D([], [], color="tab:blue", lw=0, marker="o", ms=5, label="take-off")]
    c = doc.get("closest_approach")
    if c:
        ax.plot([c["x"]], [c["y"]], "kx", ms=8, zorder=6)
        handles.append(Line2D([], [], color="black", lw=0, marker="x", ms=8,
                              label=textwrap.fill(f"closest approach {c['distance_m']:.2f} m, to {c['obstacle']}",
                                                  width=44, subsequent_indent="  ")))
    at = doc.get("max_cross_track_at")
    if at:
        ax.plot([at["x"]], [at["y"]], "D", color="tab:purple", ms=5, zorder=6)
        handles.append(Line2D([], [], color="tab:purple", lw=0, marker="D", ms=5,
                              label=f"largest cross-track error {doc['max_cross_track_m']:.2f} m"))
    handles += draw_rally(ax, scenario)
    legend(ax, handles)
    save(fig, target, layout=False)


__all__ = ["build_report", "write_report", "track_geojson", "closest_approaches", "cross_track", "flight_figure"]
