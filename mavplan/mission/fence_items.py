"""Fence items: polygons and circles as MAVLink's NAV_FENCE_* items and back, and a fitted
fence (mavplan.mission.fence_fit) as the items of a mission."""

from __future__ import annotations

from typing import TYPE_CHECKING

from dataclasses import dataclass
from typing import Iterable, Sequence

from mavplan.dialect import MAV
from mavplan.mission.model import CIRCLE_COMMANDS, FENCE, POLYGON_COMMANDS, MissionError, MissionItem
from mavplan.mission.options import MIN_POLYGON_VERTICES

if TYPE_CHECKING:  # pragma: no cover - typing only
    from mavplan.scenario.model import Scenario


@dataclass(frozen=True)
class FenceShape:
    """A fence polygon (vertices lat/lon) or circle, read back from consecutive fence items."""

    kind: str  # "polygon" | "circle"
    inclusion: bool
    points: tuple[tuple[float, float], ...] = ()  # (lat, lon), polygon only
    center: tuple[float, float] | None = None  # (lat, lon), circle only
    radius: float | None = None
    first_seq: int = 0


def fence_shapes(items: Sequence[MissionItem], where: str = "fence") -> list[FenceShape]:
    """Group fence items into polygons and circles, checking vertex counts as autopilots do.

    Polygon vertices "must be sent sequentially, each with param1 set to the total number of
    vertices" (common.xml); ArduPilot's AC_PolyFence_loader::validate_fence refuses anything else.
    Return points and unknown commands are skipped, not shapes.
    """
    out: list[FenceShape] = []
    i = 0
    while i < len(items):
        it = items[i]
        if it.command in POLYGON_COMMANDS:
            n = int(round(it.param1))
            if n < MIN_POLYGON_VERTICES:
                raise MissionError(where, f"{it.describe()}: polygon vertex count {it.param1:g} is below "
                                          f"{MIN_POLYGON_VERTICES}")
            group = items[i:i + n]
            if len(group) < n or any(g.command != it.command or int(round(g.param1)) != n for g in group):
                raise MissionError(where, f"{it.describe()}: expected {n} consecutive vertices of the same "
                                          "polygon with param1 = vertex count")
            out.append(FenceShape("polygon", it.command == MAV.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                                  points=tuple((g.x, g.y) for g in group), first_seq=it.seq))
            i += n
        elif it.command in CIRCLE_COMMANDS:
            out.append(FenceShape("circle", it.command == MAV.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
                                  center=(it.x, it.y), radius=float(it.param1), first_seq=it.seq))
            i += 1
        else:
            i += 1
    return out


def fence_items_from_shapes(shapes: Iterable[FenceShape]) -> list[MissionItem]:
    """Fence items for polygons and circles.

    Frame GLOBAL and autocontinue 0, as MAVSDK's .plan importer makes them: a fence item is
    not flown, so there is nothing to continue to (the same holds for rally points).
    """
    out: list[MissionItem] = []
    for s in shapes:
        if s.kind == "polygon":
            cmd = POLYGON_COMMANDS[0] if s.inclusion else POLYGON_COMMANDS[1]
            n = len(s.points)
            out.extend(MissionItem(seq=0, frame=MAV.MAV_FRAME_GLOBAL, command=cmd, autocontinue=0,
                                   param1=float(n), x=lat, y=lon, mission_type=FENCE) for lat, lon in s.points)
        else:
            cmd = CIRCLE_COMMANDS[0] if s.inclusion else CIRCLE_COMMANDS[1]
            assert s.center is not None and s.radius is not None
            out.append(MissionItem(seq=0, frame=MAV.MAV_FRAME_GLOBAL, command=cmd, autocontinue=0,
                                   param1=float(s.radius), x=s.center[0], y=s.center[1], mission_type=FENCE))
    return out


def fence_items(scenario: Scenario, fitted) -> list[MissionItem]:
    """Fence items for a fitted fence: the area as inclusion polygon, then the exclusion
    polygons, then the exclusion circles (the order a .plan file stores and MAVSDK's importer
    returns them, so both give the same sequence numbers)."""
    import numpy as np

    if fitted is None:
        return []
    frame = scenario.frame
    shapes: list[FenceShape] = []

    def polygon(ring: np.ndarray, inclusion: bool) -> FenceShape:
        lat, lon = frame.to_geodetic(np.asarray(ring, float))
        return FenceShape("polygon", inclusion, points=tuple((float(a), float(b)) for a, b in zip(lat, lon)))

    shapes.append(polygon(fitted.inclusion, True))
    for s in fitted.shapes:
        if s.kind == "polygon":
            shapes.append(polygon(s.ring, False))
        else:
            lat, lon = frame.to_geodetic(np.asarray(s.center, float))
            shapes.append(FenceShape("circle", False, center=(float(lat), float(lon)), radius=float(s.radius)))
    return fence_items_from_shapes(shapes)


__all__ = ["FenceShape", "fence_shapes", "fence_items_from_shapes", "fence_items"]
