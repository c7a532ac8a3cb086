"""Scenario files: load YAML/JSON (and the GeoJSON files they name) into a validated Scenario.

Every problem becomes a :class:`ScenarioError` naming the file, the field and what is wrong.
Geometry that needs the world model (obstacles outside the area, starts inside inflated
obstacles) is checked in :mod:`mavplan.world`.

Coordinates are local metres ``[x, y]`` (x east, y north of ``origin``) or geodetic
``{lat: .., lon: ..}`` mappings; everything is converted to local metres here, once.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from shapely.geometry import Point, Polygon
from shapely.validation import explain_validity

from mavplan.errors import ScenarioError, check_readable_file, read_text_file
from mavplan.frame import GeoPoint, LocalFrame
from mavplan.humanize import number, short_repr
from mavplan.vehicles import (DEFAULT_MAX_BANK_DEG, DEFAULT_VERTICAL_CLEARANCE_M, DEFAULT_VEHICLE_TYPE,
                              MAX_BANK_RANGE_DEG, VEHICLE_TYPES, flies_as_plane, turn_radius)

AUTOPILOTS = ("ardupilot", "px4")
TOP_KEYS = {"name", "origin", "area", "vehicle", "obstacles", "queries", "planners", "rally", "mission"}
REQUIRED_TOP = ("origin", "area", "vehicle", "queries")
VEHICLE_DEFAULTS = {"altitude": 20.0, "speed": 5.0, "autopilot": "ardupilot", "type": DEFAULT_VEHICLE_TYPE,
                    "max_bank_deg": DEFAULT_MAX_BANK_DEG, "vertical_clearance": DEFAULT_VERTICAL_CLEARANCE_M}
VEHICLE_KEYS = {"wingspan", "altitude", "speed", "autopilot", "type", "max_bank_deg", "vertical_clearance"}
# How a mission ends (as mavplan.mission.ENDS) and the yaw modes a mission may ask for.
ENDS = ("rtl", "land", "loiter", "none")
YAW_MODES = ("auto", "path")
# Per-waypoint settings a scenario's `mission:` section or a query may give.
MISSION_KEYS = {"speed", "acceptance_radius", "hold", "yaw", "end", "loiter_radius"}
QUERY_KEYS = {"start", "goal", "alt"} | MISSION_KEYS
# ArduPilot stores a waypoint's hold time as a uint16 of seconds and its acceptance radius as a
# uint8 of metres (AP_Mission::mavlink_int_to_mission_cmd; see mavplan.mavlink.storage).
MAX_HOLD_S = 65_535.0
MAX_ACCEPTANCE_RADIUS_M = 255.0
MAX_LOITER_RADIUS_M = 10_000.0
# OpenStreetMap's building:levels times this is a building's height where it gives no height.
DEFAULT_LEVEL_HEIGHT_M = 3.0
OBSTACLE_KEYS = {"circle", "polygon", "geojson", "name", "height_m", "level_height_m"}
DEFAULT_SCENARIO = "paper.yaml"
# The azimuthal equidistant frame keeps distances from the origin exact; across, its scale
# error grows as (r/R)^2/6: 4e-5 at 100 km, 0.1 mm on a 2 m wingspan.
MAX_AREA_REACH_M = 100_000.0
# Bounds on what one scenario may hold, so that no file (a YAML alias repeated a million
# times costs a few bytes each) makes the world model exhaust memory or time: every
# coordinate of the area, obstacles (GeoJSON included), queries and rally points counts.
MAX_POINTS = 1_000_000
MAX_OBSTACLES = 100_000
MAX_QUERIES = 10_000
MAX_PATH_CHARS = 4096  # PATH_MAX on Linux
# Vehicle and altitude bounds: what goes into a MAVLink field must be something the field and
# the autopilots accept (mission.check_item checks the items themselves).
# ArduPilot refuses a mission item with |z| >= LOCATION_ALT_MAX_M = 83000 m
# (AP_Mission::mavlink_int_to_mission_cmd: MAV_MISSION_INVALID_PARAM7; the Location's alt is
# a 24-bit field of centimetres, libraries/AP_Common/Location.h).
MAX_ALTITUDE_M = 83_000.0
# origin.alt is the ground at home: on Earth, between the Dead Sea shore and Everest, with room.
ORIGIN_ALT_RANGE_M = (-1_000.0, 10_000.0)
# Far above any drone; DO_CHANGE_SPEED's float field takes anything, so this is mavplan's bound.
MAX_SPEED_MS = 100.0
# Above this, a speed is beyond ArduCopter's WPNAV_SPEED range (@Range 20 2000 cm/s,
# libraries/AC_WPNav/AC_WPNav.cpp): a warning, the vehicle may fly slower.
FAST_SPEED_MS = 20.0
# Above this height over home, a warning: 120 m is the usual legal limit for small drones
# (EU open category, UK; the US limit is 400 ft, 122 m).
LEGAL_HEIGHT_M = 120.0
MAX_WINGSPAN_M = 1_000.0  # the inflation distance; beyond this no area is left to plan in
MAX_RADIUS_M = 2 * MAX_AREA_REACH_M  # a larger circle covers every area there can be


@dataclass(frozen=True)
class Vehicle:
    wingspan: float  # m; obstacles and the area boundary are inflated by this much
    altitude: float  # m above home
    speed: float  # m/s cruise
    autopilot: str  # "ardupilot" | "px4"
    type: str = DEFAULT_VEHICLE_TYPE  # "multicopter" | "plane" | "vtol" (mavplan.vehicles)
    max_bank_deg: float = DEFAULT_MAX_BANK_DEG  # bank limit of a plane's turns
    # An obstacle whose top is at least this far below the flight altitude does not block.
    vertical_clearance: float = DEFAULT_VERTICAL_CLEARANCE_M
    typed: bool = field(default=False, compare=False)  # whether the file gave the type (`mavplan fly`)

    @property
    def is_plane(self) -> bool:
        """Whether it cruises on a wing (plane or VTOL): turn arcs, no stops at corners."""
        return flies_as_plane(self.type)

    def turn_radius(self, speed: float | None = None) -> float | None:
        """The tightest turn a plane or VTOL flies at ``speed`` (default: its cruise speed);
        None for a multicopter, which stops at corners instead."""
        return turn_radius(self.speed if speed is None else speed, self.max_bank_deg) if self.is_plane else None


@dataclass(frozen=True)
class CircleObstacle:
    center: tuple[float, float]  # local m
    radius: float  # m
    source: str  # field path, for messages
    height: float | None = None  # m above the ground at home; None: as high as anything flies

    def polygon(self, segments: int = 64) -> Polygon:
        """An inscribed polygon of the raw circle (for drawing and coarse tests only)."""
        t = np.linspace(0.0, 2 * math.pi, segments, endpoint=False)
        return Polygon(np.c_[self.center[0] + self.radius * np.cos(t), self.center[1] + self.radius * np.sin(t)])


@dataclass(frozen=True)
class PolygonObstacle:
    points: np.ndarray  # (N, 2) local m, no repeated closing point
    source: str
    height: float | None = None  # m above the ground at home; None: as high as anything flies

    def polygon(self) -> Polygon:
        return Polygon(self.points)


Obstacle = CircleObstacle | PolygonObstacle


@dataclass(frozen=True)
class MissionSettings:
    """How the mission flies a query, each field None where not given (the scenario's
    ``mission:`` section, then the command line, then the vehicle's defaults fill it in:
    mavplan.legs)."""

    speed: float | None = None  # m/s; a DO_CHANGE_SPEED where it changes
    acceptance_radius: float | None = None  # m, NAV_WAYPOINT param2 (0: the autopilot's default)
    hold: float | None = None  # s at each waypoint, NAV_WAYPOINT param1
    yaw: str | float | None = None  # "auto", "path" or a heading in degrees (0 north, clockwise)
    end: str | None = None  # "rtl" | "land" | "loiter" | "none"
    loiter_radius: float | None = None  # m, for end "loiter" (0: the autopilot's default)


@dataclass(frozen=True)
class Query:
    start: tuple[float, float]
    goal: tuple[float, float]
    alt: float | None = None  # m above home: this query's cruise altitude (None: vehicle.altitude)
    mission: MissionSettings = field(default_factory=MissionSettings)


@dataclass(frozen=True)
class Scenario:
    name: str
    file: str  # what messages call this scenario (a path, or "<builtin>/paper.yaml")
    origin: GeoPoint
    frame: LocalFrame = field(repr=False)
    area: np.ndarray = field(repr=False)  # (N, 2) local m
    vehicle: Vehicle = field(default=None)  # type: ignore[assignment]
    obstacles: tuple[Obstacle, ...] = ()
    queries: tuple[Query, ...] = ()
    planners: dict[str, dict[str, Any]] = field(default_factory=dict)
    rally: tuple[tuple[float, float], ...] = ()
    mission: MissionSettings = field(default_factory=MissionSettings)

    @property
    def area_polygon(self) -> Polygon:
        return Polygon(self.area)

    def cruise_altitude(self, query: int | None) -> float:
        """The altitude (m above home) that query flies at: its own ``alt``, else the vehicle's."""
        if query is None or self.queries[query].alt is None:
            return self.vehicle.altitude
        return float(self.queries[query].alt)  # type: ignore[arg-type]


# --------------------------------------------------------------------------- reading files


def builtin_scenario_path(name: str = DEFAULT_SCENARIO) -> Path:
    """Path of a scenario shipped inside the package (works after a plain pip install)."""
    return Path(str(resources.files("mavplan.missions").joinpath(name)))


class _ScenarioRules:
    """Two YAML 1.2 behaviours users expect, on top of PyYAML's safe loader: ``1e3`` is a
    number (YAML 1.1 requires a dot), and a key given twice in one mapping is an error rather
    than silently keeping the last value."""

    def construct_mapping(self, node, deep=False):
        seen: dict[Any, Any] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)  # type: ignore[attr-defined]
            if isinstance(key, (str, int, float, bool)) and key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r} (first at line {seen[key].line + 1})", key_node.start_mark)
            seen.setdefault(key, key_node.start_mark)
        return super().construct_mapping(node, deep=deep)  # type: ignore[misc]


class _ScenarioLoader(_ScenarioRules, yaml.SafeLoader):
    """The pure-Python loader: its error messages are the more precise ones."""


# libyaml's parser reads a large scenario eight times as fast (7 ms against 55 ms for 150
# obstacles); it caps nesting at 1000 levels, so it cannot overflow the stack either.
_FastScenarioLoader = type("_FastScenarioLoader", (_ScenarioRules, yaml.CSafeLoader), {}) \
    if getattr(yaml, "__with_libyaml__", False) else _ScenarioLoader

for _loader in {_ScenarioLoader, _FastScenarioLoader}:
    _loader.add_implicit_resolver(
        "tag:yaml.org,2002:float",
        re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
        list("-+0123456789"))


def _load_yaml(text: str) -> Any:
    """Parse with libyaml; on an error, parse again in Python for its more precise message."""
    try:
        return yaml.load(text, Loader=_FastScenarioLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError:
        if _FastScenarioLoader is _ScenarioLoader:
            raise
    return yaml.load(text, Loader=_ScenarioLoader)  # noqa: S506 - raises the same error, worded better


def read_document(path: Path, label: str, kind: str = "scenario") -> Any:
    """Parse a YAML or JSON file (JSON is YAML, but JSON files get JSON's error messages),
    read with the size limit of its kind (errors.READ_LIMITS)."""
    text = read_text_file(path, label, ScenarioError, kind=kind)
    try:
        if path.suffix.lower() in (".json", ".geojson"):
            return json.loads(text)
        return _load_yaml(text)
    except RecursionError:
        raise ScenarioError(label, "", "lists or mappings nested too deeply to read") from None
    except json.JSONDecodeError as exc:
        raise ScenarioError(label, f"line {exc.lineno} column {exc.colno}", f"malformed JSON: {exc.msg}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1} column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ScenarioError(label, where, f"malformed YAML: {problem}") from None


def load_scenario(path: str | Path | None = None) -> Scenario:
    """Load and validate a scenario; ``None`` means the built-in paper scenario."""
    if path is None:
        real = builtin_scenario_path()
        label = f"<builtin>/{DEFAULT_SCENARIO}"
    else:
        real = Path(path)
        label = str(path)
    doc = read_document(real, label)
    return _Parser(label, real.parent).scenario(doc, default_name=real.stem)


def parse_scenario(doc: Any, label: str = "<generated>", base_dir: Path | None = None,
                   default_name: str = "generated") -> Scenario:
    """Validate an already-parsed scenario document (e.g. one built in code)."""
    return _Parser(label, base_dir or Path.cwd()).scenario(doc, default_name=default_name)


def scenario_warnings(scenario: Scenario) -> list[str]:
    """Legal but doubtful settings, for the commands to print (one line each)."""
    out = []
    v = scenario.vehicle
    if v.altitude > LEGAL_HEIGHT_M:
        out.append(f"{scenario.file}: vehicle.altitude: {number(v.altitude)} m above home is above "
                   f"{number(LEGAL_HEIGHT_M)} m, the usual legal limit for small drones (EU and UK 120 m, "
                   "US 400 ft): fly it only where that is allowed")
    for i, q in enumerate(scenario.queries):
        if q.alt is not None and q.alt > LEGAL_HEIGHT_M:
            out.append(f"{scenario.file}: queries[{i}].alt: {number(q.alt)} m above home is above "
                       f"{number(LEGAL_HEIGHT_M)} m, the usual legal limit for small drones: fly it only where that "
                       "is allowed (alt is metres above home, like vehicle.altitude)")
    if v.speed > FAST_SPEED_MS and not v.is_plane:
        out.append(f"{scenario.file}: vehicle.speed: {number(v.speed)} m/s is above {number(FAST_SPEED_MS)} m/s, "
                   "the top of ArduCopter's WPNAV_SPEED range: a multicopter may fly the mission slower")
    return out


# --------------------------------------------------------------------------- validation


class _Parser:
    """Turns a parsed document into a Scenario, raising ScenarioError with precise field paths."""

    def __init__(self, label: str, base_dir: Path):
        self.label = label
        self.base_dir = base_dir
        self.frame: LocalFrame | None = None
        self.budget = _PointBudget(label)

    def fail(self, fld: str, problem: str) -> None:
        raise ScenarioError(self.label, fld, problem)

    # --- primitives
    def mapping(self, value: Any, fld: str) -> dict:
        if not isinstance(value, dict):
            self.fail(fld, f"expected a mapping, got {_type_name(value)}")
        return value

    def keys(self, value: dict, fld: str, allowed: set[str], required: tuple[str, ...] = ()) -> None:
        for key in value:
            if key not in allowed:
                self.fail(_join(fld, str(key)), f"unknown key (allowed: {', '.join(sorted(allowed))})")
        for key in required:
            if key not in value:
                self.fail(_join(fld, key), "missing required key")

    def number(self, value: Any, fld: str, positive: bool = False, lo: float | None = None,
               hi: float | None = None, why: str = "") -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(fld, f"expected a number, got {_type_name(value)}")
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
        lat = self.number(value["lat"], _join(fld, "lat"), lo=-90.0, hi=90.0)
        lon = self.number(value["lon"], _join(fld, "lon"), lo=-180.0, hi=180.0)
        lo, hi = ORIGIN_ALT_RANGE_M if alt else (-MAX_ALTITUDE_M, MAX_ALTITUDE_M)
        why = " m (the ground at home, on Earth)" if alt else " m"
        height = self.number(value["alt"], _join(fld, "alt"), lo=lo, hi=hi, why=why) if "alt" in value else 0.0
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
            self.fail(fld, f"expected a point [x, y] in metres or {{lat: .., lon: ..}}, got {_short(value)}")
        return (self.number(value[0], f"{fld}[0]"), self.number(value[1], f"{fld}[1]"))

    def ring(self, value: Any, fld: str) -> np.ndarray:
        if not isinstance(value, (list, tuple)):
            self.fail(fld, f"expected a list of points, got {_type_name(value)}")
        pts = [self.point(p, f"{fld}[{i}]") for i, p in enumerate(value)]
        if len(pts) >= 2 and pts[0] == pts[-1]:
            pts = pts[:-1]  # tolerate an explicitly closed ring
        if len(pts) < 3:
            self.fail(fld, f"a polygon needs at least 3 distinct points, got {len(pts)}")
        arr = np.asarray(pts, float)
        poly = Polygon(arr)
        if np.linalg.matrix_rank(arr - arr.mean(axis=0), tol=1e-9 * max(1.0, float(np.abs(arr).max()))) < 2:
            self.fail(fld, "all its points lie on one line: the polygon has no area")
        if not poly.is_valid:
            self.fail(fld, f"invalid polygon: {explain_validity(poly)}")
        if poly.area <= 0:
            self.fail(fld, "polygon has zero area")
        return arr

    # --- sections
    def scenario(self, doc: Any, default_name: str) -> Scenario:
        if doc is None:
            self.fail("", "file is empty")
        top = self.mapping(doc, "(top level)")
        self.keys(top, "", TOP_KEYS, REQUIRED_TOP)
        name = top.get("name", default_name)
        if not isinstance(name, str) or not name.strip():
            self.fail("name", f"expected a non-empty string, got {_short(name)}")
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
        queries = self.queries(top["queries"])
        planners = self.planner_params(top.get("planners", {}) or {})
        rally = self.points_list(top.get("rally", []) or [], "rally")
        mission = self.mission_settings(top.get("mission", {}) or {}, "mission", vehicle)
        return Scenario(name=name, file=self.label, origin=origin, frame=self.frame, area=area,
                        vehicle=vehicle, obstacles=tuple(obstacles), queries=tuple(queries),
                        planners=planners, rally=tuple(rally), mission=mission)

    def vehicle(self, value: Any) -> Vehicle:
        v = self.mapping(value, "vehicle")
        self.keys(v, "vehicle", VEHICLE_KEYS, ("wingspan",))
        merged = {**VEHICLE_DEFAULTS, **v}
        wingspan = self.number(merged["wingspan"], "vehicle.wingspan", positive=True, hi=MAX_WINGSPAN_M, why=" m")
        altitude = self.number(merged["altitude"], "vehicle.altitude", positive=True)
        if altitude >= MAX_ALTITUDE_M:
            self.fail("vehicle.altitude", f"must be below {number(MAX_ALTITUDE_M)} m (ArduPilot refuses mission "
                                          f"items from there up), got {number(altitude)}")
        speed = self.number(merged["speed"], "vehicle.speed", positive=True, hi=MAX_SPEED_MS, why=" m/s")
        autopilot = merged["autopilot"]
        if autopilot not in AUTOPILOTS:
            self.fail("vehicle.autopilot", f"expected one of {', '.join(AUTOPILOTS)}, got {_short(autopilot)}")
        kind = merged["type"]
        if kind not in VEHICLE_TYPES:
            self.fail("vehicle.type", f"expected one of {', '.join(VEHICLE_TYPES)}, got {_short(kind)}")
        lo, hi = MAX_BANK_RANGE_DEG
        bank = self.number(merged["max_bank_deg"], "vehicle.max_bank_deg", lo=lo, hi=hi, why=" degrees")
        clearance = self.number(merged["vertical_clearance"], "vehicle.vertical_clearance", lo=0.0,
                                hi=MAX_ALTITUDE_M, why=" m")
        return Vehicle(wingspan, altitude, speed, autopilot, kind, bank, clearance, typed="type" in v)

    def mission_settings(self, value: Any, fld: str, vehicle: Vehicle, keys: set[str] | None = None,
                         m: dict | None = None) -> MissionSettings:
        """The mission keys of a mapping (the ``mission:`` section, or a query's own), checked
        against what the vehicle can fly."""
        if m is None:
            m = self.mapping(value, fld)
            self.keys(m, fld, MISSION_KEYS)
        out: dict[str, Any] = {}
        if "speed" in m:
            out["speed"] = self.number(m["speed"], _join(fld, "speed"), positive=True, hi=MAX_SPEED_MS, why=" m/s")
        if "acceptance_radius" in m:
            out["acceptance_radius"] = self.number(m["acceptance_radius"], _join(fld, "acceptance_radius"), lo=0.0,
                                                   hi=MAX_ACCEPTANCE_RADIUS_M, why=" m (ArduPilot keeps whole metres "
                                                                                  "up to 255)")
        if "hold" in m:
            out["hold"] = self.number(m["hold"], _join(fld, "hold"), lo=0.0, hi=MAX_HOLD_S,
                                      why=" s (ArduPilot keeps whole seconds up to 65535)")
            if out["hold"] > 0 and vehicle.is_plane:
                self.fail(_join(fld, "hold"), f"a {vehicle.type} cannot hold at a waypoint (it cannot hover in "
                                              "cruise flight); leave hold out or set it to 0")
        if "yaw" in m:
            yaw = m["yaw"]
            if isinstance(yaw, str):
                if yaw not in YAW_MODES:
                    self.fail(_join(fld, "yaw"), f"expected {' or '.join(YAW_MODES)} or a heading in degrees, "
                                                 f"got {_short(yaw)}")
                out["yaw"] = yaw
            else:
                heading = self.number(yaw, _join(fld, "yaw"), lo=0.0, hi=360.0, why=" degrees")
                if vehicle.is_plane:
                    self.fail(_join(fld, "yaw"), f"a {vehicle.type} points along its track in cruise flight: a fixed "
                                                 "heading cannot be flown; use auto")
                out["yaw"] = heading % 360.0
        if "end" in m:
            end = m["end"]
            if end not in ENDS:
                self.fail(_join(fld, "end"), f"expected one of {', '.join(ENDS)}, got {_short(end)}")
            if end == "none" and vehicle.is_plane:
                self.fail(_join(fld, "end"), f"a {vehicle.type} cannot stop at its last waypoint (ArduPlane returns "
                                             "home when a mission ends); use loiter, land or rtl")
            out["end"] = end
        if "loiter_radius" in m:
            out["loiter_radius"] = self.number(m["loiter_radius"], _join(fld, "loiter_radius"), lo=0.0,
                                               hi=MAX_LOITER_RADIUS_M, why=" m")
        return MissionSettings(**out)

    def obstacles(self, value: Any, area: Polygon) -> list[Obstacle]:
        if not isinstance(value, list):
            self.fail("obstacles", f"expected a list, got {_type_name(value)}")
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
            self.fail(fld, f"expected a file path, got {_short(value)}")
        if len(value) > MAX_PATH_CHARS:
            self.fail(fld, f"a path of {len(value):,} characters, more than the {MAX_PATH_CHARS} a path may have")
        path = Path(value) if Path(value).is_absolute() else self.base_dir / value
        try:
            check_readable_file(path, str(path), ScenarioError, "geojson")
        except ScenarioError as exc:  # the scenario's field is what the user has to fix
            self.fail(fld, f"{path}: {exc.problem}")
        doc = read_document(path, str(path), "geojson")
        found = _GeoJsonReader(str(path), self.frame, self.budget, level_height).obstacles(doc)  # type: ignore[arg-type]
        # Later messages about these obstacles are reported against the scenario file: name the GeoJSON too.
        return [replace(ob, source=f"{fld} ({value}) {ob.source}", height=ob.height if ob.height is not None
                        else height) for ob in found]

    def queries(self, value: Any) -> list[Query]:
        if not isinstance(value, list) or not value:
            self.fail("queries", f"expected a non-empty list of {{start, goal}}, got {_short(value)}")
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
            self.fail(fld, f"expected a list of points, got {_type_name(value)}")
        return [self.point(p, f"{fld}[{i}]") for i, p in enumerate(value)]


class _GeoJsonReader:
    """Obstacles from a GeoJSON FeatureCollection in lon/lat (RFC 7946 axis order)."""

    def __init__(self, label: str, frame: LocalFrame, budget: "_PointBudget | None" = None,
                 level_height: float = DEFAULT_LEVEL_HEIGHT_M):
        self.label = label
        self.frame = frame
        self.budget = budget or _PointBudget(label)
        self.level_height = level_height

    def fail(self, fld: str, problem: str) -> None:
        raise ScenarioError(self.label, fld, problem)

    def obstacles(self, doc: Any) -> list[Obstacle]:
        if not isinstance(doc, dict) or "type" not in doc:
            self.fail("type", "expected a GeoJSON object with a 'type'")
        kind = doc["type"]
        if kind == "FeatureCollection":
            feats = doc.get("features")
            if not isinstance(feats, list):
                self.fail("features", "expected a list of features")
            items = [(f"features[{i}]", f) for i, f in enumerate(feats)]
        elif kind == "Feature":
            items = [("", doc)]
        else:
            self.fail("type", f"expected FeatureCollection or Feature, got {_short(kind)}")
        out: list[Obstacle] = []
        for fld, feat in items:
            out.extend(self.feature(feat, fld))
        if not out:
            self.fail("features", "no obstacle geometry in file")
        return out

    def feature(self, feat: Any, fld: str) -> list[Obstacle]:
        if not isinstance(feat, dict) or feat.get("type") != "Feature":
            self.fail(fld or "(top level)", "expected a Feature")
        geom = feat.get("geometry")
        props = feat.get("properties") or {}
        gfld = _join(fld, "geometry")
        if not isinstance(geom, dict):
            self.fail(gfld, "missing geometry")
        gtype = geom.get("type")
        coords = geom.get("coordinates")
        cfld = _join(gfld, "coordinates")
        height = self.height(props, _join(fld, "properties")) if isinstance(props, dict) else None
        if gtype == "Polygon":
            return [PolygonObstacle(self.ring(coords, f"{cfld}[0]", outer=coords), cfld, height)]
        if gtype == "MultiPolygon":
            if not isinstance(coords, list) or not coords:
                self.fail(cfld, "expected a list of polygons")
            return [PolygonObstacle(self.ring(p, f"{cfld}[{i}][0]", outer=p), f"{cfld}[{i}]", height)
                    for i, p in enumerate(coords)]
        if gtype == "Point":
            if not isinstance(props, dict) or "radius_m" not in props:
                self.fail(_join(fld, "properties.radius_m"), "a Point obstacle needs a radius_m property")
            radius = self.num(props["radius_m"], _join(fld, "properties.radius_m"))
            if radius <= 0:
                self.fail(_join(fld, "properties.radius_m"), f"must be positive, got {number(radius)}")
            if radius > MAX_RADIUS_M:
                self.fail(_join(fld, "properties.radius_m"), f"must be at most {number(MAX_RADIUS_M)}, "
                                                             f"got {number(radius)}")
            xy = self.lonlat(coords, cfld)
            return [CircleObstacle((float(xy[0]), float(xy[1])), radius, cfld, height)]
        self.fail(_join(gfld, "type"), f"unsupported geometry {_short(gtype)} (use Polygon, MultiPolygon or Point)")
        return []

    def height(self, props: dict, fld: str) -> float | None:
        """A feature's height in metres: ``height_m``, else OpenStreetMap's ``height`` (metres,
        a number or text such as "12", "12.5 m"), else ``building:levels`` times the level
        height; None when it gives none (the obstacle then blocks at every altitude)."""
        if "height_m" in props:
            value = self.num(props["height_m"], _join(fld, "height_m"))
            key = "height_m"
        elif "height" in props:
            value = _osm_metres(props["height"])
            if value is None:
                self.fail(_join(fld, "height"), f"expected a height in metres (a number, or text like \"12\" or "
                                                f"\"12.5 m\"), got {_short(props['height'])}")
            key = "height"
        elif "building:levels" in props:
            levels = _osm_metres(props["building:levels"])
            if levels is None:
                self.fail(_join(fld, "building:levels"), f"expected a number of levels, got "
                                                         f"{_short(props['building:levels'])}")
            value, key = levels * self.level_height, "building:levels"
        else:
            return None
        if not 0 < value < MAX_ALTITUDE_M:  # type: ignore[operator]
            self.fail(_join(fld, key), f"a height must be positive and below {number(MAX_ALTITUDE_M)} m, "
                                       f"got {number(value)}")
        return float(value)  # type: ignore[arg-type]

    def num(self, v: Any, fld: str) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
            self.fail(fld, f"expected a finite number, got {_short(v)}")
        return float(v)

    def lonlat(self, pos: Any, fld: str) -> np.ndarray:
        self.budget.take(fld, self.label)
        if not isinstance(pos, list) or len(pos) < 2:
            self.fail(fld, f"expected a position [lon, lat], got {_short(pos)}")
        lon, lat = self.num(pos[0], f"{fld}[0]"), self.num(pos[1], f"{fld}[1]")
        if not -180 <= lon <= 180:
            self.fail(f"{fld}[0]", f"longitude must be between -180 and 180, got {number(lon)}")
        if not -90 <= lat <= 90:
            self.fail(f"{fld}[1]", f"latitude must be between -90 and 90, got {number(lat)}")
        return self.frame.to_local(lat, lon)

    def ring(self, rings: Any, fld: str, outer: Any) -> np.ndarray:
        # Only the outer ring matters: holes (courtyards) are conservatively treated as solid.
        if not isinstance(outer, list) or not outer or not isinstance(outer[0], list):
            self.fail(fld[:-3], "expected a list of linear rings")
        ring = outer[0]
        pts = [self.lonlat(p, f"{fld}[{i}]") for i, p in enumerate(ring)]
        if len(pts) >= 2 and np.allclose(pts[0], pts[-1]):
            pts = pts[:-1]
        if len(pts) < 3:
            self.fail(fld, f"a polygon needs at least 3 distinct points, got {len(pts)}")
        arr = np.asarray(pts, float)
        poly = Polygon(arr)
        if np.linalg.matrix_rank(arr - arr.mean(axis=0), tol=1e-9 * max(1.0, float(np.abs(arr).max()))) < 2:
            self.fail(fld, "all its points lie on one line: the polygon has no area")
        if not poly.is_valid:
            self.fail(fld, f"invalid polygon: {explain_validity(poly)}")
        return arr


class _PointBudget:
    """Counts the coordinates a scenario (and the GeoJSON files it names) holds, and fails at
    the first one past MAX_POINTS, before it costs anything."""

    def __init__(self, label: str):
        self.label = label
        self.used = 0

    def take(self, fld: str, label: str | None = None) -> None:
        self.used += 1
        if self.used > MAX_POINTS:
            raise ScenarioError(label or self.label, fld, f"more than {MAX_POINTS:,} points in the scenario "
                                                          "(area, obstacles, GeoJSON files, queries and rally "
                                                          "points together): simplify the obstacles")


_OSM_NUMBER = re.compile(r"^\s*([0-9]+(?:\.[0-9]+)?)\s*(?:m)?\s*$")


def _osm_metres(value: Any) -> float | None:
    """An OpenStreetMap height or level count: a finite number, or text "12", "12.5", "12 m"."""
    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, str):
        m = _OSM_NUMBER.match(value)
        return float(m.group(1)) if m else None
    return None


def _join(base: str, key: str) -> str:
    return f"{base}.{key}" if base else key


def _type_name(value: Any) -> str:
    return {dict: "a mapping", list: "a list", str: "a string", type(None): "nothing"}.get(
        type(value), type(value).__name__)


def _short(value: Any) -> str:
    """A value as a message quotes it: at most 40 characters, and never a full repr (a YAML
    document of nested aliases would be exponentially long)."""
    return number(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else short_repr(value)
