"""The fitted fence: within the autopilot's items, every shape containing its raw obstacles
whole, every edge at least the margin from the route, the obstacles near the route always in.
Checked with shapely here, and from the .plan file by tests/independent_fence.py."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml
from shapely.geometry import LineString, Point, Polygon

from independent_fence import fence_problems, fenced_obstacles_within
from mavplan.cli import main
from mavplan.mission.fence_fit import FenceFitError, fit_fence
from mavplan.mission.fence_geometry import route_geometry
from mavplan.scenario.generate import generate_document
from mavplan.scenario.files import load_scenario, parse_scenario
from mavplan.scenario.model import CircleObstacle

ORIGIN = {"lat": 47.3769, "lon": 8.5417, "alt": 408.0}


def box(x0, y0, x1, y1):
    return {"polygon": [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]}


def street(obstacles, size=400.0):
    """A straight route along y = 100 through a row of buildings on both sides."""
    return parse_scenario({"name": "street", "origin": ORIGIN, "area": [[0, 0], [size, 0], [size, 200], [0, 200]],
                           "vehicle": {"wingspan": 2.0}, "obstacles": obstacles,
                           "queries": [{"start": [10, 100], "goal": [size - 10, 100]}]})


ROUTE = route_geometry([np.array([[10.0, 100.0], [390.0, 100.0]])])


def geometry(shape):
    return Point(shape.center).buffer(shape.radius, quad_segs=256) if shape.kind == "circle" else Polygon(shape.ring)


def check(fitted, scenario, route, max_items, margin=2.0):
    """Every rule of the fitted fence, with plain shapely."""
    assert fitted.items <= max_items
    fenced = set()
    for shape in fitted.shapes:
        g = geometry(shape)
        assert (route.distance(Point(shape.center)) - shape.radius if shape.kind == "circle"
                else route.distance(g)) >= margin - 1e-7
        for i in shape.members:
            ob = scenario.obstacles[i]
            raw = Point(ob.center).buffer(ob.radius * (1 - 1e-6), quad_segs=64) if isinstance(ob, CircleObstacle) \
                else Polygon(ob.points)
            assert g.buffer(1e-6).covers(raw), f"shape does not contain {ob.source}"
            fenced.add(i)
    assert sorted(fenced | {i for i, _ in fitted.left_out}) == list(range(len(scenario.obstacles)))
    assert Polygon(fitted.inclusion).covers(route) and route.distance(Polygon(fitted.inclusion).exterior) >= margin
    return fenced


def test_with_enough_items_the_fence_is_the_obstacles_as_drawn():
    s = street([box(50, 80, 70, 95), box(50, 105, 70, 120), {"circle": {"center": [150, 90], "radius": 6}}])
    f = fit_fence(s, ROUTE, 255, 255)
    assert f.simplified == 0 and f.left_out == []
    assert [sh.kind for sh in f.shapes] == ["polygon", "polygon", "circle"]
    assert np.allclose(Polygon(f.shapes[0].ring).area, 300.0) and f.shapes[2].radius == 6
    check(f, s, ROUTE, 255)


def test_a_tight_budget_simplifies_and_merges_but_keeps_off_the_route():
    rows = [box(20 + 12 * k, 80, 30 + 12 * k, 96) for k in range(30)] + \
           [box(20 + 12 * k, 104, 30 + 12 * k, 120) for k in range(30)]  # 60 buildings, 240 vertices
    s = street(rows)
    f = fit_fence(s, ROUTE, 64, 64)
    fenced = check(f, s, ROUTE, 64)
    assert len(fenced) == 60  # all within 50 m: all fenced, merged along each side of the street
    assert f.simplified == 60 and f.left_out == []
    # nothing crosses the street: every shape stays on one side
    for shape in f.shapes:
        ys = geometry(shape).bounds[1::2]
        assert ys[1] <= 98 or ys[0] >= 102


def test_far_obstacles_are_left_out_first():
    near = [box(20 + 12 * k, 80, 30 + 12 * k, 96) for k in range(10)]
    far = [box(20 + 12 * k, 160 + (k % 3) * 8, 28 + 12 * k, 165 + (k % 3) * 8) for k in range(25)]
    s = street(near + far)
    f = fit_fence(s, ROUTE, 20, 64)
    fenced = check(f, s, ROUTE, 20)
    assert set(range(10)) <= fenced
    left = [i for i, _ in f.left_out]
    assert left and min(d for _, d in f.left_out) >= 50
    assert "left out" in f.summary(s)


def test_the_required_obstacles_that_cannot_fit_are_an_error():
    zigzag = [box(20 + 12 * k, 80 if k % 2 else 104, 30 + 12 * k, 96 if k % 2 else 120) for k in range(30)]
    s = street(zigzag)
    with pytest.raises(FenceFitError, match=r"the fence cannot fit 12 items: the \d+ obstacles within 50 m of the "
                                            r"route need \d+ items even merged and simplified, and the area 4"):
        fit_fence(s, ROUTE, 12, 64, where="s.yaml: mission")


def test_an_obstacle_closer_than_the_margin_is_named_with_the_shortfall():
    s = street([box(50, 101.01, 70, 120)])
    with pytest.raises(FenceFitError) as exc:
        fit_fence(s, ROUTE, 255, 255, margin=2.0, where="s.yaml: mission")
    assert str(exc.value) == ("s.yaml: mission: obstacles[0].polygon is 1.01 m from the planned route, so no fence "
                              "round it can keep the fence margin of 2 m (0.99 m short); use --fence-margin 1.01 or "
                              "less, a larger vehicle.wingspan, or --fence none")
    check(fit_fence(s, ROUTE, 255, 255, margin=1.0), s, ROUTE, 255, margin=1.0)


def test_a_polygon_over_the_vertex_limit_is_simplified_round_it():
    t = np.linspace(0, 2 * math.pi, 100, endpoint=False)
    blob = np.c_[200 + 20 * np.cos(t) + 2 * np.cos(7 * t), 60 + 20 * np.sin(t)]
    s = street([{"polygon": blob.tolist()}])
    f = fit_fence(s, ROUTE, 64, 64)
    assert f.shapes[0].items <= 64 and f.simplified == 1
    check(f, s, ROUTE, 64)


def test_touching_obstacles_are_never_cut():
    """Touching buildings are fenced as drawn when they fit, else as one outline; a shape
    never covers part of an obstacle it does not hold."""
    terrace = [box(40 + 10 * k, 70, 50 + 10 * k, 90) for k in range(8)]  # a terrace of 8 touching houses
    s = street(terrace)
    assert [sh.items for sh in fit_fence(s, ROUTE, 255, 255).shapes] == [4] * 8
    f = fit_fence(s, ROUTE, 12, 64)
    check(f, s, ROUTE, 12)
    assert len(f.shapes) <= 2


def _lshape(obstacles, rally=()):
    return parse_scenario({"name": "l", "origin": ORIGIN, "area": [[0, 0], [200, 0], [200, 200], [0, 200]],
                           "vehicle": {"wingspan": 2.0}, "obstacles": obstacles,
                           "queries": [{"start": [20, 20], "goal": [180, 180]}], "rally": list(rally)})


L_PATH = np.array([[20.0, 20.0], [180.0, 20.0], [180.0, 180.0]])  # out along the bottom, up the right side


def test_the_route_includes_the_return_leg():
    """With RTL the straight line home is flown too: no fence may sit on it."""
    from mavplan.mission.builder import build_mission
    from mavplan.mission.options import MissionOptions

    s = _lshape([box(100, 80, 120, 95)])  # its corner (100, 95) is 3.54 m from the diagonal home
    with pytest.raises(FenceFitError, match=r"obstacles\[0\].polygon is 3.536 m from the planned route"):
        build_mission(s, L_PATH, MissionOptions(fence_margin=4.0))
    m = build_mission(s, L_PATH, MissionOptions(fence_margin=3.0))
    assert m.fence_report.shapes[0].members == (0,)
    build_mission(s, L_PATH, MissionOptions(fence_margin=4.0, end="land"))  # no return leg: fine


def test_the_route_includes_the_rally_points():
    from mavplan.mission.builder import build_mission
    from mavplan.mission.options import MissionOptions

    s = _lshape([box(63.5, 140, 80, 160)], rally=[[60, 150]])
    with pytest.raises(FenceFitError, match=r"obstacles\[0\].polygon is 3.5 m from the planned route"):
        build_mission(s, L_PATH, MissionOptions(fence_margin=4.0, end="land"))


@pytest.fixture(scope="module")
def city_plan(tmp_path_factory):
    """A 300-building map on PX4 (64 fence items), planned once by `mavplan plan`. (ArduPilot's
    255 items are measured by benchmarks/bench_fence.py, on three maps.)"""
    tmp = tmp_path_factory.mktemp("city")
    doc = generate_document(300, 2000.0, n_queries=1, seed=0, shapes="rectangles")
    doc["vehicle"]["autopilot"] = "px4"
    scen = tmp / "city.yaml"
    scen.write_text(yaml.safe_dump(doc))
    out = tmp / "out"
    code = main(["plan", str(scen), "--out", str(out), "--no-figures", "--formats", "plan"])
    return code, scen, out / "prm_q0.plan"


def test_a_map_with_300_buildings_fits_and_is_checked_from_the_plan_file(city_plan):
    code, scen, plan = city_plan
    assert code == 0
    scenario = load_scenario(scen)
    assert fence_problems(plan, scenario, 64, margin=2.0, near=50.0) == []
    fenced, near = fenced_obstacles_within(plan, scenario, 50.0)
    assert near >= 5 and fenced == near
    fenced_all, total = fenced_obstacles_within(plan, scenario, 1e9)
    assert total == 300 and near <= fenced_all < total  # the far ones are left out


def test_the_independent_check_catches_a_fence_on_the_path(city_plan, tmp_path):
    """A check that cannot fail proves nothing: move a fence vertex onto the path, drop an
    obstacle near it from the fence."""
    import json

    _, scen, plan = city_plan
    scenario = load_scenario(scen)
    doc = json.loads(plan.read_text())
    wp = next(it for it in doc["mission"]["items"] if it["command"] == 16)
    moved = json.loads(json.dumps(doc))
    moved["geoFence"]["polygons"][1]["polygon"][0] = wp["params"][4:6]
    (tmp_path / "moved.plan").write_text(json.dumps(moved))
    assert any("comes 0.0000 m from the route" in p for p in fence_problems(tmp_path / "moved.plan", scenario, 64))
    dropped = json.loads(json.dumps(doc))
    del dropped["geoFence"]["polygons"][1]
    (tmp_path / "dropped.plan").write_text(json.dumps(dropped))
    assert any("not fenced" in p for p in fence_problems(tmp_path / "dropped.plan", scenario, 64))


def test_plan_cli_fence_margin_flag(tmp_path, capsys):
    """The default margin is the largest the route leaves up to 2 m, recorded and said in one
    line; a margin given in metres is kept strictly."""
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump({"name": "s", "origin": ORIGIN, "area": [[0, 0], [100, 0], [100, 100], [0, 100]],
                                    "vehicle": {"wingspan": 1.0}, "obstacles": [box(45, 30, 55, 70)],
                                    "queries": [{"start": [10, 50], "goal": [90, 50]}]}))
    assert main(["plan", str(path), "--out", str(tmp_path / "o"), "--no-figures"]) == 0
    warnings = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
    assert len(warnings) == 1 and "the fence keeps 1.01 m from the route" in warnings[0] \
        and "FENCE_MARGIN to 1.01 or less" in warnings[0] and "obstacles[0].polygon" in warnings[0]
    doc = json.loads((tmp_path / "o" / "result.json").read_text())
    assert doc["fence"] == {"margin_m": 1.01, "margin": "auto"}
    assert doc["results"][0]["fence"]["margin_m"] == 1.01
    plan = json.loads((tmp_path / "o" / "prm_q0.plan").read_text())
    assert plan["geoFence"]["margin_m"] == 1.01
    assert fence_problems(tmp_path / "o" / "prm_q0.plan", load_scenario(path), 255, margin=1.01) == []
    assert main(["plan", str(path), "--out", str(tmp_path / "o"), "--no-figures", "--fence-margin", "2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "obstacles[0].polygon is 1.01 m from the planned route" in err and "--fence-margin 1.01 or less" in err
    assert main(["plan", str(path), "--out", str(tmp_path / "o"), "--no-figures", "--fence-margin", "1"]) == 0
    assert json.loads((tmp_path / "o" / "result.json").read_text())["fence"] == {"margin_m": 1.0, "margin": "given"}


def test_the_automatic_margin_is_what_the_route_leaves():
    s = parse_scenario({"name": "s", "origin": ORIGIN, "area": [[0, 0], [100, 0], [100, 100], [0, 100]],
                        "vehicle": {"wingspan": 1.5}, "obstacles": [box(45, 30, 55, 70)],
                        "queries": [{"start": [10, 50], "goal": [90, 50]}]})
    route = route_geometry([np.array([[10.0, 50.0], [45.0 - 1.537, 50.0]])])
    fitted = fit_fence(s, route, 255, 255, margin="auto")
    assert fitted.auto_margin and fitted.margin == 1.53 and fitted.margin_limited_by == "obstacles[0].polygon"
    check(fitted, s, route, 255, margin=1.53)
    far = route_geometry([np.array([[10.0, 50.0], [20.0, 50.0]])])
    assert fit_fence(s, far, 255, 255, margin="auto").margin == 2.0  # never more than ArduPilot's default
    assert fit_fence(s, far, 255, 255, margin="auto").margin_limited_by is None
    near_edge = route_geometry([np.array([[0.8, 50.0], [20.0, 50.0]])])
    assert fit_fence(s, near_edge, 255, 255, margin="auto").margin_limited_by == "the area's edge"


def test_a_city_block_of_35_buildings_fits_px4():
    """35 buildings of 4 to 6 vertices (180 items with the area, against PX4's 64), the route
    along two streets: the buildings next to it are merged along each block, the far ones
    left out."""
    obs = []
    for i in range(7):
        for j in range(5):
            x0, y0, w, h = 20 + i * 32, 20 + j * 34, 22, 24
            if (i + j) % 3 == 0:  # L-shaped
                ring = [[x0, y0], [x0 + w, y0], [x0 + w, y0 + h / 2], [x0 + w / 2, y0 + h / 2], [x0 + w / 2, y0 + h],
                        [x0, y0 + h]]
            elif (i + j) % 3 == 1:  # a cut corner
                ring = [[x0, y0], [x0 + w, y0], [x0 + w, y0 + h - 5], [x0 + w - 5, y0 + h], [x0, y0 + h]]
            else:
                ring = [[x0, y0], [x0 + w, y0], [x0 + w, y0 + h], [x0, y0 + h]]
            obs.append({"polygon": ring})
    s = parse_scenario({"name": "block", "origin": ORIGIN, "area": [[0, 0], [260, 0], [260, 210], [0, 210]],
                        "vehicle": {"wingspan": 2.0, "autopilot": "px4"}, "obstacles": obs,
                        "queries": [{"start": [5, 5], "goal": [250, 200]}]})
    assert sum(len(o.points) for o in s.obstacles) + 4 == 180
    route = route_geometry([np.array([[5, 5], [5, 117], [111, 117], [111, 200], [250, 200]], float)])
    f = fit_fence(s, route, 64, 64)
    fenced = check(f, s, route, 64)
    near = {i for i, ob in enumerate(s.obstacles) if route.distance(Polygon(ob.points)) <= 50}
    assert near <= fenced and len(fenced) >= 20
