"""The scenario model: the operating area, the vehicle, the obstacles and the queries, in
local metres (x east, y north of ``origin``), with the limits every field is held to.

Files become a Scenario in mavplan.scenario.files (YAML/JSON), mavplan.scenario.parser (the
schema, with a one-line error per problem) and mavplan.scenario.geojson (obstacle files).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from shapely.geometry import Polygon

from mavplan.autopilots import MISSION_AUTOPILOTS
from mavplan.frame import GeoPoint, LocalFrame
from mavplan.humanize import number
from mavplan.scenario.vehicles import (DEFAULT_MAX_BANK_DEG, DEFAULT_VERTICAL_CLEARANCE_M, DEFAULT_VEHICLE_TYPE,
                                       flies_as_plane, turn_radius)

AUTOPILOTS = tuple(MISSION_AUTOPILOTS)  # what vehicle.autopilot may name
TOP_KEYS = {"name", "origin", "area", "vehicle", "obstacles", "queries", "planners", "rally", "mission", "fleet",
            "separation", "surveys"}
REQUIRED_TOP = ("origin", "area", "vehicle", "queries")  # a scenario with surveys: needs no queries
VEHICLE_DEFAULTS = {"altitude": 20.0, "speed": 5.0, "autopilot": "ardupilot", "type": DEFAULT_VEHICLE_TYPE,
                    "max_bank_deg": DEFAULT_MAX_BANK_DEG, "vertical_clearance": DEFAULT_VERTICAL_CLEARANCE_M}
VEHICLE_KEYS = {"wingspan", "altitude", "speed", "autopilot", "type", "max_bank_deg", "vertical_clearance"}
# How a mission ends (as mavplan.mission.model.ENDS) and the yaw modes a mission may ask for.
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
    type: str = DEFAULT_VEHICLE_TYPE  # "multicopter" | "plane" | "vtol" (mavplan.scenario.vehicles)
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
    mavplan.scenario.legs)."""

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
    # Several vehicles (mavplan.scenario.fleet): who flies which queries, and how far apart they keep
    fleet: tuple[Any, ...] = ()  # FleetVehicle
    separation: Any = None  # Separation; None without a fleet
    surveys: tuple[Any, ...] = ()  # mavplan.scenario.surveys.Survey: areas to cover with lanes

    @property
    def area_polygon(self) -> Polygon:
        return Polygon(self.area)

    def cruise_altitude(self, query: int | None) -> float:
        """The altitude (m above home) that query flies at: its own ``alt``, else the vehicle's."""
        if query is None or self.queries[query].alt is None:
            return self.vehicle.altitude
        return float(self.queries[query].alt)  # type: ignore[arg-type]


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
