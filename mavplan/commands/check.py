"""`mavplan check`: validate a scenario and summarise it."""

from __future__ import annotations

import argparse

from mavplan.commands.common import add_scenario_argument, load_world


def register(sub) -> None:
    p = sub.add_parser("check", help="validate a scenario and print a summary",
                       description="Validate a scenario file and print its area, obstacles, "
                                   "free-space fraction, whether each query's straight line is blocked, and whether its "
                                   "goal is reachable at all (start and goal in one region of free space).")
    add_scenario_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from mavplan.scenario import CircleObstacle

    scenario, world = load_world(args.scenario)
    v = scenario.vehicle
    o = scenario.origin
    print(f"scenario {scenario.name} ({scenario.file})")
    print(f"origin   lat {o.lat:.7f} lon {o.lon:.7f} alt {o.alt:g} m AMSL")
    print(f"area     {world.area.area:,.1f} m^2, bounds x {world.area.bounds[0]:.1f}..{world.area.bounds[2]:.1f} m, "
          f"y {world.area.bounds[1]:.1f}..{world.area.bounds[3]:.1f} m")
    print(f"vehicle  wingspan {v.wingspan:g} m, altitude {v.altitude:g} m above home, speed {v.speed:g} m/s, "
          f"autopilot {v.autopilot}")
    n_circ = sum(isinstance(ob, CircleObstacle) for ob in scenario.obstacles)
    n_poly = len(scenario.obstacles) - n_circ
    print(f"obstacles {len(scenario.obstacles)} ({_count(n_circ, 'circle')}, {_count(n_poly, 'polygon')})")
    print(f"free space {100 * world.free_fraction:.1f} % of the area (obstacles and boundary grown by "
          f"{world.inflation:g} m)")
    if scenario.rally:
        print(f"rally    {len(scenario.rally)} points")
    starts = np.array([q.start for q in scenario.queries])
    goals = np.array([q.goal for q in scenario.queries])
    free = world.segments_free(starts, goals)
    for i, q in enumerate(scenario.queries):
        d = float(np.hypot(*(np.subtract(q.goal, q.start))))
        state = "clear" if free[i] else "blocked"
        separation = None if free[i] else world.regions.separation(q.start, q.goal)
        reach = "goal reachable" if separation is None else f"goal unreachable: {separation.describe(world)}"
        print(f"query {i}  ({q.start[0]:.1f}, {q.start[1]:.1f}) -> ({q.goal[0]:.1f}, {q.goal[1]:.1f})  "
              f"straight line {d:.1f} m {state}, {reach}")
    return 0


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" + ("" if n == 1 else "s")
