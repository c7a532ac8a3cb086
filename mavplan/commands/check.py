"""`mavplan check`: validate a scenario and summarise it."""

from __future__ import annotations

import argparse

from mavplan.commands.common import load_world
from mavplan.commands.flags import add_scenario_argument


def register(sub) -> None:
    p = sub.add_parser("check", help="validate a scenario and print a summary",
                       description="Validate a scenario file and print its area, obstacles, "
                                   "free-space fraction, whether each query's straight line is blocked, and whether its "
                                   "goal is reachable at all (start and goal in one region of free space).")
    add_scenario_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from mavplan.scenario.heights import has_heights

    from mavplan.world.worlds import Worlds
    from mavplan.scenario.model import CircleObstacle

    scenario, world = load_world(args.scenario)
    v = scenario.vehicle
    o = scenario.origin
    print(f"scenario {scenario.name} ({scenario.file})")
    print(f"origin   lat {o.lat:.7f} lon {o.lon:.7f} alt {o.alt:g} m AMSL")
    print(f"area     {world.area.area:,.1f} m^2, bounds x {world.area.bounds[0]:.1f}..{world.area.bounds[2]:.1f} m, "
          f"y {world.area.bounds[1]:.1f}..{world.area.bounds[3]:.1f} m")
    turn = f", turn radius {v.turn_radius():.1f} m (bank {v.max_bank_deg:g} deg)" if v.is_plane else ""
    print(f"vehicle  {v.type}, wingspan {v.wingspan:g} m, altitude {v.altitude:g} m above home, speed {v.speed:g} m/s, "
          f"autopilot {v.autopilot}{turn}")
    n_circ = sum(isinstance(ob, CircleObstacle) for ob in scenario.obstacles)
    n_poly = len(scenario.obstacles) - n_circ
    print(f"obstacles {len(scenario.obstacles)} ({_count(n_circ, 'circle')}, {_count(n_poly, 'polygon')})")
    worlds = Worlds(scenario, world)
    from mavplan.commands.common import warn
    from mavplan.world.tight_ends import tight_end_warnings

    for line in tight_end_warnings(scenario, worlds):
        warn(line)
    if has_heights(scenario):
        _heights(scenario, worlds)
    print(f"free space {100 * world.free_fraction:.1f} % of the area (obstacles and boundary grown by "
          f"{world.inflation:g} m)")
    if scenario.rally:
        print(f"rally    {len(scenario.rally)} points")
    for i, q in enumerate(scenario.queries):
        qworld = worlds.for_query(i)
        free = bool(qworld.segments_free(np.array([q.start]), np.array([q.goal]))[0])
        d = float(np.hypot(*(np.subtract(q.goal, q.start))))
        state = "clear" if free else "blocked"
        separation = None if free else qworld.regions.separation(q.start, q.goal)
        reach = "goal reachable" if separation is None else f"goal unreachable: {separation.describe(qworld)}"
        at = f" at {q.alt:g} m ({len(qworld.obstacles)} obstacles block)" if q.alt is not None else ""
        print(f"query {i}  ({q.start[0]:.1f}, {q.start[1]:.1f}) -> ({q.goal[0]:.1f}, {q.goal[1]:.1f}){at}  "
              f"straight line {d:.1f} m {state}, {reach}")
    return 0


LISTED = 40  # obstacles listed one per line at most


def _heights(scenario, worlds) -> None:
    """Which obstacles block at the vehicle's altitude (and at each other query altitude)."""
    v = scenario.vehicle
    altitudes = sorted({v.altitude, *(q.alt for q in scenario.queries if q.alt is not None)})
    for alt in altitudes:
        w = worlds.at(alt)
        print(f"at {alt:g} m above home {len(w.obstacles)} obstacles block and {len(w.overflown)} are flown over "
              f"(their tops at least vehicle.vertical_clearance {v.vertical_clearance:g} m below; left out of the fence)")
    w = worlds.at()
    mask = w.blocking_mask
    for k, ob in enumerate(scenario.obstacles[:LISTED]):
        height = "no height" if ob.height is None else f"{ob.height:g} m high"
        print(f"  {'blocks' if mask[k] else 'flown over':<10} obstacles #{k}: {ob.source} ({height})")
    if len(scenario.obstacles) > LISTED:
        print(f"  ... and {len(scenario.obstacles) - LISTED} more")


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" + ("" if n == 1 else "s")
