"""What a mission may hold and how it is built: the autopilots' item limits and the options
the command line chooses (end, altitude frame, fence and its margin, speed item, limits)."""

from __future__ import annotations

from dataclasses import dataclass

from mavplan.mission.model import ALT_FRAMES, ENDS, FENCE_MODES, MissionError


@dataclass(frozen=True)
class Limits:
    """How many items an autopilot stores; every one is checked before a file is written."""

    max_mission_items: int
    max_fence_items: int
    max_polygon_vertices: int
    max_rally_items: int


# Defaults per autopilot, from the firmware sources (override on the command line):
# - PX4 mission: Kconfig NUM_MISSION_ITEMS_SUPPORTED "default 500" (src/modules/dataman/Kconfig).
#   PX4 fence: DM_KEY_FENCE_POINTS_MAX = 64 and rally DM_KEY_SAFE_POINTS_MAX = 8
#   (src/modules/dataman/dataman.h, non-constrained boards).
# - ArduPilot mission: AP_Mission::num_commands_max() is storage/15 bytes, board dependent,
#   and counts home; 500 is a conservative default. ArduPilot fence:
#   AC_PolyFence_loader::max_items() = MIN(255, storage / 8) and AC_PolyFenceItem::vertex_count
#   is a uint8_t (libraries/AC_Fence/AC_PolyFence_loader.*): 255 is the firmware's hard cap
#   for both; smaller boards store fewer (the source notes "84 items on PixHawk"), which
#   --max-fence-items 84 checks. ArduPilot rally storage is board dependent too.
DEFAULT_LIMITS = {
    "px4": Limits(max_mission_items=500, max_fence_items=64, max_polygon_vertices=64, max_rally_items=8),
    "ardupilot": Limits(max_mission_items=500, max_fence_items=255, max_polygon_vertices=255, max_rally_items=10),
}
MAX_FENCE_MARGIN_M = 100.0  # ArduPilot's FENCE_MARGIN @Range 1 10; beyond 100 m no street fits
MIN_POLYGON_VERTICES = 3  # common.xml MAV_CMD_NAV_FENCE_POLYGON_VERTEX_*: "Minimum of 3 vertices"


@dataclass(frozen=True)
class MissionOptions:
    """What `--end`, `--alt-frame`, `--fence`, `--speed-item` and the `--max-*` flags chose."""

    end: str | None = None  # None: the query's, the scenario's or the vehicle's default (mavplan.scenario.legs)
    loiter_radius: float = 0.0  # end="loiter": circle radius, m (0: the autopilot's default)
    alt_frame: str = "relative"
    fence: str = "raw"
    speed_item: bool = True
    max_items: int | None = None
    max_fence_items: int | None = None
    max_polygon_vertices: int | None = None
    max_rally_items: int | None = None
    # m every fence edge keeps from the route, or "auto": the largest up to ArduPilot's
    # FENCE_MARGIN default of 2 m that the route leaves (mavplan.mission.fence_fit.auto_margin)
    fence_margin: float | str = "auto"

    def __post_init__(self) -> None:
        for name, value, allowed in (("end", self.end or "rtl", ENDS), ("alt_frame", self.alt_frame, tuple(ALT_FRAMES)),
                                     ("fence", self.fence, FENCE_MODES)):
            if value not in allowed:
                raise MissionError("options", f"{name} must be one of {', '.join(allowed)}, got {value!r}")
        for name in ("max_items", "max_fence_items", "max_polygon_vertices", "max_rally_items"):
            value = getattr(self, name)
            if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 0):
                raise MissionError("options", f"{name} must be a non-negative integer, got {value!r}")
        if self.fence_margin != "auto" and (isinstance(self.fence_margin, bool)
                                            or not isinstance(self.fence_margin, (int, float))
                                            or not 0 <= self.fence_margin <= MAX_FENCE_MARGIN_M):
            raise MissionError("options", f"--fence-margin must be auto or 0 to {MAX_FENCE_MARGIN_M:g} m, "
                                          f"got {self.fence_margin!r}")

    def limits(self, autopilot: str) -> Limits:
        base = DEFAULT_LIMITS[autopilot]
        return Limits(
            self.max_items if self.max_items is not None else base.max_mission_items,
            self.max_fence_items if self.max_fence_items is not None else base.max_fence_items,
            self.max_polygon_vertices if self.max_polygon_vertices is not None else base.max_polygon_vertices,
            self.max_rally_items if self.max_rally_items is not None else base.max_rally_items,
        )


__all__ = ["Limits", "DEFAULT_LIMITS", "MissionOptions", "MAX_FENCE_MARGIN_M", "MIN_POLYGON_VERTICES"]
