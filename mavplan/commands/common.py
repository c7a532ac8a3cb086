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

    from mavplan.mission import Mission, MissionOptions
    from mavplan.scenario import Scenario
    from mavplan.world import World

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
    from mavplan.scenario import load_scenario
    from mavplan.world import World, check_queries

    from mavplan.progress import step

    scenario = load_scenario(path)
    check_planner_settings(scenario)
    with step("building free space"):
        world = World.from_scenario(scenario)
    check_queries(world, scenario)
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


def build_checked_mission(scenario: Scenario, world: World | None, path_xy: np.ndarray, options: MissionOptions,
                          where: str) -> Mission:
    """build_mission, with the item limits checked here: the message says which limit was
    used (a flag's value or the autopilot's default) and what would make the mission fit."""
    from mavplan.mission import build_mission

    relaxed = dataclasses.replace(options, max_items=_NO_LIMIT, max_fence_items=_NO_LIMIT,
                                  max_polygon_vertices=_NO_LIMIT, max_rally_items=_NO_LIMIT)
    mission = build_mission(scenario, path_xy, relaxed, world=world)
    check_mission_limits(scenario, mission, options, where)
    return mission


def check_mission_limits(scenario: Scenario, mission: Mission, options: MissionOptions, where: str) -> None:
    from mavplan.mission import fence_shapes
    from mavplan.scenario import PolygonObstacle

    limits = options.limits(mission.autopilot)
    autopilot = mission.autopilot

    def source(flag: str, given: int | None) -> str:
        return f"set by {flag}" if given is not None else f"the {autopilot} default; {flag} changes it"

    fence_help = {"raw": "--fence none leaves the fence out",
                  "inflated": "--fence raw needs fewer items, --fence none leaves the fence out",
                  "none": ""}[options.fence]
    n = len(mission.mission)
    if n > limits.max_mission_items:
        raise MavplanError(f"{where}: the mission has {n} items, more than the limit of {limits.max_mission_items} "
                           f"({source('--max-items', options.max_items)}); use a larger --max-items if the "
                           "vehicle stores more")
    n = len(mission.fence)
    if n > limits.max_fence_items:
        raise MavplanError(f"{where}: the fence has {n} items, more than the limit of {limits.max_fence_items} "
                           f"({source('--max-fence-items', options.max_fence_items)}); {fence_help}, or use a "
                           "larger --max-fence-items if the vehicle stores more")
    n = len(mission.rally)
    if n > limits.max_rally_items:
        raise MavplanError(f"{where}: the scenario has {n} rally points, more than the limit of "
                           f"{limits.max_rally_items} ({source('--max-rally-items', options.max_rally_items)}); "
                           "use a larger --max-rally-items if the vehicle stores more")
    polygons = [s for s in fence_shapes(mission.fence, where) if s.kind == "polygon"]
    # build_fence writes the area first, then the polygon obstacles in scenario order.
    names = ["the area", *(ob.source for ob in scenario.obstacles if isinstance(ob, PolygonObstacle))]
    for i, shape in enumerate(polygons):
        n = len(shape.points)
        if n > limits.max_polygon_vertices:
            what = names[i] if i < len(names) else f"fence polygon at item {shape.first_seq}"
            raise MavplanError(f"{where}: the fence polygon of {what} has {n} vertices, more than the limit of "
                               f"{limits.max_polygon_vertices} "
                               f"({source('--max-fence-vertices', options.max_polygon_vertices)}); "
                               f"{fence_help}, or use a larger --max-fence-vertices if the vehicle allows it")


def check_fence_fits(scenario: Scenario, world: World, options: MissionOptions) -> None:
    """Before planning: the fence and rally points do not depend on the path, so a fence
    that cannot fit fails now, not after a long planning run. The shortest possible mission
    (each query's straight line) is checked too."""
    import numpy as np

    q = scenario.queries[0]
    build_checked_mission(scenario, world, np.array([q.start, q.goal], float), options, f"{scenario.file}: mission")


def info(message: str) -> None:
    print(message, file=sys.stderr)
