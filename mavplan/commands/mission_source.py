"""FILE|SCENARIO for the commands that send a mission: a .plan, a .waypoints file, a mavplan
result.json, or a scenario planned on the spot. Input errors surface here, before any
connection is opened."""

from __future__ import annotations

import argparse
import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mavplan.errors import MavplanError
from mavplan.flags import add_mission_arguments, whole_number

ALL = (0, 1, 2)
MISSION_ONLY = (0,)


@dataclass
class MissionSource:
    label: str
    kind: str  # "plan" | "waypoints" | "result" | "scenario"
    mission: Any  # mavplan.mission.Mission, built for the input's own autopilot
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
        from mavplan.mission import Mission

        m = self.mission
        if flavour not in ("ardupilot", "px4") or flavour == m.autopilot:
            return m
        if self.fixed_autopilot:
            names = {"ardupilot": "ArduPilot", "px4": "PX4"}
            raise MavplanError(f"{self.label}: firmwareType: the plan is for {names[m.autopilot]}, but the vehicle is "
                               f"{names[flavour]}; export the plan for {flavour} (vehicle.autopilot: {flavour})")
        if self.scenario is not None:
            from mavplan.commands.common import build_checked_mission

            scenario = dataclasses.replace(self.scenario,
                                           vehicle=dataclasses.replace(self.scenario.vehicle, autopilot=flavour))
            return build_checked_mission(scenario, self.world, self.path, self.options, self.where, query=self.query)
        return Mission.assemble(flavour, m.home, m.planned_items(), m.fence, m.rally, cruise_speed=m.cruise_speed,
                                hover_speed=m.hover_speed, vehicle_type=m.vehicle_type)


def chosen_types(args: argparse.Namespace, source: MissionSource) -> tuple[int, ...]:
    """The lists --type picks from what the input holds (a .waypoints file holds only the mission)."""
    from mavplan.commands.mavlink_common import selected_types
    from mavplan.mavlink.results import TYPE_NAMES

    types = selected_types(args.type, source.types)
    if any(t not in source.types for t in types):
        missing = ", ".join(TYPE_NAMES[t] for t in types if t not in source.types)
        raise MavplanError(f"{source.label}: a {source.kind} file holds only the mission, not the {missing} "
                           "(--type mission, or use a .plan)")
    return types


def add_source_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("source", metavar="FILE|SCENARIO",
                   help="a .plan, a .waypoints file, a mavplan result.json, or a scenario to plan now")
    g = p.add_argument_group("planning (result.json and scenario inputs)")
    g.add_argument("--planner", default=None, metavar="NAME",
                   help="planner to run on a scenario (default prm), or whose path to take from a result.json "
                        "(default: the first found)")
    g.add_argument("--query", type=int, default=None, metavar="N", help="query index (default: the first)")
    g.add_argument("--seed", type=whole_number, default=0, metavar="S", help="random seed when planning (default 0)")
    add_mission_arguments(p, with_formats=False)


def load_source(args: argparse.Namespace) -> MissionSource:
    path = Path(args.source)
    suffix = path.suffix.lower()
    if suffix == ".plan":
        from mavplan.formats.qgc_plan import read_plan

        return MissionSource(str(path), "plan", read_plan(path), True, ALL)
    if suffix == ".waypoints" or suffix == ".txt":
        from mavplan.formats.waypoints import read_waypoints

        return MissionSource(str(path), "waypoints", read_waypoints(path, "ardupilot"), False, MISSION_ONLY)
    # Only a result or a scenario needs the planner's modules (numpy, shapely, pyproj).
    from mavplan.commands.common import build_checked_mission
    from mavplan.commands.export import _result_document, load_path
    from mavplan.export import mission_options_from_args

    options = mission_options_from_args(args)
    if getattr(args, "type", None) in ("mission", "rally"):  # no fence is sent: none need fit the path
        options = dataclasses.replace(options, fence="none")
    doc = _result_document(path)
    shim = argparse.Namespace(source=args.source, planner=args.planner, query=args.query, seed=args.seed)
    if doc is not None and (shim.query is None or shim.planner is None):
        first = _first_found(doc, args.planner, args.query)
        if first is not None:
            shim.planner, shim.query = first
    if shim.query is None:
        shim.query = 0
    scenario, world, smoothed = load_path(shim)
    where = f"{scenario.file}: mission"
    mission = build_checked_mission(scenario, world, smoothed, options, where, query=shim.query)
    return MissionSource(str(path) if args.source else scenario.file, "result" if doc is not None else "scenario",
                         mission, False, ALL, scenario, world, smoothed, options, where, shim.query)


def _first_found(doc: dict, planner: str | None, query: int | None) -> tuple[str, int] | None:
    """(planner, query) of the first result with a path, of ``planner`` and ``query`` when given."""
    for r in doc.get("results", []):
        if not isinstance(r, dict) or not isinstance(r.get("query"), int) or not isinstance(r.get("planner"), str):
            continue
        if r.get("found", r.get("smoothed") is not None) and (planner is None or r["planner"] == planner) \
                and (query is None or r["query"] == query):
            return r["planner"], r["query"]
    return None
