"""A mission checked against everything an autopilot would refuse, before a file is written
or an upload begins: the item limits, each item as MAVLink defines it, fence polygon sizes,
and the frames PX4 refuses."""

from __future__ import annotations

from mavplan.autopilots import autopilot
from mavplan.dialect import MAV
from mavplan.mission.fence_items import fence_shapes
from mavplan.mission.item_checks import item_problem, name_of
from mavplan.mission.model import FRAME_SYNONYMS, Mission, MissionError, MissionItem
from mavplan.mission.options import DEFAULT_LIMITS, MIN_POLYGON_VERTICES, Limits


def check_mission(mission: Mission, limits: Limits | None = None, where: str = "mission") -> None:
    """Everything an autopilot would refuse, as one clear error, before anything is written."""
    limits = limits or DEFAULT_LIMITS[mission.autopilot]
    for items, limit, flag, kind, hint in (
            (mission.mission, limits.max_mission_items, "--max-items", "mission", ""),
            (mission.fence, limits.max_fence_items, "--max-fence-items", "fence",
             "; --fence none leaves the fence out"),
            (mission.rally, limits.max_rally_items, "--max-rally-items", "rally", "")):
        if len(items) > limit:
            raise MissionError(where, f"the {kind} has {len(items)} items, more than the limit of {limit} for "
                                      f"{mission.autopilot} ({flag} N if this vehicle stores more{hint})")
    for it in (*mission.mission, *mission.fence, *mission.rally):
        check_item(it, where)
    for shape in fence_shapes(mission.fence, where):
        if shape.kind == "polygon":
            check_polygon_size(len(shape.points), limits, where, f"fence polygon at item {shape.first_seq}")
    rules = autopilot(mission.autopilot)
    if not rules.terrain_frames:
        for it in mission.mission:
            if FRAME_SYNONYMS.get(it.frame, it.frame) == MAV.MAV_FRAME_GLOBAL_TERRAIN_ALT:
                raise MissionError(where, f"{it.describe()}: {rules.title} rejects terrain-relative frames "
                                          "(MAV_MISSION_UNSUPPORTED_FRAME); use --alt-frame relative or amsl")


def check_polygon_size(n: int, limits: Limits, where: str, what: str) -> None:
    if n < MIN_POLYGON_VERTICES:
        raise MissionError(where, f"{what} has {n} vertices; a fence polygon needs at least {MIN_POLYGON_VERTICES}")
    if n > limits.max_polygon_vertices:
        raise MissionError(where, f"{what} has {n} vertices, more than the {limits.max_polygon_vertices} a fence "
                                  "polygon may have (--max-fence-vertices N if this vehicle takes more)")


def check_item(it: MissionItem, where: str = "mission") -> None:
    """An item that MISSION_ITEM_INT carries as MAVLink defines it (mavplan.mission.item_checks), or one
    clear error that names the item and the field."""
    found = item_problem(it)
    if found is not None:
        attr, problem = found
        raise MissionError(where, f"{it.describe()}: {name_of(it, attr)} {problem}")


__all__ = ["check_mission", "check_polygon_size", "check_item"]
