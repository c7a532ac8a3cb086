"""A mission read as a fleet member's route (mavplan.planning.fleet.route), and a schedule's
holds written back into it.

The route is what the autopilot flies from the items themselves: NAV_TAKEOFF's altitude, the
speed of each DO_CHANGE_SPEED (until the first, the autopilot's default), every NAV_WAYPOINT
with its hold (a copter comes to rest at a waypoint with a hold, and at the last one before
its end), and the end: NAV_LAND, NAV_RETURN_TO_LAUNCH, a loiter (a copter hovers), or none.

A hold on a waypoint's vertex goes into its NAV_WAYPOINT param1 (the longer of it and what is
there); a hold between two waypoints is a new NAV_WAYPOINT there, before the next waypoint's
item (after any DO item that sets the leg's speed), with the next waypoint's altitude, frame
and yaw. ArduPilot keeps whole seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mavplan.frame import LocalFrame
from mavplan.mission.model import MAV, MISSION, Mission, MissionItem, renumber
from mavplan.planning.fleet.kinematics import Kinematics, kinematics_for
from mavplan.planning.fleet.route import HOVER, LAND, RTL, Route, Waypoint, build_route

STOP_ACCEPT_M = 0.3  # NAV_WAYPOINT param2 at a hold (as mavplan.mission.corner_stops' corners)
END_COMMANDS = {MAV.MAV_CMD_NAV_LAND: LAND, MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH: RTL, MAV.MAV_CMD_NAV_LOITER_UNLIM: HOVER}


@dataclass
class MissionRoute:
    """A mission's route, and the mission item of each route vertex that is a waypoint."""

    route: Route
    item_of_vertex: dict[int, int]  # route vertex -> mission seq of its NAV_WAYPOINT


def route_of_mission(name: str, mission: Mission, frame: LocalFrame, kin: Kinematics | None = None,
                     default_speed: float | None = None) -> MissionRoute:
    """The route a multicopter flies ``mission`` along (home: the mission's home)."""
    kin = kin or kinematics_for(mission.autopilot)
    items = mission.mission
    first = 1 if mission.has_home_item else 0
    home = np.asarray(frame.to_local(mission.home.lat, mission.home.lon), float).reshape(2)
    ground = mission.home.alt

    def height(it: MissionItem) -> float:
        return it.z - ground if it.frame in (MAV.MAV_FRAME_GLOBAL, MAV.MAV_FRAME_GLOBAL_INT) else it.z

    altitude, speed = None, default_speed or kin.rtl_speed
    waypoints: list[Waypoint] = []
    seqs: list[int] = []
    end = HOVER
    for seq in range(first, len(items)):
        it = items[seq]
        if it.command == MAV.MAV_CMD_NAV_TAKEOFF:
            altitude = height(it)
        elif it.command == MAV.MAV_CMD_DO_CHANGE_SPEED and it.param2 > 0:
            speed = float(it.param2)
        elif it.command == MAV.MAV_CMD_NAV_WAYPOINT:
            xy = np.asarray(frame.to_local(it.x, it.y), float).reshape(2)
            waypoints.append(Waypoint((float(xy[0]), float(xy[1])), height(it), speed, it.param1 > 0,
                                      float(it.param1)))
            seqs.append(seq)
        elif it.command in END_COMMANDS:
            end = END_COMMANDS[it.command]
            if it.command != MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH:
                xy = np.asarray(frame.to_local(it.x, it.y), float).reshape(2)
                last = waypoints[-1] if waypoints else None
                if last is None or math.hypot(xy[0] - last.xy[0], xy[1] - last.xy[1]) > 1e-3:
                    z = last.z if last is not None else (altitude or 0.0)
                    waypoints.append(Waypoint((float(xy[0]), float(xy[1])), z, speed, True, 0.0))
                    seqs.append(-1)
            break
    if waypoints:  # a copter comes to rest at its last waypoint before the end
        waypoints[-1] = Waypoint(waypoints[-1].xy, waypoints[-1].z, waypoints[-1].speed, True, waypoints[-1].hold)
    route = build_route(name, (float(home[0]), float(home[1])), altitude if altitude is not None else 0.0, waypoints,
                        end, kin)
    return MissionRoute(route, {int(v): s for v, s in zip(route.waypoint_vertex, seqs) if s >= 0})


def insert_holds(mission: Mission, frame: LocalFrame, mroute: MissionRoute, holds: dict[float, float]) -> list[int]:
    """Write ``holds`` (route arc length -> seconds, 0: a stop) into ``mission``; returns the
    mission seq of each hold's item, in the order of the holds' arc lengths. ``mission.point_seq``
    is moved on past inserted items."""
    route = mroute.route
    items = list(mission.mission)
    placed: list[tuple[float, int]] = []  # holds on existing waypoints: (s, seq)
    new: dict[int, list[tuple[float, MissionItem]]] = {}  # new waypoints, by the seq they go before
    for at, seconds in sorted(holds.items()):
        whole = float(math.ceil(seconds - 1e-9))
        k = int(np.argmin(np.abs(route.s - at)))
        if abs(route.s[k] - at) < 1e-6 and k in mroute.item_of_vertex:
            seq = mroute.item_of_vertex[k]
            old = items[seq]
            items[seq] = old.replace(param1=max(float(old.param1), whole),
                                     param2=STOP_ACCEPT_M if old.param1 <= 0 else old.param2)
            placed.append((at, seq))
            continue
        after = int(np.searchsorted(route.s, at, side="right"))  # the vertex after the hold
        seq = mroute.item_of_vertex[next(v for v in range(after, len(route.s)) if v in mroute.item_of_vertex)]
        before = seq
        while before - 1 >= 0 and items[before - 1].command == MAV.MAV_CMD_DO_CHANGE_SPEED:
            before -= 1  # the leg's speed is set before the hold, as it was before the waypoint
        lat, lon = frame.to_geodetic(route.at(np.array([at]))[0, :2])
        new.setdefault(before, []).append((at, items[seq].replace(x=float(lat), y=float(lon), param1=whole,
                                                                  param2=STOP_ACCEPT_M, param3=0.0)))
    out: list[MissionItem] = []
    moved: dict[int, int] = {}  # old seq -> new seq
    where: dict[float, int] = {}
    for seq, it in enumerate(items):
        for at, item in sorted(new.get(seq, []), key=lambda x: x[0]):
            where[at] = len(out)
            out.append(item)
        moved[seq] = len(out)
        out.append(it)
    where.update({at: moved[seq] for at, seq in placed})
    mission.mission = renumber(out, MISSION, current_at=1 if mission.has_home_item else 0)
    if mission.point_seq is not None:
        mission.point_seq = np.asarray([moved.get(int(p), int(p)) if p >= 0 else int(p) for p in mission.point_seq])
    for k, seq in list(mroute.item_of_vertex.items()):
        mroute.item_of_vertex[k] = moved[seq]
    return [where[at] for at in sorted(where)]


__all__ = ["MissionRoute", "route_of_mission", "insert_holds", "STOP_ACCEPT_M"]
