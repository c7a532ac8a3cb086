"""GeoJSON (RFC 7946) view of a mission: path, waypoints, obstacles, fence and rally points.

For looking at a plan on a map (geojson.io, QGIS, kepler.gl): positions are [lon, lat]
(RFC 7946 section 3.1.1), polygon exterior rings run counterclockwise and are closed
(section 3.1.6). GeoJSON has no circles, so circular obstacles and fences are drawn as
72-gons with their centre and radius kept in the properties.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

from mavplan.formats.base import geodesic_circle
from mavplan.mission.fence_items import fence_shapes
from mavplan.dialect import command_name
from mavplan.mission.model import LOCATION_COMMANDS, MAV, Mission, is_global
from mavplan.scenario.model import CircleObstacle, Scenario

KINDS = {MAV.MAV_CMD_NAV_TAKEOFF: "takeoff", MAV.MAV_CMD_NAV_WAYPOINT: "waypoint", MAV.MAV_CMD_NAV_LAND: "land"}


def _ring(latlon: list[tuple[float, float]]) -> list[list[float]]:
    """A closed counterclockwise [lon, lat] ring."""
    poly = orient(Polygon([(lon, lat) for lat, lon in latlon]), sign=1.0)
    return [[float(x), float(y)] for x, y in poly.exterior.coords]


def _feature(geometry: dict[str, Any], **props: Any) -> dict[str, Any]:
    return {"type": "Feature", "geometry": geometry, "properties": props}


def path_latlon(mission: Mission, scenario: Scenario | None, path_xy: np.ndarray | None) -> list[tuple[float, float]]:
    """The flown path: the smoothed path if given, else the mission's located items."""
    if scenario is not None and path_xy is not None and len(path_xy):
        lat, lon = scenario.frame.to_geodetic(np.asarray(path_xy, float).reshape(-1, 2))
        return [(float(a), float(b)) for a, b in zip(np.atleast_1d(lat), np.atleast_1d(lon))]
    return [(it.x, it.y) for it in mission.planned_items() if it.command in LOCATION_COMMANDS and is_global(it.frame)]


def obstacle_rings(scenario: Scenario) -> list[tuple[str, list[tuple[float, float]], dict[str, Any]]]:
    """Raw obstacles as (source, (lat, lon) ring, extra properties)."""
    out = []
    for ob in scenario.obstacles:
        if isinstance(ob, CircleObstacle):
            lat, lon = scenario.frame.to_geodetic(np.asarray(ob.center, float))
            ring = geodesic_circle(float(lat), float(lon), ob.radius)
            out.append((ob.source, ring, {"shape": "circle", "center": [float(lon), float(lat)], "radius_m": ob.radius}))
        else:
            lat, lon = scenario.frame.to_geodetic(np.asarray(ob.points, float))
            out.append((ob.source, list(zip(map(float, lat), map(float, lon))), {"shape": "polygon"}))
    return out


@dataclass
class _Obstacles:
    """The obstacles' features of the last scenario, and the same dumped as lines: `plan` writes
    a file per query and planner of one scenario, and projecting every outline again was most
    of a file's cost, dumping them most of what remained (on a map of 150 obstacles)."""

    scenario: Scenario | None = None
    features: list[dict[str, Any]] = field(default_factory=list)
    lines: list[str] | None = None  # dumped when a file is first written


_last_obstacles = _Obstacles()


def _obstacles_of(scenario: Scenario) -> _Obstacles:
    global _last_obstacles
    if _last_obstacles.scenario is not scenario:
        _last_obstacles = _Obstacles(scenario, [_feature({"type": "Polygon", "coordinates": [_ring(ring)]},
                                                         kind="obstacle", source=source, **extra)
                                                for source, ring, extra in obstacle_rings(scenario)])
    return _last_obstacles


def _obstacle_features(scenario: Scenario) -> list[dict[str, Any]]:
    return [dict(f) for f in _obstacles_of(scenario).features]  # copies: a caller may edit its document


def _obstacle_lines(scenario: Scenario) -> list[str]:
    cache = _obstacles_of(scenario)
    if cache.lines is None:
        cache.lines = [_dumps(f) for f in cache.features]
    return cache.lines


def _features(mission: Mission, scenario: Scenario | None,
              path_xy: np.ndarray | None) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The features before the obstacles' (path, home, items) and after them (fence, rally)."""
    before: list[dict[str, Any]] = []
    line = path_latlon(mission, scenario, path_xy)
    if len(line) >= 2:
        before.append(_feature({"type": "LineString", "coordinates": [[lon, lat] for lat, lon in line]},
                               kind="path", name="planned path"))
    before.append(_feature({"type": "Point", "coordinates": [mission.home.lon, mission.home.lat]},
                           kind="home", alt_amsl_m=mission.home.alt))
    for it in mission.planned_items():
        if it.command in LOCATION_COMMANDS and is_global(it.frame):
            before.append(_feature({"type": "Point", "coordinates": [it.y, it.x]},
                                   kind=KINDS.get(it.command, "item"), seq=it.seq, command=it.command,
                                   command_name=command_name(it.command), frame=it.frame, alt_m=it.z))
    after: list[dict[str, Any]] = []
    for shape in fence_shapes(mission.fence):
        if shape.kind == "polygon":
            after.append(_feature({"type": "Polygon", "coordinates": [_ring(list(shape.points))]}, kind="fence",
                                  shape="polygon", inclusion=shape.inclusion, first_seq=shape.first_seq))
        else:
            assert shape.center is not None and shape.radius is not None
            ring = geodesic_circle(shape.center[0], shape.center[1], shape.radius)
            after.append(_feature({"type": "Polygon", "coordinates": [_ring(ring)]}, kind="fence", shape="circle",
                                  inclusion=shape.inclusion, center=[shape.center[1], shape.center[0]],
                                  radius_m=shape.radius, first_seq=shape.first_seq))
    for it in mission.rally:
        after.append(_feature({"type": "Point", "coordinates": [it.y, it.x]}, kind="rally", seq=it.seq, alt_m=it.z))
    return before, after


def _properties(mission: Mission, scenario: Scenario | None) -> dict[str, Any]:
    return {"autopilot": mission.autopilot, "name": scenario.name if scenario else None}


def _clean(value: Any) -> Any:
    """NaN/inf are not JSON: write them as null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return value


def _dumps(value: Any) -> str:
    """Compact JSON from the C encoder (an indented dump takes json's pure-Python path, 20 times
    slower on a map of many obstacles); NaN and inf become null."""
    try:
        return json.dumps(value, allow_nan=False)
    except ValueError:
        return json.dumps(_clean(value), allow_nan=False)


def dumps_geojson(mission: Mission, scenario: Scenario | None = None, path_xy: np.ndarray | None = None) -> str:
    """One feature per line: small, quick to write, and still easy to read and diff."""
    before, after = _features(mission, scenario, path_xy)
    head = _dumps({"type": "FeatureCollection", "properties": _properties(mission, scenario)})[:-1]
    lines = [_dumps(f) for f in before] + (_obstacle_lines(scenario) if scenario is not None else []) + \
        [_dumps(f) for f in after]
    body = ",\n".join(lines)
    return f'{head}, "features": [\n{body}\n]}}\n'


__all__ = ["dumps_geojson", "path_latlon", "obstacle_rings"]
