"""A fleet's missions, planned together: each vehicle's flight as `mavplan fly` flies it (from
where it stands through its queries, with the tracking margin and a stop at every corner:
mavplan.fly.plan), read as a route (mavplan.mission.fleet_route), the stretches the routes
share, the schedule that keeps every pair apart (mavplan.planning.fleet), and the schedule's
holds written into the missions.

`mavplan plan` plans a fleet standing at its first starts and writes these missions;
`mavplan fly` plans it from where the vehicles stand and flies them, holding at run time the
vehicles that would enter a stretch out of turn (mavplan.fly.fleet_watch).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mavplan.mission.options import MissionOptions


@dataclass
class MemberPlan:
    member: Any  # FleetVehicle
    scenario: Any  # the scenario as this member flies it (its own vehicle)
    flight: Any  # FlightPlan
    mroute: Any  # MissionRoute, after the holds
    autopilot: str
    holds: dict[float, float] = field(default_factory=dict)  # route arc length -> seconds
    hold_seqs: list[int] = field(default_factory=list)  # their mission items

    @property
    def name(self) -> str:
        return self.member.name


@dataclass
class FleetPlan:
    scenario: Any
    members: list[MemberPlan]
    routes: list[Any]  # the routes the schedule was made for (before its holds)
    links: list[Any]
    schedule: Any
    closest: Any  # Closest, predicted
    notes: list[str] = field(default_factory=list)

    def member(self, name: str) -> MemberPlan:
        return next(m for m in self.members if m.name == name)

    def to_json(self) -> dict[str, Any]:
        """result.json's fleet keys: the vehicles, their holds, the predicted separation, the makespan."""
        sch, sep = self.schedule, self.scenario.separation
        out: dict[str, Any] = {"fleet": [], "separation": {"horizontal_m": sep.horizontal_m, "vertical_m": sep.vertical_m}}
        for k, m in enumerate(self.members):
            route, tl = self.routes[k], sch.timelines[k]
            holds = []
            for (at, seconds), seq in zip(sorted(m.holds.items()), m.hold_seqs):
                p = route.at(np.array([at]))[0]
                holds.append({"x": round(float(p[0]), 3), "y": round(float(p[1]), 3), "seconds": float(seconds),
                              "seq": int(seq), "at_s": round(float(tl.enter(at)) if at > 0 else 0.0, 2)})
            v = m.member.vehicle
            out["fleet"].append({
                "name": m.name, "queries": list(m.member.queries), "autopilot": m.autopilot, "sysid": m.member.sysid,
                "start_delay_s": float(sch.start_delays[k]), "holds": holds, "altitude_m": float(v.altitude),
                "speed_m_s": float(m.flight.planning_scenario.vehicle.speed), "wingspan_m": float(v.wingspan),
                "route_m": round(float(route.length), 2), "predicted_end_s": round(tl.end_time, 2),
                "alone_s": round(float(sch.solo[k]), 2), "mission_items": len(m.flight.mission.mission)})
        c = self.closest
        names = [m.name for m in self.members]
        out["min_separation_m"] = None if c is None else round(float(c.distance), 3)
        out["min_separation"] = None if c is None else {
            "pair": [names[c.pair[0]], names[c.pair[1]]], "t": round(c.t, 2),
            "where": [[round(v, 3) for v in c.where[0]], [round(v, 3) for v in c.where[1]]]}
        out["makespan_s"] = round(float(sch.makespan), 2)
        out["longest_alone_s"] = round(float(max(sch.solo)), 2)
        out["stretches"] = [{
            "first": names[o.first.vehicle], "second": names[o.second.vehicle],
            "routes_apart_m": round(o.link.distance, 3), "near": [round(v, 3) for v in o.link.where_a],
            "first_leaves_s": _round(sch.timelines[o.first.vehicle].leave(o.first.s1)),
            "second_enters_s": _round(sch.timelines[o.second.vehicle].enter(o.second.s0)),
            "gate": _gate(self.routes[o.second.vehicle], o.gate)} for o in sch.orders]
        return out


def _round(t: float) -> float | None:
    return round(float(t), 2) if np.isfinite(t) else None


def _gate(route, gate) -> dict[str, Any]:
    p = route.at(np.array([gate.s]))[0]
    return {"x": round(float(p[0]), 3), "y": round(float(p[1]), 3), "stop": bool(gate.stop)}


def plan_fleet(scenario, planner: str = "prm", positions: dict[str, np.ndarray] | None = None,
               autopilots: dict[str, str] | None = None, options: MissionOptions = MissionOptions(),
               margin: float | None = None, corner_hold_s: float | None = None, seed: int = 0,
               params: dict | None = None) -> FleetPlan:
    """Plan every member's flight from ``positions`` (default: its first query's start) for
    ``autopilots`` (default: its vehicle's), then the schedule; raises NoSchedule (exit 3) with
    the pair and the place when none keeps the separation."""
    from mavplan.fly.plan import plan_flight
    from mavplan.mission.fleet_route import insert_holds, route_of_mission
    from mavplan.planning.fleet.kinematics import kinematics_for
    from mavplan.planning.fleet.schedule import schedule_fleet
    from mavplan.planning.fleet.separation import buffered_conflicts, closest_approach
    from mavplan.planning.fleet.stretches import shared_stretches
    from mavplan.scenario.fleet import member_scenario

    sep = scenario.separation
    members: list[MemberPlan] = []
    for member in scenario.fleet:
        own = member_scenario(scenario, member)
        autopilot = (autopilots or {}).get(member.name, member.vehicle.autopilot)
        here = (positions or {}).get(member.name)
        here = np.asarray(scenario.queries[member.queries[0]].start if here is None else here, float)
        flight = plan_flight(own, planner, list(member.queries), here, autopilot, options, margin, corner_hold_s,
                             False, seed, params)
        mroute = route_of_mission(member.name, flight.mission, scenario.frame, kinematics_for(autopilot))
        members.append(MemberPlan(member, own, flight, mroute, autopilot))
    routes = [m.mroute.route for m in members]
    links = shared_stretches(routes, sep.horizontal_m, sep.vertical_m)
    schedule = schedule_fleet(routes, links)
    for m, holds in zip(members, schedule.holds):
        m.holds = dict(holds)
        m.hold_seqs = insert_holds(m.flight.mission, scenario.frame, m.mroute, m.holds)
    conflicts = buffered_conflicts(schedule.timelines, sep.horizontal_m, sep.vertical_m)
    if conflicts:  # the stretches and the schedule rule this out: a fault, never hidden
        c = conflicts[0]
        raise RuntimeError(f"fleet schedule fault: {routes[c.pair[0]].name} and {routes[c.pair[1]].name} could come "
                           f"{c.distance:.2f} m apart at {c.where[0]} (predicted times {c.t})")
    plan = FleetPlan(scenario, members, routes, links, schedule, closest_approach(schedule.timelines, sep.vertical_m))
    for m in members:
        plan.notes += [f"{m.name}: {n}" for n in m.flight.notes]
    return plan


def timeout_for(plan: FleetPlan, k: int) -> float:
    """Vehicle seconds member ``k``'s flight may take: twice its predicted end, plus a minute."""
    return 2.0 * float(plan.schedule.timelines[k].end_time) + 60.0


def member_result_entries(plan: FleetPlan, planner: str) -> list[dict[str, Any]]:
    """result.json's ``results``: every query each member flies, as the result contract has it."""
    from mavplan.planners.graph import path_length

    out = []
    for m in plan.members:
        for leg in m.flight.legs:
            if leg.kind != "query":
                continue
            q = plan.scenario.queries[leg.query]
            path = np.asarray(leg.path, float)
            out.append({"query": leg.query, "planner": planner, "found": True, "vehicle": m.name,
                        "start": list(q.start), "goal": list(q.goal), "path": None, "smoothed": path.tolist(),
                        "length_m": None, "smoothed_length_m": float(path_length(path)),
                        "min_clearance_m": float(m.flight.world.path_clearance(path)) if m.flight.world.obstacles
                        else None, "build_s": 0.0, "query_s": 0.0, "smooth_s": 0.0, "roadmap": None})
    return sorted(out, key=lambda r: r["query"])


__all__ = ["FleetPlan", "MemberPlan", "plan_fleet", "timeout_for", "member_result_entries"]
