"""What several commands share: loading a scenario with its world, printing to stderr, safe
file names, and mission limits checked with messages that say which flag helps.

Importing this module is light (see mavplan.cli): the heavy modules are imported by the
functions that need them.
"""

from __future__ import annotations

import dataclasses
import sys
from typing import TYPE_CHECKING

from mavplan.errors import MavplanError, ScenarioError
from mavplan.flags import add_scenario_argument  # noqa: F401  (commands import it from here)

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np

    from mavplan.mission.model import Mission
    from mavplan.mission.options import MissionOptions
    from mavplan.scenario.model import Scenario
    from mavplan.world.free_space import World

SAFE_NAME_FALLBACK = "scenario"
# Larger than any autopilot stores: build_mission then checks everything but the counts, which
# check_mission_limits checks with messages that name the flag (or default) that set the limit.
_NO_LIMIT = 2 ** 31 - 1


def safe_name(name: str) -> str:
    """A scenario name as one file-name component: letters, digits, '-', '_' and '.' kept,
    anything else (path separators included) replaced by '_', no leading dots; "scenario"
    if nothing is left. "../../x" -> "_.._x", "/tmp/x" -> "_tmp_x"."""
    text = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in name).lstrip(".")
    return text or SAFE_NAME_FALLBACK


def load_world(path: str | None) -> tuple[Scenario, World]:
    """Load and fully validate a scenario (schema, planner settings, geometry) and build its world."""
    from mavplan.scenario.files import load_scenario
    from mavplan.scenario.model import scenario_warnings
    from mavplan.world.checks import check_queries
    from mavplan.world.free_space import World

    from mavplan.progress import step

    scenario = load_scenario(path)
    check_planner_settings(scenario)
    with step("building free space"):
        world = World.from_scenario(scenario)
    check_queries(world, scenario)
    for line in scenario_warnings(scenario):
        warn(line)
    return scenario, world


def check_planner_settings(scenario: Scenario) -> None:
    """The scenario's ``planners:`` section: known planners, and parameters checked as
    `mavplan plan` checks them (same function, same messages)."""
    from mavplan.planners import available, get_planner
    from mavplan.planners.base import parse_params

    for name, params in scenario.planners.items():
        if name.startswith("ompl:"):
            continue  # checked by the OMPL bridge, which is optional
        if name not in available():
            raise ScenarioError(scenario.file, f"planners.{name}",
                                f"unknown planner (available: {', '.join(available())})")
        parse_params(get_planner(name), params, f"{scenario.file}: planners.{name}")


def check_planner_memory(scenario: Scenario, world: World, name: str, overrides: dict | None) -> None:
    """Before planning: the merged parameters of a planner fit this machine's memory. The
    message names --param when the command line set any of them, else the scenario file."""
    from mavplan.planners import get_planner
    from mavplan.planners.base import check_memory, parse_params

    cls = get_planner(name)
    merged = parse_params(cls, {**scenario.planners.get(name, {}), **(overrides or {})}, f"planners.{name}")
    where = f"--param {name}" if overrides else f"{scenario.file}: planners.{name}"
    check_memory(cls, merged, world, where)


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


def info(message: str) -> None:
    print(message, file=sys.stderr)


def warn(message: str) -> None:
    """A warning: one line on stderr; the command goes on."""
    print(f"mavplan: warning: {message}", file=sys.stderr)
