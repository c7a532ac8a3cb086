"""What planning starts from: a scenario loaded and checked whole (its schema, its planner
settings, the geometry of its ends) with its world built, and planner parameters checked
against the machine's memory before anything is built."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Callable

from mavplan.errors import ScenarioError

if TYPE_CHECKING:  # pragma: no cover
    from mavplan.scenario.model import Scenario
    from mavplan.world.free_space import World


def load_world(path: str | Path | None, warn: Callable[[str], None] | None = None) -> tuple[Scenario, World]:
    """Load and fully validate a scenario (schema, planner settings, geometry) and build its world;
    its legal but doubtful settings go to ``warn``, one line each."""
    from mavplan.scenario.files import load_scenario
    from mavplan.scenario.model import scenario_warnings
    from mavplan.world.checks import check_fleet, check_queries
    from mavplan.world.free_space import World

    from mavplan.progress import step

    scenario = load_scenario(path)
    check_planner_settings(scenario)
    with step("building free space"):
        world = World.from_scenario(scenario)
    check_queries(world, scenario)
    check_fleet(world, scenario)
    for line in scenario_warnings(scenario):
        if warn is not None:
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


def choose_indices(text: str, count: int, flag: str, what: str, plural: str | None = None) -> list[int]:
    """``--query N|all`` (``--survey N|all``) -> the indices, or the error that names how many
    ``what`` (query, survey) the scenario has."""
    from mavplan.errors import MavplanError

    if str(text) == "all":
        return list(range(count))
    try:
        index = int(text)
    except ValueError:
        raise MavplanError(f"{flag}: expected a {what} index or 'all', got {text!r}") from None
    if not 0 <= index < count:
        raise MavplanError(f"{flag}: index {index} out of range (the scenario has {count} {plural or what + 's'}"
                           f"{f': 0..{count - 1}' if count else ''})")
    return [index]


__all__ = ["load_world", "check_planner_settings", "check_planner_memory", "choose_indices"]
