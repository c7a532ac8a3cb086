"""A survey planned: the free part of its polygon decomposed into boustrophedon cells, lanes laid
in each, the cells ordered and joined by transits from mavplan's planners, and the coverage of
the camera-on lanes measured - the library call behind `mavplan survey` and `mavplan fly
--survey`."""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mavplan.errors import MavplanError
from mavplan.planning.survey.angle import TURN_S, UNCOVERED_WEIGHT, ranked_headings
from mavplan.planning.survey.cells import Cell
from mavplan.planning.survey.coverage import Coverage
from mavplan.planning.survey.joins import Joiner
from mavplan.planning.survey.lanes import Lanes
from mavplan.planning.survey.parts import part_headings, phased_parts
from mavplan.planning.survey.layout import Layout, Part, flown_length, lay_out_parts
from mavplan.planning.survey.region import SurveyRegion, survey_region
from mavplan.planning.survey.route import Route
from mavplan.planning.survey.slices import MERGE_SPACINGS
from mavplan.planning.survey.slices import Slices
from mavplan.planning.survey.tours import CellTours, JointTours
from mavplan.scenario.model import Scenario
from mavplan.scenario.surveys import Survey
from mavplan.world.free_space import World

DEFAULT_PLANNER = "visibility"  # transits: the shortest way round
# The flight time estimate: a multicopter slows to a stop at every corner and speeds up again
# (ArduCopter's WPNAV_ACCEL default, 250 cm/s^2), climbs at WPNAV_SPEED_UP (250 cm/s) and comes
# down at WPNAV_SPEED_DN (150 cm/s).
ACCEL_MS2 = 2.5
CLIMB_MS = 2.5
DESCENT_MS = 1.5
CORNER_DEG = 2.0
AUTO_LAYOUTS = 3  # headings laid out in full for angle: auto, at most
AUTO_WITHIN = 0.05  # those rated at most this much above the best
SHORT_MERGE_SPACINGS = 1.5  # and the best of them once more with detours this long at most


class SurveyError(MavplanError):
    """A survey that cannot be planned as asked (exit code 2)."""


@dataclass(frozen=True)
class SurveySettings:
    """What the survey is flown with, resolved from the survey, the mission settings and the vehicle."""

    altitude: float
    speed: float
    spacing: float
    trigger: float
    heading: float  # the lanes' direction, compass degrees
    heading_auto: bool
    turnaround: float
    turn_radius: float | None  # a plane's
    end: str
    gsd_cm: float | None
    footprint_m: tuple[float, float] | None
    rtl_weight: float = 1.0  # a metre of the straight way home against one of the mission (rtl_weight)


@dataclass
class SurveyPlan:
    scenario: Scenario
    index: int
    survey: Survey
    settings: SurveySettings
    world: World
    region: SurveyRegion
    lanes: Lanes  # the first (largest) part's lanes and slices (see parts)
    slices: Slices
    cells: list[Cell]  # every part's (their slices numbered on from one part to the next)
    tours: CellTours | JointTours
    order: list[tuple[int, int]]
    route: Route
    coverage: Coverage
    home: np.ndarray
    min_clearance_m: float
    unreachable_cells: list[int] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)
    planner: str = DEFAULT_PLANNER
    parts: list[Part] = field(default_factory=list)  # the parts of the polygon flown at headings of their own

    @property
    def camera_segments(self) -> np.ndarray:
        """(K, 2, 2): every lane flown with the camera on, entry to exit, in flying order."""
        p = self.route.path
        return np.array([[p[i], p[j]] for i, j in self.route.lanes], float).reshape(-1, 2, 2)

    @property
    def photos(self) -> int:
        """Photos taken: one at each lane's entry, then one every trigger distance."""
        seg = self.camera_segments
        lengths = np.hypot(*(seg[:, 1] - seg[:, 0]).T) if len(seg) else np.zeros(0)
        return int(np.sum(np.floor(lengths / self.settings.trigger + 1e-9) + 1))

    @property
    def flight_time_s(self) -> float:
        """An estimate: the path at the survey's speed, a stop at every corner (a multicopter),
        the climb, and the descent at the end (the way home for RTL included)."""
        s = self.settings
        path = self.route.path
        t = self.route.length_m / s.speed + s.altitude / CLIMB_MS
        if self.scenario.vehicle.type == "multicopter":
            t += _corners(path) * s.speed / ACCEL_MS2
            if s.end in ("rtl", "land"):
                t += s.altitude / DESCENT_MS
        if s.end == "rtl" and len(path) > 1:
            t += float(np.hypot(*(path[-1] - path[0]))) * s.rtl_weight / s.speed
        return float(t)

    def to_json(self) -> dict[str, Any]:
        s = self.settings
        kinds: dict[str, float] = {}
        for leg in self.route.legs:
            seg = self.route.path[leg.first:leg.last + 1]
            kinds[leg.kind] = kinds.get(leg.kind, 0.0) + float(np.sum(np.hypot(*np.diff(seg, axis=0).T)))
        free = float(self.region.target.area)
        return {
            "survey": self.index, "name": self.survey.name, "planner": self.planner,
            "coverage": round(self.coverage.fraction, 6), "uncovered_m2": round(self.coverage.uncovered_m2, 2),
            "uncovered": self.coverage.gaps(), "target_m2": round(free, 2),
            "lanes": len(self.route.lanes), "cells": len(self.order), "length_m": round(self.route.length_m, 2),
            "length_by_kind_m": {k: round(v, 2) for k, v in kinds.items()},
            "length_bound_ratio": round(self.route.length_m / (free / s.spacing), 4) if free > 0 else None,
            "flight_time_s": round(self.flight_time_s, 1), "photos": self.photos,
            "gsd_cm": None if s.gsd_cm is None else round(s.gsd_cm, 4),
            "footprint_m": None if s.footprint_m is None else [round(v, 3) for v in s.footprint_m],
            "spacing_m": round(s.spacing, 4), "trigger_m": round(s.trigger, 4),
            "min_clearance_m": _num(self.min_clearance_m), "wingspan_m": self.world.inflation,
            "altitude_m": s.altitude, "speed_m_s": s.speed, "angle_deg": round(s.heading, 3),
            "angles_deg": [round(p.heading, 3) for p in self.parts] or [round(s.heading, 3)],
            "angle": "auto" if s.heading_auto else "given", "turnaround_m": s.turnaround, "end": s.end,
            "home": [float(v) for v in self.home], "transits_planned": self.route.planned,
            "unreachable_cells": len(self.unreachable_cells),
            "timings_s": {k: round(v, 4) for k, v in self.timings.items()},
            "path": [[round(float(x), 3), round(float(y), 3)] for x, y in self.route.path],
            "camera_on": [[int(i), int(j)] for i, j in self.route.lanes],
        }


def _corners(path: np.ndarray) -> int:
    if len(path) < 3:
        return 0
    d1, d2 = path[1:-1] - path[:-2], path[2:] - path[1:-1]
    turn = np.abs((np.arctan2(d2[:, 1], d2[:, 0]) - np.arctan2(d1[:, 1], d1[:, 0]) + np.pi) % (2 * np.pi) - np.pi)
    return int(np.sum(turn > math.radians(CORNER_DEG))) + 2  # and the stops at both ends


def _num(x: float) -> float | None:
    return None if not math.isfinite(x) else round(float(x), 4)


def survey_settings(scenario: Scenario, survey: Survey, options: Any = None) -> SurveySettings:
    """The survey's settings: its own, then the mission's (``options``: --end), then the vehicle's."""
    from mavplan.scenario.legs import leg_settings

    legs = leg_settings(scenario, None, options)
    speed = survey.speed if survey.speed is not None else legs.speed
    radius = scenario.vehicle.turn_radius(speed)
    turnaround = survey.turnaround if survey.turnaround is not None else (radius or 0.0)
    return SurveySettings(altitude=survey.altitude, speed=speed, spacing=survey.spacing, trigger=survey.trigger,
                          heading=survey.angle if survey.angle is not None else math.nan,
                          heading_auto=survey.angle is None, turnaround=float(turnaround), turn_radius=radius,
                          end=legs.end, gsd_cm=survey.gsd_cm, footprint_m=survey.footprint_m,
                          rtl_weight=rtl_weight(scenario, speed))


def rtl_weight(scenario: Scenario, speed: float) -> float:
    """What a metre of the way home costs against a metre of the survey, in time: a
    multicopter's RTL flies the straight line home at its autopilot's RTL speed (ArduCopter:
    WPNAV_SPEED, 10 m/s, as RTL_SPEED is 0; PX4: 5 m/s), not at the survey's, and without the
    stops of a transit round obstacles; a plane's, as far as the survey's."""
    from mavplan.planning.fleet.kinematics import kinematics_for

    if scenario.vehicle.type != "multicopter":
        return 1.0
    return float(speed) / kinematics_for(scenario.vehicle.autopilot).rtl_speed


def choose_survey(scenario: Scenario, text: str | int) -> list[int]:
    """``--survey N|all`` -> indices, or the error naming what the scenario has."""
    from mavplan.planning.inputs import choose_indices

    if not scenario.surveys:
        raise SurveyError(f"{scenario.file}: the scenario has no surveys (add a surveys: list; see docs/surveys.md)")
    return choose_indices(str(text), len(scenario.surveys), "--survey", "survey")


def plan_survey(scenario: Scenario, index: int, planner: str = DEFAULT_PLANNER, seed: int = 0,
                params: dict[str, Any] | None = None, options: Any = None, start: np.ndarray | None = None,
                world: World | None = None) -> SurveyPlan:
    """Plan survey ``index`` of ``scenario``: lanes, cells, order, transits and coverage.

    ``start`` overrides the survey's take-off point (`mavplan fly`: where the vehicle stands);
    ``world`` is the world at the survey's altitude (built when not given); ``options``
    (MissionOptions) carry --end. For ``angle: auto`` the (up to AUTO_LAYOUTS) headings that
    mavplan.planning.survey.angle rates within AUTO_WITHIN of the best are laid out in full, and the one that flies the
    least (mavplan.planning.survey.angle's measure, on the layout itself) is kept."""
    from mavplan.world.checks import check_endpoint, check_ground_points

    survey = scenario.surveys[index]
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    world = world if world is not None else World.from_scenario(scenario, altitude=survey.altitude)
    settings = survey_settings(scenario, survey, options)
    region = survey_region(scenario, survey, world)
    given = start if start is not None else survey.start  # the take-off point, where one is given
    home = None if given is None else np.asarray(given, float)
    if home is not None and start is None:
        check_endpoint(world, scenario.file, f"{survey.source}.start", tuple(home))
        check_ground_points(world, scenario.file, [(f"{survey.source}.start", tuple(home))])
    timings["region"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    headings = [settings.heading] if not settings.heading_auto else \
        ranked_headings(region, settings.spacing, settings.speed, AUTO_WITHIN)[:AUTO_LAYOUTS]
    joiner = Joiner(scenario, world, planner, seed, params, settings.turn_radius)
    best = None
    tries = [([(region, h)], MERGE_SPACINGS) for h in headings]
    if settings.heading_auto:
        mixed = part_headings(region, settings.spacing, settings.speed)
        if mixed is not None:
            tries.append((mixed, MERGE_SPACINGS))
        phased = phased_parts(region, headings, settings.spacing, settings.speed)
        if phased is not None:  # one heading, each part's lines fitted to it
            tries.append(([(sub, phased[1]) for sub in phased[0]], MERGE_SPACINGS))
    timings["angle"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    k = 0
    while k < len(tries):
        parts, merge = tries[k]
        k += 1
        layout = lay_out_parts(world, region, dataclasses.replace(settings, heading=parts[0][1]), parts, home,
                               joiner, merge)
        if layout is None:
            continue
        score = _score(layout, settings, scenario.vehicle.type)
        if best is None or score < best[0] - 1e-6:
            best = (score, layout, parts)
        if k == len(tries) and merge == MERGE_SPACINGS and _long_detours(best[1], settings.spacing):
            # the best heading(s) again, with only the shorter detours (the others split its cells)
            tries.append((best[2], SHORT_MERGE_SPACINGS))
    if best is None:
        raise SurveyError(f"{scenario.file}: {survey.source}: no lane {settings.spacing:g} m apart crosses the free part "
                          "of the polygon: use a smaller spacing")
    layout = best[1]
    settings = dataclasses.replace(settings, heading=float(layout.heading))
    timings["layout"] = time.perf_counter() - t0
    if home is None:
        check_ground_points(world, scenario.file, [(f"{survey.source} (its first lane, where it takes off: give "
                                                    "it a start)", tuple(layout.home))])
    route = layout.route
    if settings.turn_radius:
        _check_turns(scenario, survey, route, settings.turn_radius)
    if not world.path_free(route.path):
        raise MavplanError(f"{scenario.file}: {survey.source}: the survey path leaves the free space (internal check)")
    timings["planner"] = joiner.seconds
    return SurveyPlan(scenario, index, survey, settings, world, region, layout.lanes, layout.slices, layout.cells,
                      layout.tours, layout.order, route, layout.coverage, layout.home,
                      world.path_clearance(route.path), layout.unreachable, timings, planner, layout.parts)


def _long_detours(layout: Layout, spacing: float) -> bool:
    """Whether a layout flies a detour longer than SHORT_MERGE_SPACINGS spacings."""
    from mavplan.planning.survey.joins import length

    return any(length(path) > SHORT_MERGE_SPACINGS * spacing for part in layout.parts
               for path in part.slices.detours.values())


def _check_turns(scenario: Scenario, survey: Survey, route: Route, radius: float) -> None:
    """A plane's survey turns no tighter than its radius, or the error says where it cannot."""
    from mavplan.humanize import metres, point
    from mavplan.scenario.vehicles import flyable_radius

    flown, corner = flyable_radius(route.path)
    if flown < radius * (1 - 1e-3):
        raise SurveyError(f"{scenario.file}: {survey.source}: the survey turns near {point(corner)} with a radius of "
                          f"{metres(flown)}, tighter than the {metres(radius)} the plane turns at: an obstacle or the "
                          "area's edge leaves no room for the turn there (give the survey a larger turnaround_m or "
                          "spacing, a lower speed, or another angle)")


def _score(layout: Layout, settings: SurveySettings, vehicle_type: str) -> float:
    """What a layout costs, in metres, as mavplan.planning.survey.angle rates a heading: the
    length it flies (the way home of an RTL included, at the speed RTL flies it: rtl_weight), TURN_S seconds at the survey's speed for
    every lane's end, and the ground it leaves uncovered."""
    ends = 2 * len(layout.route.lanes)
    return flown_length(layout.route, settings.end == "rtl", settings.rtl_weight) + \
        ends * TURN_S * settings.speed + UNCOVERED_WEIGHT * layout.coverage.uncovered_m2 / settings.spacing


__all__ = ["SurveyPlan", "SurveySettings", "SurveyError", "plan_survey", "survey_settings", "choose_survey",
           "rtl_weight", "DEFAULT_PLANNER"]
