"""A plane's flight plan for ArduPlane (mavplan.fly.plane_flight), without a vehicle: planned for
the guidance the vehicle reports, climbing out on its heading or refused with the heading to
use, arcs the autopilot follows, and an end that fits (a loiter tangent to the arrival, or a
landing straight on); and the verdict's measures of a whole flight."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from mavplan.fly.flight_plan import FlightPlanError
from mavplan.fly.plan import plan_flight
from mavplan.fly.plane import PlaneGuidance, eas2tas
from mavplan.fly.plane_end import ring_free
from mavplan.dialect import MAV
from mavplan.mission.options import MissionOptions
from mavplan.scenario.files import load_scenario

from independent import clearance as path_clearance_to_raw_obstacles
from plane_maps import SITL_PLANE, SLALOM, STRIP, write


@pytest.fixture(scope="module")
def slalom(tmp_path_factory):
    return load_scenario(write(tmp_path_factory.mktemp("maps"), SLALOM, "slalom"))


def plan(scenario, heading=90.0, end=None, params=SITL_PLANE, here=None, **kw):
    here = np.asarray(scenario.queries[0].start, float) if here is None else np.asarray(here, float)
    return plan_flight(scenario, "visibility", [0], here, "ardupilot", MissionOptions(end=end, **kw), plane=True,
                       vehicle_params=params, heading_deg=heading)


def test_the_guidance_model_follows_l1():
    g = PlaneGuidance.from_params(SITL_PLANE, 18.0, 624.0)
    vg = 18.0 * eas2tas(624.0) * 1.05
    assert g.groundspeed == pytest.approx(vg)
    assert g.l1 == pytest.approx(0.75 * 15.0 * vg / math.pi)
    assert g.turn_radius == pytest.approx(1.3 * g.l1)  # far above v^2 / (g tan 65 degrees)
    assert g.margin == pytest.approx(0.22 * g.l1) and g.accept_m == round(g.l1)
    tight = g.with_period(10.0, "why")
    assert tight.l1 == pytest.approx(g.l1 * 10 / 15) and tight.changes["NAVL1_PERIOD"][0] == 10.0
    lo, hi = g.loiter_flown(60.0)
    assert lo == pytest.approx(60 * eas2tas(624.0) ** 2) and hi == pytest.approx(lo + 0.13 * g.l1)
    assert g.loiter_flown(0)[0] == pytest.approx(80 * eas2tas(624.0) ** 2)  # WP_LOITER_RAD
    fast = PlaneGuidance.from_params(SITL_PLANE, 40.0, 624.0)
    assert fast.airspeed == 30.0 and "AIRSPEED_MAX" in fast.speed_note
    assert PlaneGuidance.from_params({}, 18.0, 600.0).assumed  # a vehicle that said nothing


def test_a_plane_is_planned_for_the_guidance_that_fits_and_commands_its_speed(slalom):
    p = plan(slalom)
    g = p.guidance
    # NAVL1_PERIOD 15 turns too wide for the field: planned for 10, which fly then sets
    assert g.period == 10.0 and "NAVL1_PERIOD" in g.changes
    assert p.margin == pytest.approx(g.margin)
    speeds = [it for it in p.mission.mission if it.command == MAV.MAV_CMD_DO_CHANGE_SPEED]
    assert speeds and all(it.param1 == MAV.SPEED_TYPE_AIRSPEED and it.param2 == 18.0 for it in speeds)
    # the path keeps wingspan + margin from every raw obstacle, and climbs out on the heading
    assert path_clearance_to_raw_obstacles(slalom, p.path) >= slalom.vehicle.wingspan + p.margin - 1e-6
    first = p.path[1] - p.path[0]
    assert math.degrees(math.atan2(first[0], first[1])) == pytest.approx(90.0)


def test_arc_waypoints_are_accepted_one_l1_early_and_the_points_to_pass_at_once(slalom):
    p = plan(slalom)
    items, seqs = p.mission.mission, p.mission.point_seq
    goal_seq = int(seqs[len(p.path) - 1])
    assert items[goal_seq].param2 == 1.0
    arc = [int(s) for i, s in enumerate(seqs) if s >= 0 and items[int(s)].param2 == p.guidance.accept_m]
    assert len(arc) >= 5  # the turn round the block's corner
    # and the arcs are the turn radius: every turn is flyable at it
    from mavplan.scenario.vehicles import flyable_radius

    assert flyable_radius(p.path[1:])[0] >= p.guidance.turn_radius * (1 - 1e-3)


def test_the_loiter_is_tangent_to_the_arrival_and_its_whole_ring_is_free(slalom):
    p = plan(slalom)
    end = p.end
    assert end.kind == "loiter" and not len(end.way)
    goal = np.asarray(slalom.queries[0].goal, float)
    r_mid = 0.5 * sum(end.flown)
    assert np.hypot(*(np.asarray(end.centre) - goal)) == pytest.approx(r_mid)
    arrive = p.path[-1] - p.path[-2]
    assert abs(np.dot(np.asarray(end.centre) - goal, arrive)) < 1e-6 * r_mid * np.hypot(*arrive)
    assert ring_free(p.world, np.asarray(end.centre), end.flown)
    loiter = p.mission.mission[-1]
    assert loiter.command == MAV.MAV_CMD_NAV_LOITER_UNLIM and abs(loiter.param3) == pytest.approx(end.radius)


def test_a_loiter_that_fits_nowhere_gives_way_to_a_landing_and_says_so(tmp_path):
    strip = load_scenario(write(tmp_path, STRIP, "strip"))
    p = plan(strip)
    assert p.end.kind == "land" and "landing instead" in p.end.note
    assert p.mission.mission[-1].command == MAV.MAV_CMD_NAV_LAND
    assert bool(p.world.segments_free(p.path[-1][None], p.end.rollout_end[None])[0])
    with pytest.raises(FlightPlanError, match="loiter circle"):
        plan(strip, end="loiter", loiter_radius=60.0)


def test_a_loiter_that_does_not_fit_at_the_goal_is_flown_where_it_fits(slalom):
    import dataclasses

    from mavplan.scenario.model import CircleObstacle

    goal = np.asarray(slalom.queries[0].goal, float)
    # a pillar on each circle that could be flown from the goal (a quarter turn on, either side)
    pillars = tuple(CircleObstacle((float(goal[0] + 67.0), float(goal[1] + s * 67.0)), 10.0, source=f"pillar{k}")
                    for k, s in enumerate((1, -1)))
    crowded = dataclasses.replace(slalom, obstacles=slalom.obstacles + pillars)
    p = plan(crowded)
    assert p.end.kind == "loiter" and len(p.end.way) and "from the last goal" in p.end.note
    assert ring_free(p.world, np.asarray(p.end.centre), p.end.flown)
    assert p.legs[-1].kind == "end"


def test_a_plane_facing_where_it_cannot_climb_out_is_refused_with_the_heading_to_use(slalom):
    import re

    with pytest.raises(FlightPlanError, match=r"heads 270 degrees.*leaves the free space; turn it to") as refused:
        plan(slalom, heading=270.0)  # west, into the area's edge
    m = re.search(r"turn it to (\d+) degrees, along its first leg \(for SITL: --home -35\.\d+,149\.\d+,584,(\d+)\)",
                  str(refused.value))
    assert m and m.group(1) == m.group(2)
    p = plan(slalom, heading=float(m.group(1)))  # facing so, it flies
    assert p.heading_deg == float(m.group(1))


def test_a_plane_far_away_is_told_where_to_stand_and_which_way_to_face(slalom):
    import re

    with pytest.raises(FlightPlanError, match=r"facing along its first leg \(for SITL: --home") as refused:
        plan(slalom, here=(-5000.0, 300.0))
    lat, lon, alt, yaw = map(float, re.search(r"--home (\S+?)\)", str(refused.value)).group(1).split(","))
    start = np.asarray(slalom.queries[0].start, float)
    assert np.hypot(*(slalom.frame.to_local(lat, lon) - start)) < 0.1 and alt == slalom.origin.alt
    # the yaw is the bearing of the query's first leg: facing so at its start, the plane climbs
    # out along the path it would fly from there anyway
    p = plan(slalom, heading=yaw)
    first_corner = next(q for q in p.path[2:] if np.hypot(*(q - start)) > 1.0)
    toward = first_corner - start
    assert abs((math.degrees(math.atan2(toward[0], toward[1])) - yaw + 180) % 360 - 180) < 1.0


def test_a_flight_without_guidance_parameters_plans_with_the_firmware_defaults(slalom):
    p = plan(slalom, params={})
    assert p.guidance.assumed and p.guidance.period == 10.0  # ArduPlane's own NAVL1_PERIOD 17 did not fit


# ---------------------------------------------------------------- the verdict's measures
def test_the_depth_inside_an_obstacle_is_a_negative_closest_approach():
    from mavplan.fly.verdict import outside_area, signed_distance
    from mavplan.scenario.model import CircleObstacle, PolygonObstacle

    box = PolygonObstacle(((0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)), source="box")
    through = shapely.LineString([(-5.0, 3.0), (15.0, 3.0)])  # 3 m deep at most
    assert signed_distance(through, box)[0] == pytest.approx(-3.0, abs=0.02)
    assert signed_distance(shapely.LineString([(-5.0, 12.0), (15.0, 12.0)]), box)[0] == pytest.approx(2.0)
    ring = CircleObstacle((0.0, 0.0), 5.0, source="ring")
    assert signed_distance(shapely.LineString([(-9.0, 1.0), (9.0, 1.0)]), ring)[0] == pytest.approx(-4.0)
    area = shapely.box(0, 0, 100, 100)
    out = outside_area(area, np.array([[50.0, 50.0], [50.0, 110.0], [60.0, 110.0], [60.0, 50.0]]))
    assert out["outside_area_m"] == pytest.approx(30.0) and out["farthest_outside_m"] == pytest.approx(10.0)


def test_the_report_holds_only_this_flight():
    from types import SimpleNamespace

    from mavplan.fly.report import this_flight
    from mavplan.mavlink.control import Sample

    track = [Sample(t, 0.0, 0.0, 0.0, 1.0) for t in (10.0, 20.0, 30.0, 40.0, 50.0)]
    cut = this_flight(SimpleNamespace(armed_at=20.0, ended_at=40.0), track)
    assert [s.t for s in cut] == [20.0, 30.0, 40.0]
