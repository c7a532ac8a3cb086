"""A survey's mission: take-off, every point of the survey path as a waypoint (mavplan.mission.builder
makes them, with the fence fitted round the path and the scenario's end), and the camera
switched on at each lane's entry and off at its exit, so that it is off on every turn and
transit.

The camera items are QGroundControl's (src/MissionManager/TransectStyleComplexItem.cc):
MAV_CMD_DO_SET_CAM_TRIGG_DIST after the lane's entry waypoint, param1 the trigger distance and
param3 1 (one photo at once, at the entry), and the same command with distance 0 after the
exit waypoint. A DO command runs when the waypoint before it is reached, so the camera is on
exactly from the entry to the exit: ArduPilot keeps param1 and param3 (AP_Mission,
``cam_trigg_dist.meters`` and ``.trigger``) and takes a photo every param1 metres
(AP_Camera::set_trigger_distance); PX4 takes the command in frame MISSION.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

from mavplan.dialect import MAV
from mavplan.errors import MavplanError
from mavplan.mission.checks import check_mission
from mavplan.mission.model import Mission, MissionItem
from mavplan.mission.options import MissionOptions

if TYPE_CHECKING:  # pragma: no cover
    from mavplan.planning.survey.plan import SurveyPlan
    from mavplan.scenario.legs import LegSettings

_NO_LIMIT = 2 ** 31 - 1


def camera_item(distance: float, at_once: bool) -> MissionItem:
    """DO_SET_CAM_TRIGG_DIST: param1 metres between photos (0: stop), param2 0 (the shutter's
    own integration time), param3 1 for one photo at once."""
    return MissionItem(seq=0, frame=MAV.MAV_FRAME_MISSION, command=MAV.MAV_CMD_DO_SET_CAM_TRIGG_DIST,
                       param1=float(distance), param3=1.0 if at_once else 0.0)


def survey_legs(plan: "SurveyPlan", options: MissionOptions) -> "LegSettings":
    """The waypoints' settings: the mission's (acceptance radius, hold) at the survey's altitude and
    speed; PX4 and ArduCopter fly through a waypoint with acceptance radius 0 (QGC's transects
    are pass-through too)."""
    from mavplan.scenario.legs import leg_settings

    own = leg_settings(plan.scenario, None, options)
    return dataclasses.replace(own, altitude=plan.settings.altitude, speed=plan.settings.speed, end=plan.settings.end)


def build_survey_mission(plan: "SurveyPlan", options: MissionOptions = MissionOptions(),
                         legs: "LegSettings | None" = None, hold_corners=None, where: str | None = None) -> Mission:
    """The survey's mission, fence and rally items, checked against the autopilot's limits.
    ``hold_corners``: a function (mission, path) -> mission that adds stops (`mavplan fly`),
    applied before the camera items go in."""
    from mavplan.mission.builder import build_mission

    scenario = plan.scenario
    where = where or f"{scenario.file}: {plan.survey.source}: mission"
    relaxed = dataclasses.replace(options, max_items=_NO_LIMIT, max_rally_items=_NO_LIMIT)
    path = plan.route.path
    mission = build_mission(scenario, path, relaxed, world=plan.world,
                            legs=[(0, legs or survey_legs(plan, options))])
    if hold_corners is not None:
        mission = hold_corners(mission, path)
    mission = with_camera(mission, plan.route.lanes, plan.settings.trigger, where)
    limits = options.limits(mission.autopilot)
    if len(mission.mission) > limits.max_mission_items:
        raise MavplanError(f"{where}: {split_advice(plan, len(mission.mission), limits.max_mission_items, options)}")
    check_mission(mission, limits, where)
    return mission


def with_camera(mission: Mission, lanes: list[tuple[int, int]], trigger: float, where: str) -> Mission:
    """The mission with the camera on after each lane's entry waypoint and off after its exit;
    ``lanes`` are (entry, exit) path indices, ``mission.point_seq`` their waypoints."""
    seq = np.asarray(mission.point_seq, int)
    after: dict[int, list[MissionItem]] = {}
    for entry, exit_ in lanes:
        for i, on in ((entry, True), (exit_, False)):
            if seq[i] < 0:
                raise MavplanError(f"{where}: a lane's {'entry' if on else 'exit'} is no waypoint of the mission (a "
                                   "plane's climb-out): give the survey a start farther from its first lane")
            after.setdefault(int(seq[i]), []).append(camera_item(trigger if on else 0.0, on))
    planned = mission.planned_items()
    first = 1 if mission.has_home_item else 0
    items: list[MissionItem] = []
    moved = np.zeros(len(mission.mission), int)  # new seq of each old one
    for k, it in enumerate(planned):
        moved[k + first] = len(items) + first
        items.append(it)
        items.extend(after.get(k + first, []))
    out = Mission.assemble(mission.autopilot, mission.home, items, mission.fence, mission.rally,
                           cruise_speed=mission.cruise_speed, hover_speed=mission.hover_speed,
                           vehicle_type=mission.vehicle_type)
    out.fence_report, out.fence_margin = mission.fence_report, mission.fence_margin
    out.profile, out.end_note = mission.profile, mission.end_note
    out.point_seq = np.where(seq >= 0, moved[np.maximum(seq, 0)], -1)
    return out


def split_advice(plan: "SurveyPlan", items: int, limit: int, options: MissionOptions) -> str:
    """What to do when the survey's mission holds more items than the autopilot: split its
    polygon along the lanes into parts that fit, or space the lanes wider."""
    lanes = len(plan.route.lanes)
    per_lane = max(items / max(lanes, 1), 1.0)
    fixed = max(items - per_lane * lanes, 0.0)
    parts = max(2, math.ceil(items / max(limit - fixed, 1.0)))
    given = "set by --max-items" if options.max_items is not None else \
        f"the {plan.scenario.vehicle.autopilot} default; --max-items changes it"
    return (f"the survey's mission has {items} items ({lanes} lanes, about {per_lane:.1f} items each), more than the "
            f"limit of {limit} ({given}): split the survey into {parts} surveys of about {math.ceil(lanes / parts)} "
            f"lanes each, their polygons cut along lines at {plan.settings.heading:.0f} degrees (the lanes' "
            "direction), or space the lanes wider, or use --max-items if the vehicle stores more")


def camera_windows(mission: Mission) -> list[tuple[int, int]]:
    """(seq of the camera-on item, seq of the camera-off item after it) of a mission: where it
    takes photos (read back from a file as from a plan)."""
    out = []
    on = None
    for it in mission.mission:
        if it.command != MAV.MAV_CMD_DO_SET_CAM_TRIGG_DIST:
            continue
        if it.param1 > 0 and on is None:
            on = it.seq
        elif it.param1 <= 0 and on is not None:
            out.append((on, it.seq))
            on = None
    return out


__all__ = ["build_survey_mission", "with_camera", "camera_item", "camera_windows", "split_advice", "survey_legs"]
