"""A multicopter mission that stops at every corner: a hold time (NAV_WAYPOINT param1) makes
ArduCopter and PX4 come to rest on the waypoint instead of rounding the corner towards the
obstacle it turns round, and makes the mission's timing that of straight runs between stops
(mavplan.planning.fleet predicts fleets with it). docs/flying.md has the measurements."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from mavplan.mission.model import MAV, Mission
from mavplan.mission.options import MissionOptions

if TYPE_CHECKING:  # pragma: no cover
    from mavplan.scenario.model import Scenario
    from mavplan.world.free_space import World

CORNER_DEG = 2.0  # turns sharper than this get a stop: a run of gentle turns round a grown corner adds up
DEFAULT_CORNER_HOLD_S = 1.0
# Acceptance radius at a corner stop (NAV_WAYPOINT param2): PX4 switches to the next waypoint,
# and starts rounding the corner, once within it (its default, NAV_ACC_RAD, is 2 m);
# ArduCopter ignores it and stops on the point.
CORNER_ACCEPT_M = 0.3


def corner_turns(path: np.ndarray) -> np.ndarray:
    """Heading change at each point of the path (radians; 0 at both ends)."""
    out = np.zeros(len(path))
    if len(path) < 3:
        return out
    d1 = path[1:-1] - path[:-2]
    d2 = path[2:] - path[1:-1]
    a = np.arctan2(d1[:, 1], d1[:, 0])
    b = np.arctan2(d2[:, 1], d2[:, 0])
    out[1:-1] = np.abs((b - a + np.pi) % (2 * np.pi) - np.pi)
    return out


def stopping_mission(scenario: "Scenario", world: "World", path: np.ndarray, options: MissionOptions, hold: float,
                     legs=None, query: int | None = None) -> Mission:
    """The mission of ``path`` (mavplan.mission.builder), stopping ``hold`` seconds at every
    corner sharper than CORNER_DEG, on the way out and on a fly-back for RTL."""
    from mavplan.mission.builder import build_mission

    return hold_corners(build_mission(scenario, path, options, world=world, legs=legs, query=query), path, hold)


def hold_corners(mission: Mission, path: np.ndarray, hold: float) -> Mission:
    """``mission`` (of ``path``, its points at ``mission.point_seq``) with a stop of ``hold``
    seconds at every corner sharper than CORNER_DEG, on the way out and on a fly-back for RTL."""
    if hold <= 0:
        return mission
    turns = corner_turns(path)
    items = mission.mission
    for i, turn in enumerate(turns):
        k = int(mission.point_seq[i])
        if turn > math.radians(CORNER_DEG) and k >= 0 and items[k].command == MAV.MAV_CMD_NAV_WAYPOINT:
            items[k] = items[k].replace(param1=max(float(hold), items[k].param1), param2=CORNER_ACCEPT_M)
    # the fly-back for RTL (when there is one) passes the same corners the other way
    last = int(mission.point_seq[len(path) - 1])
    back = [k for k in range(last + 1, len(items)) if items[k].command == MAV.MAV_CMD_NAV_WAYPOINT]
    for j, k in enumerate(back):
        i = len(path) - 2 - j
        if 0 < i < len(path) - 1 and turns[i] > math.radians(CORNER_DEG):
            items[k] = items[k].replace(param1=max(float(hold), items[k].param1), param2=CORNER_ACCEPT_M)
    return mission


__all__ = ["stopping_mission", "hold_corners", "corner_turns", "CORNER_DEG", "CORNER_ACCEPT_M", "DEFAULT_CORNER_HOLD_S"]
