"""What a command sends to a vehicle: a mission read from a file (.plan, .waypoints), or built
from a path (a result.json of `mavplan plan`, or a scenario planned on the spot), with the
lists it can carry and a way to build it again for another autopilot."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from mavplan.autopilots import MISSION_AUTOPILOTS
from mavplan.errors import MavplanError
from mavplan.mission.limits import build_checked_mission
from mavplan.mission.options import MissionOptions

ALL = (0, 1, 2)
MISSION_ONLY = (0,)


@dataclass
class MissionSource:
    label: str
    kind: str  # "plan" | "waypoints" | "result" | "scenario"
    mission: Any  # mavplan.mission.model.Mission, built for the input's own autopilot
    fixed_autopilot: bool  # a .plan names its firmware; other inputs can be built for any
    types: tuple[int, ...]  # the lists the input can carry
    scenario: Any = None
    world: Any = None
    path: Any = None  # the smoothed path, local metres (result and scenario inputs)
    options: Any = None
    where: str = ""
    query: int | None = None

    def for_vehicle(self, flavour: str):
        """The mission in the vehicle's flavour ("ardupilot", "px4" or "generic")."""
        from mavplan.mission.model import Mission

        m = self.mission
        if flavour not in MISSION_AUTOPILOTS or flavour == m.autopilot:
            return m
        if self.fixed_autopilot:
            raise MavplanError(f"{self.label}: firmwareType: the plan is for {MISSION_AUTOPILOTS[m.autopilot].title}, "
                               f"but the vehicle is {MISSION_AUTOPILOTS[flavour].title}; export the plan for {flavour} "
                               f"(vehicle.autopilot: {flavour})")
        if self.scenario is not None:

            scenario = dataclasses.replace(self.scenario,
                                           vehicle=dataclasses.replace(self.scenario.vehicle, autopilot=flavour))
            return build_checked_mission(scenario, self.world, self.path, self.options, self.where, query=self.query)
        return Mission.assemble(flavour, m.home, m.planned_items(), m.fence, m.rally, cruise_speed=m.cruise_speed,
                                hover_speed=m.hover_speed, vehicle_type=m.vehicle_type, places=m.places)


def load_source(source: str | Path | None, planner: str | None = None, query: int | None = None, seed: int = 0,
                options: MissionOptions | None = None, with_fence: bool = True,
                warn: Callable[[str], None] | None = None) -> MissionSource:
    """The mission to send from ``source``: a .plan, a .waypoints file, a result.json (the path of
    ``planner`` and ``query``, else the first found) or a scenario (planned with ``planner``;
    None: the built-in one), built with ``options``; ``with_fence`` False when no fence is sent,
    so that none need fit the path. Input errors surface here, before any connection."""
    path = Path(source) if source else Path()
    suffix = path.suffix.lower() if source else ""
    if suffix == ".plan":
        from mavplan.formats.qgc_plan import read_plan

        return MissionSource(str(path), "plan", read_plan(path), True, ALL)
    if suffix == ".waypoints" or suffix == ".txt":
        from mavplan.formats.waypoints import read_waypoints

        return MissionSource(str(path), "waypoints", read_waypoints(path, "ardupilot"), False, MISSION_ONLY)
    from mavplan.planning.results import load_path, read_result_document

    options = options or MissionOptions()
    if not with_fence:
        options = dataclasses.replace(options, fence="none")
    doc = read_result_document(path) if source else None
    if doc is not None and (query is None or planner is None):
        first = _first_found(doc, planner, query)
        if first is not None:
            planner, query = first
    query = 0 if query is None else query
    scenario, world, smoothed = load_path(source, planner, query, seed, warn)
    where = f"{scenario.file}: mission"
    mission = build_checked_mission(scenario, world, smoothed, options, where, query=query)
    return MissionSource(str(path) if source else scenario.file, "result" if doc is not None else "scenario",
                         mission, False, ALL, scenario, world, smoothed, options, where, query)


def _first_found(doc: dict, planner: str | None, query: int | None) -> tuple[str, int] | None:
    """(planner, query) of the first result with a path, of ``planner`` and ``query`` when given."""
    for r in doc.get("results", []):
        if not isinstance(r, dict) or not isinstance(r.get("query"), int) or not isinstance(r.get("planner"), str):
            continue
        if r.get("found", r.get("smoothed") is not None) and (planner is None or r["planner"] == planner) \
                and (query is None or r["query"] == query):
            return r["planner"], r["query"]
    return None


__all__ = ["MissionSource", "load_source", "ALL", "MISSION_ONLY"]
