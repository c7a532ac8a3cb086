"""A plane's mission on real ArduPlane 4.6 SITL: its take-off with a pitch, the approach and the
landing sequence are accepted and come back as verify expects. Skips where MAVPLAN_SITL is
not set."""

from __future__ import annotations

from pathlib import Path

from mavlink_helpers import vehicle_link
from mavplan.world.worlds import Worlds
from mavplan.mavlink import operations as ops
from mavplan.mission.builder import build_mission
from mavplan.mission.model import MISSION
from mavplan.mission.options import MissionOptions
from mavplan.dialect import MAV
from mavplan.mavlink.verify import compare
from mavplan.planning.queries import plan_queries
from mavplan.scenario.files import load_scenario
from mavplan.world.checks import check_queries
from mavplan.world.free_space import World
from sitl_support import start_ardupilot

MISSIONS = Path(__file__).resolve().parent.parent / "missions"


def test_arduplane_takes_a_landing_sequence_and_gives_it_back():
    scenario = load_scenario(MISSIONS / "city_plane.yaml")
    world = World.from_scenario(scenario)
    check_queries(world, scenario)
    r = plan_queries(scenario, Worlds(scenario, world), "voronoi", [1]).results[0]
    mission = build_mission(scenario, r.smoothed, MissionOptions(), world=r.world, query=1)
    cmds = [it.command for it in mission.mission]
    assert MAV.MAV_CMD_DO_LAND_START in cmds and cmds[-1] == MAV.MAV_CMD_NAV_LAND
    sitl = start_ardupilot("plane", speedup=5)
    try:
        with vehicle_link(sitl.url, wait=30) as link:
            assert link.vehicle.flavour == "ardupilot" and link.vehicle.is_plane
            results = ops.upload(link, mission)
            assert all(res.ok for res in results), [res.error for res in results]
            held, downs = ops.download(link)
            assert all(d.ok for d in downs)
            assert compare(mission.mission, held.mission, "ardupilot", plane=True, mission_type=MISSION) is None
            assert [it.command for it in held.mission][1:] == cmds[1:]  # seq 0 is ArduPilot's home
    finally:
        sitl.stop()
