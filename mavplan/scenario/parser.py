"""The scenario schema: a parsed YAML/JSON document turned into a Scenario, each problem one
ScenarioError that names the file, the field and what is wrong. Geometry that needs the world
model (obstacles outside the area, starts inside grown obstacles) is checked in
mavplan.world.checks."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from shapely.geometry import Point, Polygon

from mavplan.errors import ScenarioError, check_readable_file
from mavplan.frame import GeoPoint, LocalFrame
from mavplan.humanize import number
from mavplan.scenario.documents import read_document
from mavplan.scenario.fields import PointBudget, join, short, type_name
from mavplan.scenario.geojson import GeoJsonReader
from mavplan.scenario.model import (AUTOPILOTS, DEFAULT_LEVEL_HEIGHT_M, ENDS, MAX_ACCEPTANCE_RADIUS_M, MAX_ALTITUDE_M, MAX_AREA_REACH_M, MAX_HOLD_S, MAX_LOITER_RADIUS_M, MAX_OBSTACLES, MAX_PATH_CHARS, MAX_QUERIES, MAX_RADIUS_M, MAX_SPEED_MS, MAX_WINGSPAN_M, MISSION_KEYS, OBSTACLE_KEYS, ORIGIN_ALT_RANGE_M, QUERY_KEYS, REQUIRED_TOP, TOP_KEYS, VEHICLE_DEFAULTS, VEHICLE_KEYS, YAW_MODES, CircleObstacle, MissionSettings, Obstacle, PolygonObstacle, Query, Scenario, Vehicle)
from mavplan.scenario.rings import polygon_ring
from mavplan.scenario.surveys import parse_surveys
from mavplan.scenario.vehicles import MAX_BANK_RANGE_DEG, VEHICLE_TYPES


def required_keys(top: dict) -> tuple[str, ...]:
    """The top-level keys a document must have: a scenario with surveys needs no queries."""
    return tuple(k for k in REQUIRED_TOP if not (k == "queries" and "surveys" in top))


class Parser:
    """Turns a parsed document into a Scenario, raising ScenarioError with precise field paths."""

    def __init__(self, label: str, base_dir: Path):
        self.label = label
        self.base_dir = base_dir
        self.frame: LocalFrame | None = None
        self.budget = PointBudget(label)

    def fail(self, fld: str, problem: str) -> None:
        raise ScenarioError(self.label, fld, problem)

    # --- primitives
    def mapping(self, value: Any, fld: str) -> dict:
        if not isinstance(value, dict):
            self.fail(fld, f"expected a mapping, got {type_name(value)}")
        return value

    def keys(self, value: dict, fld: str, allowed: set[str], required: tuple[str, ...] = ()) -> None:
        for key in value:
            if key not in allowed:
                self.fail(join(fld, str(key)), f"unknown key (allowed: {', '.join(sorted(allowed))})")
        for key in required:
            if key not in value:
                self.fail(join(fld, key), "missing required key")

    def number(self, value: Any, fld: str, positive: bool = False, lo: float | None = None,
               hi: float | None = None, why: str = "") -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(fld, f"expected a number, got {type_name(value)}")
        out = float(value)
        if not math.isfinite(out):
            self.fail(fld, f"must be finite, got {number(value)}")
        if positive and out <= 0:
            self.fail(fld, f"must be positive, got {number(value)}")
        if lo is not None and hi is not None and not lo <= out <= hi:
            self.fail(fld, f"must be between {number(lo)} and {number(hi)}{why}, got {number(value)}")
        if lo is not None and hi is None and out < lo:
            self.fail(fld, f"must be at least {number(lo)}{why}, got {number(value)}")
        if hi is not None and lo is None and out > hi:
            self.fail(fld, f"must be at most {number(hi)}{why}, got {number(value)}")
        return out

    def geo(self, value: dict, fld: str, alt: bool = False) -> GeoPoint:
        allowed = {"lat", "lon", "alt"}
        self.keys(value, fld, allowed, ("lat", "lon"))
        lat = self.number(value["lat"], join(fld, "lat"), lo=-90.0, hi=90.0)
        lon = self.number(value["lon"], join(fld, "lon"), lo=-180.0, hi=180.0)
        lo, hi = ORIGIN_ALT_RANGE_M if alt else (-MAX_ALTITUDE_M, MAX_ALTITUDE_M)
        why = " m (the ground at home, on Earth)" if alt else " m"
        height = self.number(value["alt"], join(fld, "alt"), lo=lo, hi=hi, why=why) if "alt" in value else 0.0
        return GeoPoint(lat, lon, height)

    def point(self, value: Any, fld: str) -> tuple[float, float]:
        """A local [x, y] pair or a geodetic {lat, lon} mapping -> local metres."""
        self.budget.take(fld)
        if isinstance(value, dict):
            g = self.geo(value, fld)
            assert self.frame is not None
            xy = self.frame.to_local(g.lat, g.lon)
            return float(xy[0]), float(xy[1])
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            self.fail(fld, f"expected a point [x, y] in metres or {{lat: .., lon: ..}}, got {short(value)}")
        return (self.number(value[0], f"{fld}[0]"), self.number(value[1], f"{fld}[1]"))

    def ring(self, value: Any, fld: str) -> np.ndarray:
        if not isinstance(value, (list, tuple)):
            self.fail(fld, f"expected a list of points, got {type_name(value)}")
        return polygon_ring([self.point(p, f"{fld}[{i}]") for i, p in enumerate(value)], fld, self.fail)

    # --- sections
    def scenario(self, doc: Any, default_name: str) -> Scenario:
        if doc is None:
            self.fail("", "file is empty")
        top = self.mapping(doc, "(top level)")
        self.keys(top, "", TOP_KEYS, required_keys(top))
        name = top.get("name", default_name)
        if not isinstance(name, str) or not name.strip():
            self.fail("name", f"expected a non-empty string, got {short(name)}")
        origin = self.geo(self.mapping(top["origin"], "origin"), "origin", alt=True)
        self.frame = LocalFrame(origin)
        area = self.ring(top["area"], "area")
        reach = float(np.hypot(area[:, 0], area[:, 1]).max())
        if reach > MAX_AREA_REACH_M:
            self.fail("origin", f"the area reaches {number(reach / 1000, digits=3)} km from the origin; put the origin within "
                                f"{MAX_AREA_REACH_M / 1000:g} km of the area, where the local frame keeps distances "
                                f"exact (latitude and longitude swapped?)")
        vehicle = self.vehicle(top["vehicle"])
        self.vehicle_value = vehicle
        obstacles = self.obstacles(top.get("obstacles", []) or [], Polygon(area))
        queries = self.queries(top["queries"]) if "queries" in top else []
        planners = self.planner_params(top.get("planners", {}) or {})
        rally = self.points_list(top.get("rally", []) or [], "rally")
        mission = self.mission_settings(top.get("mission", {}) or {}, "mission", vehicle)
        fleet, separation = self.fleet(top, vehicle, len(queries))
        surveys = self.surveys(top, Polygon(area), vehicle)
        return Scenario(name=name, file=self.label, origin=origin, frame=self.frame, area=area,
                        vehicle=vehicle, obstacles=tuple(obstacles), queries=tuple(queries),
                        planners=planners, rally=tuple(rally), mission=mission, fleet=fleet, separation=separation,
                        surveys=surveys)

    def surveys(self, top: dict, area: Polygon, vehicle: Vehicle) -> tuple:
        """The ``surveys:`` section (mavplan.scenario.surveys), or none."""
        if "surveys" not in top:
            return ()
        return parse_surveys(self, top["surveys"], area, vehicle)

    def fleet(self, top: dict, vehicle: Vehicle, n_queries: int):
        """``fleet:`` and ``separation:`` (mavplan.scenario.fleet); a separation needs a fleet."""
        from mavplan.scenario.fleet import parse_fleet, parse_separation

        if "fleet" not in top:
            if "separation" in top:
                self.fail("separation", "only a fleet keeps a separation: add fleet: (the vehicles and their queries)")
            return (), None
        fleet = parse_fleet(self, top["fleet"], vehicle, n_queries)
        return fleet, parse_separation(self, top.get("separation", {}) or {})

    def vehicle(self, value: Any, fld: str = "vehicle", inherit: Vehicle | None = None) -> Vehicle:
        """The ``vehicle`` mapping; with ``inherit``, a fleet member's overrides of it (``fld``
        names the member, whose mapping the caller has checked for unknown keys)."""
        v = self.mapping(value, fld)
        if inherit is None:
            self.keys(v, fld, VEHICLE_KEYS, ("wingspan",))
        base = VEHICLE_DEFAULTS if inherit is None else {k: getattr(inherit, k) for k in VEHICLE_KEYS}
        merged = {**base, **v}
        wingspan = self.number(merged["wingspan"], f"{fld}.wingspan", positive=True, hi=MAX_WINGSPAN_M, why=" m")
        altitude = self.number(merged["altitude"], f"{fld}.altitude", positive=True)
        if altitude >= MAX_ALTITUDE_M:
            self.fail(f"{fld}.altitude", f"must be below {number(MAX_ALTITUDE_M)} m (ArduPilot refuses mission "
                                         f"items from there up), got {number(altitude)}")
        speed = self.number(merged["speed"], f"{fld}.speed", positive=True, hi=MAX_SPEED_MS, why=" m/s")
        autopilot = merged["autopilot"]
        if autopilot not in AUTOPILOTS:
            self.fail(f"{fld}.autopilot", f"expected one of {', '.join(AUTOPILOTS)}, got {short(autopilot)}")
        kind = merged["type"]
        if kind not in VEHICLE_TYPES:
            self.fail(f"{fld}.type", f"expected one of {', '.join(VEHICLE_TYPES)}, got {short(kind)}")
        lo, hi = MAX_BANK_RANGE_DEG
        bank = self.number(merged["max_bank_deg"], f"{fld}.max_bank_deg", lo=lo, hi=hi, why=" degrees")
        clearance = self.number(merged["vertical_clearance"], f"{fld}.vertical_clearance", lo=0.0,
                                hi=MAX_ALTITUDE_M, why=" m")
        typed = "type" in v or (inherit is not None and inherit.typed)
        return Vehicle(wingspan, altitude, speed, autopilot, kind, bank, clearance, typed=typed)

    def mission_settings(self, value: Any, fld: str, vehicle: Vehicle, keys: set[str] | None = None,
                         m: dict | None = None) -> MissionSettings:
        """The mission keys of a mapping (the ``mission:`` section, or a query's own), checked
        against what the vehicle can fly."""
        if m is None:
            m = self.mapping(value, fld)
            self.keys(m, fld, MISSION_KEYS)
        out: dict[str, Any] = {}
        if "speed" in m:
            out["speed"] = self.number(m["speed"], join(fld, "speed"), positive=True, hi=MAX_SPEED_MS, why=" m/s")
        if "acceptance_radius" in m:
            out["acceptance_radius"] = self.number(m["acceptance_radius"], join(fld, "acceptance_radius"), lo=0.0,
                                                   hi=MAX_ACCEPTANCE_RADIUS_M, why=" m (ArduPilot keeps whole metres "
                                                                                  "up to 255)")
        if "hold" in m:
            out["hold"] = self.number(m["hold"], join(fld, "hold"), lo=0.0, hi=MAX_HOLD_S,
                                      why=" s (ArduPilot keeps whole seconds up to 65535)")
            if out["hold"] > 0 and vehicle.is_plane:
                self.fail(join(fld, "hold"), f"a {vehicle.type} cannot hold at a waypoint (it cannot hover in "
                                              "cruise flight); leave hold out or set it to 0")
        if "yaw" in m:
            yaw = m["yaw"]
            if isinstance(yaw, str):
                if yaw not in YAW_MODES:
                    self.fail(join(fld, "yaw"), f"expected {' or '.join(YAW_MODES)} or a heading in degrees, "
                                                 f"got {short(yaw)}")
                out["yaw"] = yaw
            else:
                heading = self.number(yaw, join(fld, "yaw"), lo=0.0, hi=360.0, why=" degrees")
                if vehicle.is_plane:
                    self.fail(join(fld, "yaw"), f"a {vehicle.type} points along its track in cruise flight: a fixed "
                                                 "heading cannot be flown; use auto")
                out["yaw"] = heading % 360.0
        if "end" in m:
            end = m["end"]
            if end not in ENDS:
                self.fail(join(fld, "end"), f"expected one of {', '.join(ENDS)}, got {short(end)}")
            if end == "none" and vehicle.is_plane:
                self.fail(join(fld, "end"), f"a {vehicle.type} cannot stop at its last waypoint (ArduPlane returns "
                                             "home when a mission ends); use loiter, land or rtl")
            out["end"] = end
        if "loiter_radius" in m:
            out["loiter_radius"] = self.number(m["loiter_radius"], join(fld, "loiter_radius"), lo=0.0,
                                               hi=MAX_LOITER_RADIUS_M, why=" m")
        return MissionSettings(**out)

    def obstacles(self, value: Any, area: Polygon) -> list[Obstacle]:
        if not isinstance(value, list):
            self.fail("obstacles", f"expected a list, got {type_name(value)}")
        if len(value) > MAX_OBSTACLES:
            self.fail("obstacles", f"{len(value):,} obstacles, more than the {MAX_OBSTACLES:,} a scenario may have")
        out: list[Obstacle] = []
        for i, item in enumerate(value):
            fld = f"obstacles[{i}]"
            m = self.mapping(item, fld)
            kinds = [k for k in ("circle", "polygon", "geojson") if k in m]
            self.keys(m, fld, OBSTACLE_KEYS)
            if len(kinds) != 1:
                self.fail(fld, "expected exactly one of circle, polygon, geojson")
            kind = kinds[0]
            height = self.height(m["height_m"], f"{fld}.height_m") if "height_m" in m else None
            if "level_height_m" in m and kind != "geojson":
                self.fail(f"{fld}.level_height_m", "only a geojson entry takes level_height_m (the height of one "
                                                   "building:levels level)")
            if kind == "circle":
                c = self.mapping(m["circle"], f"{fld}.circle")
                self.keys(c, f"{fld}.circle", {"center", "radius"}, ("center", "radius"))
                center = self.point(c["center"], f"{fld}.circle.center")
                radius = self.number(c["radius"], f"{fld}.circle.radius", positive=True, hi=MAX_RADIUS_M, why=" m")
                new: list[Obstacle] = [CircleObstacle(center, radius, f"{fld}.circle", height)]
            elif kind == "polygon":
                new = [PolygonObstacle(self.ring(m["polygon"], f"{fld}.polygon"), f"{fld}.polygon", height)]
            else:
                level = (self.number(m["level_height_m"], f"{fld}.level_height_m", positive=True, hi=1_000.0, why=" m")
                         if "level_height_m" in m else DEFAULT_LEVEL_HEIGHT_M)
                new = self.geojson(m["geojson"], f"{fld}.geojson", height, level)
            for ob in new:
                # Circles exactly (an inscribed polygon can miss a circle that just reaches in).
                outside = (area.distance(Point(ob.center)) > ob.radius if isinstance(ob, CircleObstacle)
                           else not ob.polygon().intersects(area))
                if outside:
                    self.fail(ob.source, "obstacle lies wholly outside the area")
            out.extend(new)
            if len(out) > MAX_OBSTACLES:
                self.fail(fld, f"more than {MAX_OBSTACLES:,} obstacles in the scenario (GeoJSON features "
                               "included), more than a scenario may have")
        return out

    def height(self, value: Any, fld: str) -> float:
        return self.number(value, fld, positive=True, hi=MAX_ALTITUDE_M, why=" m")

    def geojson(self, value: Any, fld: str, height: float | None = None,
                level_height: float = DEFAULT_LEVEL_HEIGHT_M) -> list[Obstacle]:
        if not isinstance(value, str) or not value:
            self.fail(fld, f"expected a file path, got {short(value)}")
        if len(value) > MAX_PATH_CHARS:
            self.fail(fld, f"a path of {len(value):,} characters, more than the {MAX_PATH_CHARS} a path may have")
        path = Path(value) if Path(value).is_absolute() else self.base_dir / value
        try:
            check_readable_file(path, str(path), ScenarioError, "geojson")
        except ScenarioError as exc:  # the scenario's field is what the user has to fix
            self.fail(fld, f"{path}: {exc.problem}")
        doc = read_document(path, str(path), "geojson")
        found = GeoJsonReader(str(path), self.frame, self.budget, level_height).obstacles(doc)  # type: ignore[arg-type]
        # Later messages about these obstacles are reported against the scenario file: name the GeoJSON too.
        return [replace(ob, source=f"{fld} ({value}) {ob.source}", height=ob.height if ob.height is not None
                        else height) for ob in found]

    def queries(self, value: Any) -> list[Query]:
        if not isinstance(value, list) or not value:
            self.fail("queries", f"expected a non-empty list of {{start, goal}}, got {short(value)}")
        if len(value) > MAX_QUERIES:
            self.fail("queries", f"{len(value):,} queries, more than the {MAX_QUERIES:,} a scenario may have")
        out = []
        for i, item in enumerate(value):
            fld = f"queries[{i}]"
            q = self.mapping(item, fld)
            self.keys(q, fld, QUERY_KEYS, ("start", "goal"))
            start, goal = self.point(q["start"], f"{fld}.start"), self.point(q["goal"], f"{fld}.goal")
            if math.dist(start, goal) < 1e-6:
                self.fail(fld, "start and goal are the same point: there is nothing to plan")
            out.append(Query(start, goal, self.query_altitude(q, fld),
                             self.mission_settings(None, fld, self.vehicle_value, m=q)))
        return out

    def query_altitude(self, q: dict, fld: str) -> float | None:
        """A query's cruise altitude: ``alt`` on the query, its start or its goal (m above home);
        where more than one is given they must agree."""
        given = [(f"{fld}.alt", q["alt"])] if "alt" in q else []
        for end in ("start", "goal"):
            if isinstance(q[end], dict) and "alt" in q[end]:
                given.append((f"{fld}.{end}.alt", q[end]["alt"]))
        values = []
        for where, value in given:
            alt = self.number(value, where, positive=True, hi=MAX_ALTITUDE_M - 1e-9,
                              why=" m above home (ArduPilot refuses items from 83 km up)")
            values.append((where, alt))
        if len({v for _, v in values}) > 1:
            (w1, a1), (w2, a2) = next((a, b) for a in values for b in values if a[1] != b[1])
            self.fail(fld, f"{w1} ({number(a1)} m) and {w2} ({number(a2)} m) differ: a query flies at one altitude")
        return values[0][1] if values else None

    def planner_params(self, value: Any) -> dict[str, dict[str, Any]]:
        m = self.mapping(value, "planners")
        out = {}
        for name, params in m.items():
            p = self.mapping(params if params is not None else {}, f"planners.{name}")
            out[str(name)] = dict(p)
        return out

    def points_list(self, value: Any, fld: str) -> list[tuple[float, float]]:
        if not isinstance(value, list):
            self.fail(fld, f"expected a list of points, got {type_name(value)}")
        return [self.point(p, f"{fld}[{i}]") for i, p in enumerate(value)]
