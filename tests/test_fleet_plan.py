"""A fleet planned together (no vehicle): timelines, the stretches two routes share, the
schedule, the predicted separation, each checked against a plain computation of its own; and
`mavplan plan` on a fleet scenario."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from mavplan.cli import main
from mavplan.planning.fleet.kinematics import ARDUCOPTER
from mavplan.planning.fleet.route import LAND, Waypoint, build_route, with_holds
from mavplan.planning.fleet.schedule import NoSchedule, schedule_fleet
from mavplan.planning.fleet.separation import buffered_conflicts, closest_approach, sample
from mavplan.planning.fleet.stretches import shared_stretches
from mavplan.planning.fleet.timeline import timeline

MISSIONS = Path(__file__).resolve().parent.parent / "missions"


def straight(name: str, a, b, alt: float = 15.0, speed: float = 5.0):
    return build_route(name, a, alt, [Waypoint(a, alt, speed), Waypoint(b, alt, speed)], LAND, ARDUCOPTER)


def crossing():
    """Three straight routes through the middle of a 100 m square, none scheduled yet."""
    return [straight("a", (10, 50), (90, 50)), straight("b", (50, 10), (50, 90)), straight("c", (15, 15), (85, 85))]


def test_a_straight_leg_takes_what_a_trapezoid_at_the_effective_acceleration_takes():
    k = ARDUCOPTER
    r = straight("a", (0, 0), (60, 0), alt=20.0, speed=5.0)
    tl = timeline(r)
    a = k.effective_accel(5.0)
    leg = 60 / 5.0 + 5.0 / a  # rest to rest, the 60 m longer than speeding up and slowing down take
    set_off = k.takeoff_overhead + 20 / k.climb + k.stop_dwell
    assert tl.enter(20.0 + 1e-6) == pytest.approx(set_off, abs=0.05)
    assert tl.enter(80.0 - 1e-6) == pytest.approx(set_off + leg, abs=0.05)
    assert tl.end_time == pytest.approx(set_off + leg + k.stop_dwell + k.landing_time(20.0), abs=0.1)
    # a hold half-way adds a stop there: the two halves rest to rest, and the seconds held
    held = timeline(with_holds(r, {50.0: 4.0}))
    half = 30 / 5.0 + 5.0 / a
    assert held.enter(80.0 - 1e-6) == pytest.approx(set_off + 2 * half + 4.0 + k.stop_dwell, abs=0.05)


def test_stretches_are_where_the_routes_come_within_the_separation():
    routes = crossing()
    links = shared_stretches(routes, 5.0)
    step = 0.25
    samples = [r.sample(step) for r in routes]
    for i in range(3):
        for j in range(i + 1, 3):
            (si, pi), (sj, pj) = samples[i], samples[j]
            reach = 5.0 + routes[i].kin.track_error + routes[j].kin.track_error + step
            d = np.hypot(pi[:, None, 0] - pj[None, :, 0], pi[:, None, 1] - pj[None, :, 1])
            near_i = si[(d < reach).any(axis=1)]
            runs = [(L.a.s0, L.a.s1) for L in links if (L.a.vehicle, L.b.vehicle) == (i, j)]
            assert runs, (i, j)
            inside = np.zeros(len(si), bool)
            for s0, s1 in runs:
                inside |= (si >= s0 - 1e-9) & (si <= s1 + 1e-9)
            assert np.all(inside[np.isin(si, near_i)])  # every near point is in a run
            far = (d >= reach + 2 * step).all(axis=1)
            assert not np.any(inside & far)  # and a run holds no point well beyond the reach


def brute_conflicts(timelines, horizontal, dt=0.1):
    """Every pair of samples of two vehicles within ``horizontal`` of each other whose times
    are within both buffers: plain loops over the vehicles, every sample pair."""
    widest = max(t.route.kin.buffer(t.end_time) for t in timelines)
    times, pos = sample(timelines, dt, before=widest, after=widest)
    slack = max(float(np.max(t.route.speed)) for t in timelines) * dt
    out = []
    for i in range(len(timelines)):
        for j in range(i + 1, len(timelines)):
            d = np.hypot(pos[i][:, None, 0] - pos[j][None, :, 0], pos[i][:, None, 1] - pos[j][None, :, 1])
            bi = timelines[i].route.kin.buffer(times)
            bj = timelines[j].route.kin.buffer(times)
            near = (d <= horizontal + slack) & (np.abs(times[:, None] - times[None, :]) <= bi[:, None] + bj[None, :])
            if near.any():
                out.append(((i, j), float(d[near].min())))
    return out


def test_buffered_conflicts_agree_with_a_brute_force_search():
    tls = [timeline(r) for r in crossing()]  # unscheduled: they meet in the middle
    got = buffered_conflicts(tls, 5.0, limit=1000)
    expected = brute_conflicts(tls, 5.0)
    assert {p for p, _ in expected} == {c.pair for c in got} and expected
    for pair, d in expected:
        assert min(c.distance for c in got if c.pair == pair) == pytest.approx(d, abs=1e-9)


def test_closest_approach_agrees_with_equal_time_distances():
    tls = [timeline(r) for r in crossing()]
    c = closest_approach(tls)
    times, pos = sample(tls)
    best = min((float(np.hypot(*(pos[i][k, :2] - pos[j][k, :2]))), (i, j), float(times[k]))
               for i in range(3) for j in range(i + 1, 3) for k in range(len(times)))
    assert c.distance == pytest.approx(best[0]) and c.pair == best[1]


def test_the_schedule_keeps_every_stretch_in_order_with_its_buffers():
    routes = crossing()
    links = shared_stretches(routes, 5.0)
    s = schedule_fleet(routes, links)
    assert len(s.orders) == len(links) == 3
    for o in s.orders:
        first, second = s.timelines[o.first.vehicle], s.timelines[o.second.vehicle]
        leave, enter = first.leave(o.first.s1), second.enter(o.second.s0)
        kin = routes[0].kin
        assert leave + kin.buffer(leave) + kin.buffer(enter) <= enter + 1e-6
        assert o.gate.s < o.second.s0  # held before its stretch
    assert not buffered_conflicts(s.timelines, 5.0)
    assert closest_approach(s.timelines).distance >= 5.0
    # unscheduled, two of them would meet in the middle: the holds are what keeps them apart
    assert closest_approach([timeline(r) for r in routes]).distance < 5.0
    assert s.makespan <= 1.5 * max(s.solo)


def test_two_take_off_points_within_the_separation_have_no_schedule():
    routes = [straight("a", (10, 50), (90, 50)), straight("b", (12, 52), (12, 95))]
    with pytest.raises(NoSchedule) as info:
        schedule_fleet(routes, shared_stretches(routes, 5.0))
    message = str(info.value)
    assert "a and b" in message and "stands there at its start" in message and info.value.exit_code == 3


FLEET = {
    "name": "cross", "origin": {"lat": -35.363262, "lon": 149.165237, "alt": 584.0},
    "area": [[0, 0], [100, 0], [100, 100], [0, 100]],
    "vehicle": {"wingspan": 1.0, "altitude": 12.0, "speed": 5.0},
    "obstacles": [{"circle": {"center": [30, 70], "radius": 6}}],
    "queries": [{"start": [8, 50], "goal": [92, 50]}, {"start": [50, 8], "goal": [50, 92]},
                {"start": [12, 12], "goal": [88, 88]}],
    "mission": {"end": "land"},
    "fleet": [{"name": "a", "queries": [0]}, {"name": "b", "queries": [1]}, {"name": "c", "queries": [2]}],
}


def test_plan_writes_each_vehicles_missions_with_its_holds_and_the_predicted_separation(tmp_path, capsys):
    from mavplan.formats.qgc_plan import read_plan

    path = tmp_path / "cross.yaml"
    path.write_text(yaml.safe_dump(FLEET))
    out = tmp_path / "out"
    assert main(["plan", str(path), "--planner", "visibility", "--out", str(out)]) == 0
    doc = json.loads((out / "result.json").read_text())
    assert [f["name"] for f in doc["fleet"]] == ["a", "b", "c"]
    assert doc["min_separation_m"] >= 5.0 and doc["makespan_s"] <= 1.5 * doc["longest_alone_s"]
    assert sorted(r["query"] for r in doc["results"]) == [0, 1, 2]
    assert len(doc["stretches"]) == 3
    held = 0
    for f in doc["fleet"]:
        mission = read_plan(out / f"{f['name']}_visibility.plan")
        for h in f["holds"]:
            it = mission.mission[h["seq"]]
            assert it.param1 == pytest.approx(h["seconds"]) and it.command == 16  # NAV_WAYPOINT
            held += h["seconds"] > 0
    assert held >= 1 and (out / "fleet.png").stat().st_size > 10_000
    assert "predicted: closest" in capsys.readouterr().err


def test_plan_refuses_all_planners_and_a_query_for_a_fleet(tmp_path, capsys):
    path = tmp_path / "cross.yaml"
    path.write_text(yaml.safe_dump(FLEET))
    assert main(["plan", str(path), "--planner", "all", "--out", str(tmp_path / "o")]) == 2
    assert main(["plan", str(path), "--query", "1", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "one planner" in err and "--query" in err


def test_plan_exits_3_naming_the_pair_and_the_place_when_no_schedule_fits(tmp_path, capsys):
    doc = json.loads(json.dumps(FLEET))
    doc["queries"][1]["start"] = [10, 53]  # b takes off 3.6 m from a's start
    path = tmp_path / "close.yaml"
    path.write_text(yaml.safe_dump(doc))
    assert main(["plan", str(path), "--planner", "visibility", "--out", str(tmp_path / "o")]) == 3
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no schedule keeps a and b apart near (" in err


def test_holds_go_into_the_mission_as_flown():
    from mavplan.mission.corner_stops import stopping_mission
    from mavplan.mission.fleet_route import insert_holds, route_of_mission
    from mavplan.mission.options import MissionOptions
    from mavplan.scenario.files import parse_scenario
    from mavplan.world.free_space import World

    sc = parse_scenario({**{k: v for k, v in FLEET.items() if k != "fleet"}, "obstacles": []})
    path = np.array([[8, 50], [50, 50], [50, 90]], float)
    m = stopping_mission(sc, World.from_scenario(sc), path, MissionOptions(end="land"), 1.0)
    before = list(m.mission)
    mr = route_of_mission("a", m, sc.frame)
    corner = float(mr.route.s[2])  # the corner at (50, 50); 0 and 1 are home and the climb's top
    mid = (float(mr.route.s[1]) + corner) / 2  # half-way along the first leg
    seqs = insert_holds(m, sc.frame, mr, {mid: 3.2, corner: 5.0})
    assert len(m.mission) == len(before) + 1
    new, at_corner = (m.mission[k] for k in seqs)
    assert new.param1 == 4.0 and at_corner.param1 == 5.0  # whole seconds, up
    xy = sc.frame.to_local(new.x, new.y)
    assert math.hypot(xy[0] - 29.0, xy[1] - 50.0) < 0.01 and new.z == at_corner.z
    assert seqs[1] == seqs[0] + 1  # between the start's waypoint and the corner's
    assert list(m.point_seq) == [seqs[0] - 1, seqs[1], seqs[1] + 1]
    again = route_of_mission("a", m, sc.frame).route
    assert again.length == pytest.approx(mr.route.length)
    assert np.count_nonzero(again.rest) == np.count_nonzero(mr.route.rest) + 1


def test_the_example_fleet_plans_within_the_bars():
    from mavplan.fly.fleet_plan import plan_fleet
    from mavplan.planning.inputs import load_world

    scenario, _ = load_world(MISSIONS / "fleet.yaml")
    plan = plan_fleet(scenario, "visibility")
    doc = plan.to_json()
    assert doc["min_separation_m"] >= scenario.separation.horizontal_m
    assert doc["makespan_s"] <= 1.5 * doc["longest_alone_s"]
