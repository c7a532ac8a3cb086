"""Surveys: the scenario's surveys: section, QGC's camera maths, the boustrophedon cells, the lanes
and their coverage (checked independently on the .plan: tests/survey_check.py), the mission's
camera items, and every bad input as one line with exit code 2."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import shapely
import yaml

from mavplan.cli import main
from mavplan.dialect import MAV
from mavplan.scenario.camera import Camera, lane_spacing, trigger_distance
from mavplan.scenario.files import load_scenario, parse_scenario
from survey_check import Field, raster_coverage, read_plan

ORIGIN = {"lat": -35.363262, "lon": 149.165237, "alt": 584.0}
# A field of the tests' own: a polygon with a notch, a pylon, a shed and a wall reaching in from
# its edge, 150 m x 100 m inside a 190 m x 140 m area.
FIELD = [[0, 0], [150, 0], [150, 100], [95, 100], [75, 60], [55, 100], [0, 100]]
OBSTACLES = [{"circle": {"center": [40, 40], "radius": 3}},
             {"polygon": [[100, 20], [122, 26], [118, 40], [96, 34]]},
             {"polygon": [[20, 70], [24, 70], [24, 104], [20, 104]]}]
A_CAMERA = {"sensor_width_mm": 23.5, "sensor_height_mm": 15.6, "focal_mm": 16.0, "image_width_px": 6000,
            "image_height_px": 4000}


def doc(survey: dict | None = None, obstacles=OBSTACLES, **top) -> dict:
    s = {"name": "field", "polygon": FIELD, "spacing": 15, "start": [-10, -10]}
    s.update(survey or {})
    d = {"name": "surveyfield", "origin": ORIGIN, "area": [[-20, -20], [170, -20], [170, 120], [-20, 120]],
         "vehicle": {"wingspan": 2.0, "altitude": 30.0}, "obstacles": obstacles, "surveys": [s]}
    d.update(top)
    return d


def write(tmp_path, d: dict, name: str = "field.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(d))
    return path


def run(capsys, *args) -> tuple[int, str, str]:
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


# --------------------------------------------------------------------------- the scenario


def test_a_survey_needs_no_queries_and_takes_the_vehicles_altitude():
    s = parse_scenario(doc({"trigger_m": 12, "angle": 200}))
    assert s.queries == ()
    sv = s.surveys[0]
    assert (sv.altitude, sv.spacing, sv.trigger, sv.angle) == (30.0, 15.0, 12.0, 20.0)  # 200 degrees: lanes run both ways
    assert sv.start == (-10.0, -10.0) and sv.camera is None and sv.gsd_cm is None
    auto = parse_scenario(doc({"altitude": 45})).surveys[0]
    assert auto.angle is None and auto.altitude == 45.0 and auto.trigger == 15.0  # the trigger distance: the spacing


def test_the_polygon_may_come_from_geojson_in_lon_lat(tmp_path):
    s0 = parse_scenario(doc())
    lat, lon = s0.frame.to_geodetic(np.asarray(FIELD, float))
    ring = [[float(b), float(a)] for a, b in zip(lat, lon)]
    (tmp_path / "field.geojson").write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {}, "geometry": {"type": "Polygon", "coordinates": [ring + ring[:1]]}}]}))
    s = load_scenario(write(tmp_path, doc({"polygon": {"geojson": "field.geojson"}})))
    assert np.allclose(s.surveys[0].polygon, FIELD, atol=1e-6)


def test_camera_maths_are_qgcs():
    """CameraCalc::_recalcTriggerDistance: GSD = alt * sensor width * 100 / (image width * focal);
    footprints image width (side) and height (front) * GSD / 100 in landscape; spacing and trigger
    distance the footprints times (100 - overlap) / 100."""
    cam = Camera(23.5, 15.6, 16.0, 6000, 4000)
    gsd = 50 * 23.5 * 100 / (6000 * 16)
    assert cam.gsd_cm(50) == pytest.approx(gsd) == pytest.approx(1.2239583, rel=1e-6)
    side, front = cam.footprint_m(50)
    assert (side, front) == (pytest.approx(6000 * gsd / 100), pytest.approx(4000 * gsd / 100))
    assert Camera(23.5, 15.6, 16.0, 6000, 4000, landscape=False).footprint_m(50) == (pytest.approx(front),
                                                                                      pytest.approx(side))
    assert lane_spacing(side, 70) == pytest.approx(side * 0.3)
    assert trigger_distance(front, 80) == pytest.approx(front * 0.2)
    d = doc({"camera": A_CAMERA, "side_overlap": 70, "front_overlap": 80, "altitude": 50})
    del d["surveys"][0]["spacing"]
    sv = parse_scenario(d).surveys[0]
    assert sv.gsd_cm == pytest.approx(gsd)
    assert sv.spacing == pytest.approx(side * 0.3) and sv.trigger == pytest.approx(front * 0.2)


# --------------------------------------------------------------------------- bad input


def _camera_survey(**extra) -> dict:
    d = doc({"camera": A_CAMERA, "side_overlap": 70, "front_overlap": 80})
    del d["surveys"][0]["spacing"]
    d["surveys"][0].update(extra)
    return d


BAD = {
    "outside": (doc({"polygon": [[300, 300], [400, 300], [400, 400]]}), "surveys[0].polygon", "wholly outside the area"),
    "reaching out": (doc({"polygon": [[0, 0], [200, 0], [200, 100], [0, 100]]}), "surveys[0].polygon",
                     "reaches 30 m outside the area"),
    "self-intersecting": (doc({"polygon": [[0, 0], [100, 100], [100, 0], [0, 100]]}), "surveys[0].polygon",
                          "Self-intersection"),
    "spacing too small": (doc({"spacing": 0.2}), "surveys[0].spacing", "must be between 1 and"),
    "footprint too small": (_camera_survey(altitude=0.5), "surveys[0].camera", "less than 1 m"),
    "overlap above 95": (_camera_survey(side_overlap=96), "surveys[0].side_overlap", "between 0 and 95"),
    "overlap below 0": (_camera_survey(front_overlap=-1), "surveys[0].front_overlap", "between 0 and 95"),
    "both": (_camera_survey(spacing=10), "surveys[0]", "not both"),
    "neither": (doc({"spacing": None}), "surveys[0].spacing", "expected a number"),
    "overlap without camera": (doc({"side_overlap": 50}), "surveys[0].side_overlap", "needs a camera"),
    "trigger with camera": (_camera_survey(trigger_m=3), "surveys[0].trigger_m", "front_overlap sets"),
    "angle": (doc({"angle": "diagonal"}), "surveys[0].angle", "auto or a heading"),
    "no free part": (doc({"polygon": [[60, 10], [90, 10], [90, 30], [60, 30]]},
                         obstacles=[{"polygon": [[55, 5], [95, 5], [95, 35], [55, 35]]}]),
                     "surveys[0].polygon", "no free part"),
    "start in an obstacle": (doc({"start": [40, 41]}), "surveys[0].start", "inside obstacles[0].circle"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_surveys_are_one_line_with_exit_2(tmp_path, capsys, case):
    d, field, words = BAD[case]
    path = write(tmp_path, d)
    code, out, err = run(capsys, "survey", path, "--out", tmp_path / "out", "--no-figures")
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith(f"mavplan: error: {path}: {field}: "), err
    assert words in err, err
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_too_many_items_says_how_to_split(tmp_path, capsys):
    path = write(tmp_path, doc())
    code, _, err = run(capsys, "survey", path, "--out", tmp_path / "out", "--no-figures", "--max-items", "40")
    assert code == 2 and err.count("\n") == 1
    assert "more than the limit of 40 (set by --max-items)" in err and "split the survey into" in err, err


def test_plan_on_a_survey_only_scenario_plans_its_surveys_as_survey_does(tmp_path, capsys):
    path = write(tmp_path, doc())
    code, _, err = run(capsys, "plan", path, "--out", tmp_path / "plan", "--no-figures", "--planner", "all")
    assert code == 0 and "planning its surveys, as mavplan survey does" in err, err
    code, _, err = run(capsys, "survey", path, "--out", tmp_path / "survey", "--no-figures")
    assert code == 0, err
    planned = json.loads((tmp_path / "plan" / "result.json").read_text())["surveys"][0]
    surveyed = json.loads((tmp_path / "survey" / "result.json").read_text())["surveys"][0]
    assert planned["planner"] == surveyed["planner"] == "visibility"
    assert planned["path"] == surveyed["path"] and (tmp_path / "plan" / "survey0.plan").exists()


# --------------------------------------------------------------------------- the survey itself


@pytest.fixture(scope="module")
def surveyed(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("survey")
    path = write(tmp, doc())
    code = main(["-q", "survey", str(path), "--out", str(tmp / "out"), "--no-figures"])
    assert code == 0
    return path, tmp / "out", json.loads((tmp / "out" / "result.json").read_text())


def test_result_json_has_the_contracts_keys(surveyed):
    _, _, result = surveyed
    entry = result["surveys"][0]
    for key in ("coverage", "uncovered_m2", "uncovered", "lanes", "length_m", "flight_time_s", "photos", "gsd_cm",
                "spacing_m", "trigger_m", "min_clearance_m", "items"):
        assert key in entry, key
    assert entry["gsd_cm"] is None and entry["spacing_m"] == 15 and entry["lanes"] >= 9
    assert all(g["area_m2"] >= 1 for g in entry["uncovered"])


def test_the_plans_camera_legs_cover_the_field_and_keep_the_wingspan(surveyed):
    """Checked on the .plan alone (tests/survey_check.py): a sampled coverage that agrees with
    result.json's, every leg of the mission a wingspan from every raw obstacle."""
    path, out, result = surveyed
    entry = result["surveys"][0]
    field = Field.read(path)
    legs = read_plan(out / "survey0.plan", field.origin)
    assert len(legs.camera_legs) == entry["lanes"]
    fraction, samples = raster_coverage(field.target(), legs.camera_legs, field.spacing / 2, step=0.5)
    assert samples > 50_000
    assert fraction >= 0.98
    assert fraction == pytest.approx(entry["coverage"], abs=0.003)
    assert field.clearance(legs.points) >= 2.0
    assert entry["min_clearance_m"] >= 2.0
    assert set(legs.trigger_m) == {15.0}


def test_the_camera_is_on_along_the_lanes_only(surveyed):
    from mavplan.formats.qgc_plan import read_plan as read_qgc_plan

    _, out, result = surveyed
    mission = read_qgc_plan(out / "survey0.plan")
    items = mission.planned_items()
    assert items[0].command == MAV.MAV_CMD_NAV_TAKEOFF and items[-1].command == MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH
    cams = [(k, it) for k, it in enumerate(items) if it.command == MAV.MAV_CMD_DO_SET_CAM_TRIGG_DIST]
    assert len(cams) == 2 * result["surveys"][0]["lanes"]
    for n, (k, it) in enumerate(cams):
        assert items[k - 1].command == MAV.MAV_CMD_NAV_WAYPOINT  # right after the lane's entry (or exit)
        assert (it.param1, it.param3) == ((15.0, 1.0) if n % 2 == 0 else (0.0, 0.0))
    assert len(mission.mission) == result["surveys"][0]["items"]  # ArduPilot's home at seq 0 included


def test_cells_are_monotone_runs_of_joined_lanes():
    from mavplan.planning.survey import plan_survey

    plan = plan_survey(parse_scenario(doc({"angle": 0})), 0)
    lanes, slices = plan.lanes, plan.slices
    line = lanes.line[[p[0] for p in slices.pieces]]
    assert len(plan.cells) >= 2  # the notch splits the lanes that cross it
    for cell in plan.cells:
        assert np.all(np.diff(line[list(cell.slices)]) == 1)  # one slice a line, on consecutive lines
    flyable = plan.region.flyable.buffer(1e-6)
    assert all(shapely.covers(flyable, seg) for seg in lanes.segments())
    # every piece of every line is flown exactly once
    flown = sorted(leg.lane for leg in plan.route.legs if leg.kind == "lane")
    assert flown == list(range(len(lanes)))


def test_a_strip_as_wide_as_whole_lanes_gets_no_extra_line_for_rounding():
    """A part 100 m wide (its corners' coordinates rounded, so a few micrometres more) takes five
    lines 20 m apart, a half spacing in from each side, not six from edge to edge."""
    from mavplan.planning.survey.lanes import LaneFrame, line_offsets

    h = math.radians(31.0)
    u, v = np.array([math.sin(h), math.cos(h)]), np.array([math.cos(h), -math.sin(h)])
    ring = np.round([np.zeros(2), 230 * u, 230 * u + 100.00001 * v, 100.00001 * v], 2)
    offsets = line_offsets(shapely.Polygon(ring), LaneFrame(31.0), 20.0)
    assert len(offsets) == 5
    assert np.diff(offsets) == pytest.approx([20.0] * 4)
    assert offsets.min() - min(ring @ v) == pytest.approx(10.0, abs=0.01)
    # a strip a fifth of a spacing wider does get its sixth line
    assert len(line_offsets(shapely.Polygon([[0, 0], [230, 0], [230, 104], [0, 104]]), LaneFrame(90.0), 20.0)) == 6


def test_a_lane_that_stops_in_a_hollow_of_an_obstacle_is_flown_round_it():
    """A lane piece that ends inside an obstacle's inlet is not on the obstacle's hull, so the
    hull gives no detour; the planned way round joins the line's two pieces into one slice."""
    from mavplan.planning.survey.joins import Joiner, length
    from mavplan.planning.survey.lanes import LaneFrame, lay_lanes
    from mavplan.planning.survey.layout import lay_out
    from mavplan.planning.survey.plan import survey_settings
    from mavplan.planning.survey.region import survey_region
    from mavplan.planning.survey.slices import merge_pieces
    from mavplan.world.free_space import World

    inlet = [[60, 44], [75, 44], [75, 56], [60, 56], [60, 53], [64, 53], [64, 47], [60, 47]]  # open to the west
    scenario = parse_scenario(doc({"angle": 90}, obstacles=[{"polygon": inlet}]))
    world = World.from_scenario(scenario, altitude=30.0)
    region = survey_region(scenario, scenario.surveys[0], world)
    lanes = lay_lanes(region.target, region.flyable, LaneFrame(90.0), 15.0)
    line = int(np.flatnonzero(np.isclose(lanes.offsets, -50.0))[0])  # y = 50: through the inlet
    west, east = np.flatnonzero(lanes.line == line)
    assert lanes.a1[west] == pytest.approx(62.0, abs=0.05)  # stops a wingspan short of the inlet's end
    joiner = Joiner(scenario, world, "visibility")
    hull_only = merge_pieces(lanes, world, 15.0)
    planned = merge_pieces(lanes, world, 15.0, around=lambda a, b: joiner.paths(a[None], b[None])[0])
    assert (west,) in hull_only.pieces and (east,) in hull_only.pieces
    assert (west, east) in planned.pieces and len(planned) == len(hull_only) - 1
    way = planned.detours[(west, east)]
    assert world.path_free(way) and length(way) <= 3 * 15.0
    # laid out and flown so: the line's two pieces one slice, its detour in the route
    layout = lay_out(world, region, survey_settings(scenario, scenario.surveys[0]), 90.0, None, joiner)
    on_line = [s for s in layout.slices.pieces if all(layout.lanes.line[i] == line for i in s)]
    assert [len(s) for s in on_line] == [2]
    assert sum(leg.kind == "detour" for leg in layout.route.legs) == len(layout.slices.detours)


def test_an_l_whose_arms_are_whole_lanes_wide_is_laid_out_in_parts_at_one_heading():
    """One set of lines across an L 250 m across, an arm 100 m wide: the lines fit neither arm
    and leave a sliver along the arm's edge that a short lane must fill. Cut at the reflex
    vertex, each arm's own lines fit it: five lanes along the arm, none added."""
    from mavplan.planning.survey.joins import Joiner
    from mavplan.planning.survey.layout import lay_out, lay_out_parts
    from mavplan.planning.survey.parts import phased_parts
    from mavplan.planning.survey.plan import survey_settings
    from mavplan.planning.survey.region import survey_region
    from mavplan.world.free_space import World

    ell = [[0, 0], [300, 0], [300, 250], [150, 250], [150, 100], [0, 100]]
    d = doc({"polygon": ell, "spacing": 20, "start": [-10, -10]}, obstacles=[])
    d["area"] = [[-40, -40], [340, -40], [340, 290], [-40, 290]]
    scenario = parse_scenario(d)
    world = World.from_scenario(scenario, altitude=30.0)
    settings = survey_settings(scenario, scenario.surveys[0])
    region = survey_region(scenario, scenario.surveys[0], world)
    found = phased_parts(region, [90.0], 20.0, settings.speed)
    assert found is not None and found[1] == 90.0
    parts = found[0]
    assert sorted(round(p.polygon.area) for p in parts) == [22500, 30000]  # cut along y = 100
    joiner = Joiner(scenario, world, "visibility")
    whole = lay_out(world, region, settings, 90.0, None, joiner)
    split = lay_out_parts(world, region, settings, [(p, 90.0) for p in parts], None, joiner)
    assert len(whole.lanes.extra) >= 1  # the sliver's short lane
    assert [len(p.lanes) for p in split.parts] == [5, 8] or [len(p.lanes) for p in split.parts] == [8, 5]
    assert all(len(p.lanes.extra) == 0 for p in split.parts)
    lane_m = [float(np.sum(np.hypot(*(b - a).T))) for a, b in (lay.lanes.all_ends() for lay in (whole, split))]
    assert lane_m[1] < lane_m[0] - 100  # the sliver's lane is not flown
    assert split.coverage.fraction >= 0.99


def _random_tours(n: int, seed: int):
    from mavplan.planning.survey.order import Tours

    rng = np.random.default_rng(seed)
    entry, exit_ = rng.uniform(0, 200, (n, 4, 2)), np.zeros((n, 4, 2))
    for o, (src, flip) in enumerate(((1, 1), (0, 0), (3, 3), (2, 2))):  # way o backwards: its pair
        exit_[:, o] = entry[:, src]
    entry[:, 1], entry[:, 3] = exit_[:, 0], exit_[:, 2]
    exit_[:, 1], exit_[:, 3] = entry[:, 0], entry[:, 2]
    length = rng.uniform(50, 100, (n, 4))
    length[:, 1], length[:, 3] = length[:, 0], length[:, 2]
    return Tours(entry, exit_, length, np.tile([1, 0, 3, 2], (n, 1)))


def test_a_few_cells_are_ordered_exactly():
    """Up to EXACT_UNITS cells, order_cells finds the cheapest order and tours: what trying
    every order (each with its best tours) finds, with and without the way home."""
    import itertools

    from mavplan.planning.survey import order as order_mod

    free = lambda a, b: np.ones(len(a), bool)  # noqa: E731
    start = np.array([-20.0, -20.0])
    for seed, rtl in ((0, False), (1, True), (2, True)):
        tours = _random_tours(6, seed)
        found = order_mod.order_cells(tours, start, rtl, free)
        assert sorted(c for c, _ in found) == list(range(6))
        cost = order_mod.tour_cost(tours, start, rtl, free, found)
        costs = order_mod._Costs(tours, start, free)
        if not rtl:
            costs.home = None
        best = min(order_mod._total(tours, costs, list(p), order_mod._orientations(tours, costs, list(p)))
                   for p in itertools.permutations(range(6)))
        assert cost == pytest.approx(best)


def test_the_shortest_way_round_is_the_planned_transits_length():
    """Joiner.shortest measures a blocked transit on the visibility graph: as long as the path
    the planner flies (within its smoothing), the straight line where that is free."""
    from mavplan.planning.survey.joins import Joiner, length
    from mavplan.world.free_space import World

    scenario = parse_scenario(doc())
    world = World.from_scenario(scenario, altitude=30.0)
    joiner = Joiner(scenario, world, "visibility")
    a = np.array([[90.0, 30.0], [10.0, 10.0], [30.0, 40.0]])
    b = np.array([[130.0, 30.0], [60.0, 10.0], [50.0, 40.0]])  # through the shed, free, through the pylon
    got = joiner.shortest(a, b)
    assert got[1] == pytest.approx(50.0)
    planner = joiner.planner  # built for it, the one the transits are then planned with
    assert planner is not None and planner.name == "visibility"
    planned = [length(p) for p in joiner.paths(a, b)]
    assert got[0] > 40.0 and got[2] > 20.0
    assert got == pytest.approx(planned, rel=0.01)
    assert joiner.planner is planner


def test_the_way_home_counts_at_the_speed_rtl_flies_it():
    """ArduCopter's RTL flies home at WPNAV_SPEED (10 m/s), so a survey at 5 m/s counts a metre
    of the straight way home as half a metre of its own; the order then ends a tour where the
    free way home is long rather than fly that far with the camera off."""
    from mavplan.planning.survey.order import Tours, order_cells, tour_cost
    from mavplan.planning.survey.plan import rtl_weight

    assert rtl_weight(parse_scenario(doc()), 5.0) == pytest.approx(0.5)
    px4 = doc()
    px4["vehicle"]["autopilot"] = "px4"
    assert rtl_weight(parse_scenario(px4), 5.0) == pytest.approx(1.0)
    # two lanes 200 m long, from home along x and 100 m north of it: out along one and back
    # along the other, then home either by a 100 m transit first (starting at the far lane)
    # or by RTL last; by length alike (600 m), by time the RTL's is cheaper
    ends = np.array([[[0.0, 0.0], [200.0, 0.0]], [[0.0, 100.0], [200.0, 100.0]]])
    tours = Tours(ends, ends[:, ::-1], np.full((2, 2), 200.0), np.tile([1, 0], (2, 1)))
    free = lambda a, b: np.ones(len(a), bool)  # noqa: E731
    home = np.array([0.0, 0.0])
    assert tour_cost(tours, home, True, free, order_cells(tours, home, True, free)) == pytest.approx(600.0)
    cheap = order_cells(tours, home, True, free, home_weight=0.5)
    assert cheap == [(0, 0), (1, 1)]  # out along the lane from home, back along the other, RTL
    assert tour_cost(tours, home, True, free, cheap, home_weight=0.5) == pytest.approx(550.0)


def test_auto_angle_runs_the_lanes_along_a_long_thin_field():
    from mavplan.planning.survey import plan_survey

    h = math.radians(30.0)  # the field's long side points 30 degrees east of north
    u, v = np.array([math.sin(h), math.cos(h)]), np.array([math.cos(h), -math.sin(h)])
    ring = [list(p) for p in (np.zeros(2), 120 * u, 120 * u + 30 * v, 30 * v)]
    d = doc({"polygon": ring, "start": [0, -5]}, obstacles=[])
    d["area"] = [[-50, -50], [120, -50], [120, 130], [-50, 130]]
    plan = plan_survey(parse_scenario(d), 0)
    assert plan.settings.heading == pytest.approx(30.0, abs=0.5)
    assert len(plan.route.lanes) == 2
    assert len(plan.parts) == 1  # a convex field keeps one heading


# An L of two arms 60 m wide and 300 m long, a pylon in one: one heading runs its lanes along one
# arm and across the other, in short lanes (a turn and two stops every 60 m).
ELL = [[0, 0], [300, 0], [300, 60], [60, 60], [60, 300], [0, 300]]


def ell_doc(**survey) -> dict:
    d = doc({"polygon": ELL, "spacing": 20, "start": [-10, -10], **survey},
            obstacles=[{"circle": {"center": [150, 30], "radius": 4}}])
    d["area"] = [[-40, -40], [360, -40], [360, 360], [-40, 360]]
    return d


def test_a_concave_polygon_is_cut_at_its_reflex_vertex_and_a_convex_one_is_not():
    from mavplan.planning.survey.parts import reflex_cuts, split_polygon

    ell = shapely.Polygon(ELL)
    cuts = reflex_cuts(ell)
    assert len(cuts) == 2  # along either edge of the one reflex vertex, (60, 60)
    for a, b in cuts:
        assert a.area + b.area == pytest.approx(ell.area)
        assert all(shapely.convex_hull(p).area == pytest.approx(p.area) for p in (a, b))  # convex parts
    parts = split_polygon(ell, 20.0, 5.0)
    assert len(parts) == 2 and sum(p.area for p in parts) == pytest.approx(ell.area)
    square = shapely.Polygon([[0, 0], [300, 0], [300, 300], [0, 300]])
    assert reflex_cuts(square) == [] and split_polygon(square, 20.0, 5.0) == [square]
    # a shallow notch is not worth a cut: its parts would not rate better
    notched = shapely.Polygon([[0, 0], [300, 0], [300, 300], [160, 300], [150, 290], [140, 300], [0, 300]])
    assert split_polygon(notched, 20.0, 5.0) == [notched]


def test_an_l_shaped_field_flies_each_arm_at_its_own_heading(tmp_path, capsys):
    """Each arm along its length: shorter than either heading for the whole L, every lane flown
    once, and the .plan (tests/survey_check.py) still covers the field and keeps the wingspan."""
    from mavplan.planning.survey import plan_survey

    path = write(tmp_path, ell_doc())
    code, out, err = run(capsys, "survey", path, "--out", tmp_path / "out", "--no-figures")
    assert code == 0, err
    entry = json.loads((tmp_path / "out" / "result.json").read_text())["surveys"][0]
    assert sorted(round(h) for h in entry["angles_deg"]) == [0, 90]
    assert "at 90 and 0 degrees" in out + err
    single = [plan_survey(parse_scenario(ell_doc(angle=h)), 0).route.length_m for h in (0, 90)]
    assert entry["length_m"] < min(single) - 50
    field = Field.read(path)
    legs = read_plan(tmp_path / "out" / "survey0.plan", field.origin)
    fraction, _ = raster_coverage(field.target(), legs.camera_legs, field.spacing / 2, step=0.5)
    assert fraction >= 0.98 and fraction == pytest.approx(entry["coverage"], abs=0.003)
    assert field.clearance(legs.points) >= 2.0
    plan = plan_survey(parse_scenario(ell_doc()), 0)
    assert len(plan.parts) == 2
    flown = sorted(leg.lane for leg in plan.route.legs if leg.kind == "lane")
    assert flown == list(range(sum(len(p.lanes) for p in plan.parts)))  # every part's every lane, once
    for part in plan.parts:  # each part's lanes at its own heading
        a, b = part.lanes.all_ends()
        d = b - a
        assert np.allclose(np.degrees(np.arctan2(d[:, 0], d[:, 1])) % 180, part.heading % 180, atol=1e-6)


def test_a_qgc_style_survey_flies_through_the_obstacles_and_this_one_does_not():
    from mavplan.planning.survey import plan_survey
    from mavplan.planning.survey.qgc_style import qgc_style

    plan = plan_survey(parse_scenario(doc()), 0)
    qgc = qgc_style(plan.region.polygon, plan.region.target, plan.world.blocked, plan.settings.heading,
                    plan.settings.spacing)
    assert qgc.through_m > 10 and qgc.transects_through >= 2
    assert plan.min_clearance_m >= plan.world.inflation
    # (a detour may run along a grown obstacle's edge: that is free space)
    inside = shapely.intersection(shapely.linestrings(plan.route.path), plan.world.blocked.buffer(-1e-3))
    assert inside.length < 1e-6


def test_overflown_obstacles_are_no_holes():
    from mavplan.planning.survey import plan_survey

    low = [dict(OBSTACLES[1], height_m=5.0)]  # 5 m + 10 m clearance below the survey's 30 m
    plan = plan_survey(parse_scenario(doc(obstacles=low)), 0)
    assert plan.region.target.area == pytest.approx(plan.region.polygon.area)
    assert not plan.world.obstacles and len(plan.world.overflown) == 1


def test_a_planes_survey_takes_its_lanes_in_passes_and_turns_at_its_radius(tmp_path, capsys):
    from mavplan.formats.qgc_plan import read_plan as read_qgc_plan
    from mavplan.scenario.vehicles import flyable_radius

    d = doc({"polygon": [[0, 0], [400, 0], [400, 300], [0, 300]], "spacing": 25, "start": [-150, -100]},
            obstacles=[{"circle": {"center": [200, 150], "radius": 10}}])
    d["vehicle"] = {"wingspan": 2.0, "altitude": 40.0, "speed": 12.0, "type": "plane"}
    d["area"] = [[-300, -300], [700, -300], [700, 600], [-300, 600]]
    path = write(tmp_path, d)
    code, _, err = run(capsys, "survey", path, "--out", tmp_path / "out", "--no-figures")
    assert code == 0, err
    result = json.loads((tmp_path / "out" / "result.json").read_text())["surveys"][0]
    radius = 12.0 ** 2 / (9.80665 * math.tan(math.radians(45)))
    assert result["turnaround_m"] == pytest.approx(radius)  # a plane's default: its turn radius
    assert flyable_radius(np.asarray(result["path"]))[0] >= radius * (1 - 5e-3)  # (result.json: to the mm)
    mission = read_qgc_plan(tmp_path / "out" / "survey0.plan")
    assert mission.vehicle_type == 1 and mission.planned_items()[0].command == MAV.MAV_CMD_NAV_TAKEOFF
    # no two lanes flown one after the other are closer than twice the turn radius
    seg = np.asarray(result["path"])[np.asarray(result["camera_on"])]
    across = seg[:, 0, 1]  # lanes run east-west here
    assert np.all(np.abs(np.diff(across)) >= 2 * radius - 1e-6)


def test_a_join_that_meets_its_lane_head_on_is_flown_round_beside_the_lanes_end():
    from mavplan.planning.smoothing.arcs import round_corners
    from mavplan.planning.survey.approach import approaches, best_approach
    from mavplan.scenario.vehicles import flyable_radius
    from mavplan.world.free_space import World

    # a wall just east of the lanes' ends (grown by the wingspan: from x = 54)
    world = World.from_scenario(parse_scenario(doc(obstacles=[{"polygon": [[56, 30], [60, 30], [60, 73], [56, 73]]}])))
    r = 4.0
    # flying east into a (50, 50), then along a lane westward from b, 3 m to its north: a U-turn
    a, b = np.array([50.0, 50.0]), np.array([50.0, 53.0])
    into, out = np.array([1.0, 0.0]), np.array([-1.0, 0.0])
    head, tail = a - r * into, b + r * out  # turnarounds of one radius

    def fly(p):
        rounded, _ = round_corners(world, np.vstack([head, p, tail]), r)
        ok = world.path_free(rounded) and flyable_radius(rounded)[0] >= r * (1 - 1e-3)
        return rounded if ok else None

    assert fly(np.array([a, b])) is None  # straight across: no room to turn
    chains = approaches(b, out, r)
    assert len(chains) == 7 and all(np.hypot(*(c[-1] - b)) == pytest.approx(2.2 * r) for c in chains[1:])
    path = best_approach(world, a, b, into, out, r, lambda p, q: np.array([p, q]), fly)
    assert path is not None and np.allclose(path[0], a) and np.allclose(path[-1], b)
    assert flyable_radius(round_corners(world, np.vstack([head, path, tail]), r)[0])[0] >= r * (1 - 1e-3)


def test_a_planes_survey_of_the_example_field_turns_at_its_radius_and_climbs_out_straight():
    from mavplan.planning.survey import plan_survey
    from mavplan.planning.survey.approach import climb_room
    from mavplan.scenario.vehicles import flyable_radius

    d = yaml.safe_load(open(Path(__file__).resolve().parent.parent / "missions" / "survey.yaml"))
    d["vehicle"]["type"] = "plane"
    plan = plan_survey(parse_scenario(d), 0)
    radius = plan.settings.turn_radius
    path = plan.route.path
    assert flyable_radius(path)[0] >= radius * (1 - 1e-3)
    assert plan.min_clearance_m >= plan.world.inflation
    # the take-off at (-20, -20) is 30 m from the first lane: the way starts with a climb-out
    assert np.hypot(*(path[1] - path[0])) >= climb_room(radius) - 1e-6
    assert plan.coverage.fraction > 0.95


def test_the_light_copy_of_the_survey_formats_agrees():
    import mavplan.commands.flags as flags
    import mavplan.formats.survey

    assert flags.DEFAULT_SURVEY_FORMATS == mavplan.formats.survey.DEFAULT_SURVEY_FORMATS
    assert set(flags.DEFAULT_SURVEY_FORMATS) <= set(flags.FORMATS)
