"""A mission held to the autopilot's item limits, with messages that say which limit was used
(a flag's value or the autopilot's default) and what would make the mission fit; and, before
planning, what does not depend on the path: the rally points, the shortest mission and the area
as an inclusion fence."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

from mavplan.errors import MavplanError

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np

    from mavplan.mission.model import Mission
    from mavplan.mission.options import MissionOptions
    from mavplan.scenario.model import Scenario
    from mavplan.world.free_space import World

# Larger than any autopilot stores: build_mission then checks everything but the counts, which
# check_mission_limits checks with messages that name the flag (or default) that set the limit.
_NO_LIMIT = 2 ** 31 - 1


def build_checked_mission(scenario: Scenario, world: World | None, path_xy: np.ndarray, options: MissionOptions,
                          where: str, query: int | None = None, check_flight: bool = True) -> Mission:
    """build_mission, with the mission and rally counts checked here: the message says which
    limit was used (a flag's value or the autopilot's default) and what would make the mission
    fit. The fence is fitted to its limits by build_mission itself (mavplan.mission.fence_fit)."""
    from mavplan.mission.builder import build_mission

    relaxed = dataclasses.replace(options, max_items=_NO_LIMIT, max_rally_items=_NO_LIMIT)
    mission = build_mission(scenario, path_xy, relaxed, world=world, query=query, check_flight=check_flight)
    check_mission_limits(scenario, mission, options, where)
    return mission


def check_mission_limits(scenario: Scenario, mission: Mission, options: MissionOptions, where: str) -> None:
    limits = options.limits(mission.autopilot)
    autopilot = mission.autopilot

    def source(flag: str, given: int | None) -> str:
        return f"set by {flag}" if given is not None else f"the {autopilot} default; {flag} changes it"

    n = len(mission.mission)
    if n > limits.max_mission_items:
        raise MavplanError(f"{where}: the mission has {n} items, more than the limit of {limits.max_mission_items} "
                           f"({source('--max-items', options.max_items)}); use a larger --max-items if the "
                           "vehicle stores more")
    n = len(mission.rally)
    if n > limits.max_rally_items:
        raise MavplanError(f"{where}: the scenario has {n} rally points, more than the limit of "
                           f"{limits.max_rally_items} ({source('--max-rally-items', options.max_rally_items)}); "
                           "use a larger --max-rally-items if the vehicle stores more")


def check_fence_fits(scenario: Scenario, world: World, options: MissionOptions) -> None:
    """Before planning, what does not depend on the path: the rally points fit, the shortest
    possible mission (each query's straight line) fits, and the area can be an inclusion
    fence. (The fence round the obstacles is fitted to the path once it is planned.)"""
    import numpy as np

    q = scenario.queries[0]
    build_checked_mission(scenario, world, np.array([q.start, q.goal], float),
                          dataclasses.replace(options, fence="none"), f"{scenario.file}: mission", query=0,
                          check_flight=False)
    if options.fence != "none":
        from mavplan.mission.fence_fit import fit_fence
        from mavplan.mission.fence_geometry import route_geometry

        limits = options.limits(scenario.vehicle.autopilot)
        area_only = dataclasses.replace(scenario, obstacles=())
        fit_fence(area_only, route_geometry([]), limits.max_fence_items, limits.max_polygon_vertices,
                  options.fence_margin, f"{scenario.file}: fence")


__all__ = ["build_checked_mission", "check_mission_limits", "check_fence_fits"]
