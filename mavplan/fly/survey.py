"""A survey flown by `mavplan fly --survey N`: planned from where the vehicle stands, as
`mavplan fly` plans a query (mavplan.fly.plan): with the tracking margin on top of the wingspan,
a stop at every corner (each lane's ends, every corner of a turn or a transit), and the camera
on along the lanes; and, after the flight, the ground the camera saw: within half a lane spacing
of the track while it was on, taken from the autopilot's log (its CMD messages say when each
DO_SET_CAM_TRIGG_DIST ran) where there is one, else from when each lane's entry and exit
waypoints were reached.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from mavplan.fly.flight_plan import FlightPlan, FlightPlanError, Leg
from mavplan.fly.plan import DEFAULT_MARGINS, PX4_COPTER_MAX_SPEED
from mavplan.mission.corner_stops import DEFAULT_CORNER_HOLD_S, hold_corners
from mavplan.mission.options import MissionOptions
from mavplan.mission.survey import camera_windows
from mavplan.scenario.model import Scenario
from mavplan.world.free_space import World

# A survey's lanes run head-on into the obstacles that cut them, and the vehicle stops at each
# lane's end: ArduCopter 4.6.2 SITL, at 5 m/s, came to rest 0.42 m past such an end, into the
# tracking margin. So a survey flight is planned this much farther beyond the margin as well.
STOP_OVERSHOOT_M = {"ardupilot": 0.75, "px4": 1.0, "generic": 1.0}


def plan_survey_flight(scenario: Scenario, index: int, planner: str, here_xy: np.ndarray, autopilot: str,
                       options: MissionOptions = MissionOptions(), margin: float | None = None,
                       corner_hold_s: float | None = None, plane: bool = False, seed: int = 0,
                       params: dict | None = None) -> FlightPlan:
    """Survey ``index`` from ``here_xy`` (the vehicle, local metres), as one mission."""
    from mavplan.mission.survey import build_survey_mission
    from mavplan.planning.survey import plan_survey

    survey = scenario.surveys[index]
    if plane or scenario.vehicle.is_plane:
        raise FlightPlanError(f"{scenario.file}: {survey.source}: mavplan fly flies a survey with a multicopter; for "
                              "a plane, upload the mission mavplan survey writes")
    if margin is None:
        margin = DEFAULT_MARGINS[(autopilot, "copter")] + STOP_OVERSHOOT_M.get(autopilot, STOP_OVERSHOOT_M["generic"])
    hold = DEFAULT_CORNER_HOLD_S if corner_hold_s is None else corner_hold_s
    vehicle = dataclasses.replace(scenario.vehicle, autopilot=autopilot, type="multicopter",
                                  wingspan=scenario.vehicle.wingspan + margin)
    speed = survey.speed if survey.speed is not None else scenario.mission.speed or scenario.vehicle.speed
    if autopilot == "px4":
        speed = min(speed, PX4_COPTER_MAX_SPEED)
    surveys = tuple(dataclasses.replace(s, speed=speed) if k == index else s for k, s in enumerate(scenario.surveys))
    planning = dataclasses.replace(scenario, vehicle=vehicle, surveys=surveys)
    world = World.from_scenario(planning, altitude=survey.altitude)
    here = np.asarray(here_xy, float).reshape(2)
    if not bool(world.points_free(here[None])[0]):
        raise FlightPlanError(f"{scenario.file}: the vehicle stands at ({here[0]:.1f}, {here[1]:.1f}) m, outside the free "
                              f"space (obstacles grown by the wingspan {scenario.vehicle.wingspan:g} m and the "
                              f"tracking margin {margin:g} m, and the area): move it to {_home_hint(scenario, survey)}")
    plan = plan_survey(planning, index, planner, seed, params, options, start=here, world=world)
    mission = build_survey_mission(plan, options, hold_corners=lambda m, path: hold_corners(m, path, hold))
    legs = [Leg(leg.kind, index, plan.route.path[leg.first:leg.last + 1], leg.first, leg.last)
            for leg in plan.route.legs]
    seqs = [int(s) for s in mission.point_seq if s >= 0]
    flight = FlightPlan(scenario, planning, world, legs, plan.route.path, mission, margin, hold, seqs[0] if seqs else 0,
                        [])
    flight.survey = plan
    if plan.settings.end == "rtl" and np.hypot(*(plan.route.path[-1] - plan.route.path[0])) > 1e-6:
        flight.expected_path = np.vstack([plan.route.path, plan.route.path[:1]])  # RTL's straight line home
    return flight


def _home_hint(scenario: Scenario, survey) -> str:
    """Where to start the vehicle: the survey's start, else a point of its polygon (for SITL's --home)."""
    import shapely

    xy = np.asarray(survey.start if survey.start is not None else
                    shapely.get_coordinates(survey.polygon_shape.representative_point())[0], float)
    lat, lon = scenario.frame.to_geodetic(xy)
    home = f"{float(lat):.7f},{float(lon):.7f},{scenario.origin.alt:g}"
    return f"the survey's {'start' if survey.start is not None else 'polygon'}, {home} (for SITL: --home {home},0)"


def camera_times(plan: FlightPlan, reached: dict[int, float], log_commands: list[tuple[float, int, float]] | None
                 ) -> tuple[list[tuple[float, float]], str]:
    """(on, off) vehicle times of each lane flown with the camera on, and where they come from:
    the log's record of each DO_SET_CAM_TRIGG_DIST (time, mission seq, distance), else the
    times the waypoints before the camera items were reached."""
    if log_commands:
        out, on = [], None
        for t, _, distance in sorted(log_commands):
            if distance > 0 and on is None:
                on = t
            elif distance <= 0 and on is not None:
                out.append((on, t))
                on = None
        return out, "log"
    out = []
    for on_seq, off_seq in camera_windows(plan.mission):
        t0, t1 = reached.get(on_seq - 1), reached.get(off_seq - 1)
        if t0 is not None and t1 is not None and t1 > t0:
            out.append((t0, t1))
    return out, "telemetry"


def flown_coverage(plan: FlightPlan, xy: np.ndarray, times: np.ndarray, windows: list[tuple[float, float]],
                   source: str) -> dict[str, Any]:
    """The ground within half a lane spacing of the track while the camera was on, against the
    survey's target (the polygon less the obstacles grown by the wingspan, without the margin)."""
    from mavplan.planning.survey.coverage import coverage
    from mavplan.planning.survey.region import survey_region

    survey = plan.survey
    world = World.from_scenario(plan.scenario, altitude=survey.settings.altitude)
    target = survey_region(plan.scenario, survey.survey, world).target
    parts = [xy[(times >= t0) & (times <= t1)] for t0, t1 in windows]
    parts = [p for p in parts if len(p) > 1]
    cov = coverage(target, parts, survey.settings.spacing / 2)
    planned = coverage(target, survey.camera_segments, survey.settings.spacing / 2)
    return {"coverage": round(cov.fraction, 6), "uncovered_m2": round(cov.uncovered_m2, 2), "uncovered": cov.gaps(),
            "planned_coverage": round(planned.fraction, 6), "camera_on_from": source, "lanes_planned":
            len(survey.route.lanes), "lanes_flown": len(parts), "spacing_m": survey.settings.spacing,
            "camera_on_m": round(float(sum(np.sum(np.hypot(*np.diff(p, axis=0).T)) for p in parts)), 2)}


def survey_report(report: dict[str, Any], result, log: str | None) -> dict[str, Any] | None:
    """The report's ``survey`` entry: the flown coverage (None for a flight of queries). The
    camera's times are those of this flight alone (a SITL log holds every flight since it
    started)."""
    from mavplan.fly.logs import camera_commands

    plan = result.plan
    if plan is None or plan.survey is None:
        return None
    commands = camera_commands(log) if log else None
    if commands is not None and result.armed_at is not None:
        end = result.ended_at if result.ended_at is not None else float("inf")
        commands = [c for c in commands if result.armed_at - 1e-6 <= c[0] <= end + 1e-6]
    windows, source = camera_times(plan, {**result.passed, **result.reached}, commands)
    rows = np.asarray(report["track"], float).reshape(-1, 4)
    xy = np.asarray(plan.scenario.frame.to_local(rows[:, 1], rows[:, 2]), float).reshape(-1, 2) if len(rows) \
        else np.zeros((0, 2))
    out = flown_coverage(plan, xy, rows[:, 0], windows, source)
    out["survey"] = plan.survey.index
    out["name"] = plan.survey.survey.name
    return out


__all__ = ["STOP_OVERSHOOT_M", "plan_survey_flight", "camera_times", "flown_coverage", "survey_report"]
