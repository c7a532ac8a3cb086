"""How a mission flies each query: its settings resolved from where they may be given.

A setting comes from the first of: the query itself, the command line (`--end`), the
scenario's ``mission:`` section, and the vehicle's defaults. The defaults: the vehicle's
speed and altitude, the autopilot's own acceptance radius, no hold, the autopilot's yaw
behaviour; a multicopter returns home at the end (``rtl``), a plane circles its goal
(``loiter``, at 1.5 turn radii) and a VTOL lands there (``land``, NAV_VTOL_LAND).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from mavplan.scenario.vehicles import LOITER_RADIUS_FACTOR, flies_as_plane

if TYPE_CHECKING:  # pragma: no cover
    from mavplan.scenario.model import Scenario

DEFAULT_ENDS = {"multicopter": "rtl", "plane": "loiter", "vtol": "land"}


@dataclass(frozen=True)
class LegSettings:
    """Everything the mission builder needs for the waypoints of one query (or transit)."""

    altitude: float  # m above home
    speed: float  # m/s
    acceptance_radius: float = 0.0  # m, NAV_WAYPOINT param2 (0: the autopilot's default)
    hold: float = 0.0  # s, NAV_WAYPOINT param1
    yaw: str | float = "auto"  # "auto" | "path" | a heading in degrees
    end: str = "rtl"
    loiter_radius: float = 0.0  # m (0: the autopilot's default); negative: counter-clockwise
    # A loiter placed by the flight planner (mavplan.fly.plane_end): its centre, local metres,
    # when it is not the goal, and the radii the autopilot flies it between (None: the radius)
    loiter_center: tuple[float, float] | None = None
    loiter_flown: tuple[float, float] | None = None
    end_default: bool = False  # the end is the vehicle type's default, not one asked for


def leg_settings(scenario: "Scenario", query: int | None = None, options=None) -> LegSettings:
    """The settings of ``query`` (None: the scenario's defaults); ``options`` (MissionOptions)
    carry the command line's ``--end`` and a loiter radius."""
    end = getattr(options, "end", None)
    cli_loiter = float(getattr(options, "loiter_radius", 0.0) or 0.0)
    v = scenario.vehicle
    own = scenario.queries[query].mission if query is not None else None
    common = scenario.mission

    def pick(name: str, default):
        for source in (own, common):
            value = getattr(source, name, None) if source is not None else None
            if value is not None:
                return value
        return default

    speed = float(pick("speed", v.speed))
    asked = (own.end if own is not None and own.end is not None else None) or end or common.end
    chosen_end = asked or DEFAULT_ENDS[v.type]
    radius = v.turn_radius(speed)
    loiter_default = round(LOITER_RADIUS_FACTOR * radius, 1) if flies_as_plane(v.type) and radius else 0.0
    own_loiter = own.loiter_radius if own is not None and own.loiter_radius is not None else None
    loiter = own_loiter if own_loiter is not None else (cli_loiter or pick("loiter_radius", 0.0))
    return LegSettings(altitude=scenario.cruise_altitude(query), speed=speed,
                       acceptance_radius=float(pick("acceptance_radius", 0.0)), hold=float(pick("hold", 0.0)),
                       yaw=pick("yaw", "auto"), end=chosen_end,
                       loiter_radius=float(loiter) or loiter_default, end_default=asked is None)


__all__ = ["LegSettings", "leg_settings", "DEFAULT_ENDS"]
