"""`mavplan export` end to end: result.json and scenario sources, errors and exit codes."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pytest
from pymavlink import mavutil, mavwp
from pyproj import CRS, Transformer

from mavplan.cli import main
from mavplan.commands.flags import DEFAULT_FORMATS, add_mission_arguments, mission_options_from_args, parse_formats
from mavplan.formats.qgc_plan import read_plan
from mavplan.mission.options import MissionOptions
from mavplan.scenario.files import load_scenario

M = mavutil.mavlink
ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "missions" / "paper.yaml"
# Query 0 of the paper scenario, over the top of obstacle 1 and down the east side; every
# other point of it (the voronoi result below) is a free path too.
SMOOTHED = [[10.0, 90.0], [40.0, 91.0], [85.0, 90.0], [88.0, 55.0], [90.0, 20.0]]


def local(lat, lon, origin) -> np.ndarray:
    aeqd = CRS.from_proj4(f"+proj=aeqd +lat_0={origin.lat} +lon_0={origin.lon} +datum=WGS84 +units=m")
    x, y = Transformer.from_crs("EPSG:4326", aeqd, always_xy=True).transform(np.asarray(lon), np.asarray(lat))
    return np.stack([np.atleast_1d(x), np.atleast_1d(y)], axis=-1)


def result_file(tmp_path: Path, scenario_file: str = "<builtin>/paper.yaml", results: list | None = None) -> Path:
    if results is None:
        results = [
            {"query": 0, "planner": "prm", "found": True, "start": [10, 90], "goal": [90, 20],
             "path": SMOOTHED, "smoothed": SMOOTHED, "length_m": 1.0, "roadmap": None},
            {"query": 0, "planner": "voronoi", "found": True, "smoothed": SMOOTHED[::2]},
            {"query": 1, "planner": "prm", "found": False, "path": None, "smoothed": None,
             "reason": "start and goal are not connected"},
        ]
    path = tmp_path / "result.json"
    path.write_text(json.dumps({"scenario": "paper", "scenario_file": scenario_file, "seed": 0, "results": results}))
    return path


def assert_flies(back: np.ndarray, path) -> None:
    """The waypoints (local metres) are the path, and then, when RTL's straight line home is
    blocked, the path flown back to its start."""
    path = np.asarray(path, float)
    want = path if len(back) == len(path) else np.concatenate([path, path[-2::-1]])
    assert back.shape == want.shape and np.max(np.hypot(*(back - want).T)) < 0.05


def run(args: list[str], capsys) -> tuple[int, str]:
    code = main(args)
    err = capsys.readouterr().err
    return code, err


def waypoints_of(path: Path) -> list:
    loader = mavwp.MAVWPLoader()
    loader.load(str(path))
    return [loader.wp(i) for i in range(loader.count())]


def test_export_from_result_json(tmp_path, capsys):
    res = result_file(tmp_path)
    out = tmp_path / "out" / "prm.waypoints"
    out.parent.mkdir()  # export never creates directories
    code, err = run(["export", str(res), "--planner", "prm", "-o", str(out)], capsys)
    assert code == 0, err
    assert "wrote" in err
    wps = [w for w in waypoints_of(out)[1:] if w.command == M.MAV_CMD_NAV_WAYPOINT]
    origin = load_scenario(None).origin
    assert_flies(local([w.x for w in wps], [w.y for w in wps], origin), SMOOTHED)
    assert waypoints_of(out)[-1].command == M.MAV_CMD_NAV_RETURN_TO_LAUNCH


def test_export_with_mission_options(tmp_path, capsys):
    res = result_file(tmp_path)
    out = tmp_path / "v.plan"
    code, err = run(["export", str(res), "--planner", "voronoi", "--format", "plan", "-o", str(out),
                     "--end", "land", "--alt-frame", "amsl", "--no-speed-item", "--fence", "none"], capsys)
    assert code == 0, err
    m = read_plan(out)
    cmds = [it.command for it in m.planned_items()]
    assert cmds == [M.MAV_CMD_NAV_TAKEOFF] + [M.MAV_CMD_NAV_WAYPOINT] * 3 + [M.MAV_CMD_NAV_LAND]
    assert m.mission[2].frame == M.MAV_FRAME_GLOBAL and m.mission[2].z == pytest.approx(584.0 + 20.0)
    assert m.fence == []


def test_scenario_file_path_in_result(tmp_path, capsys):
    from mavplan.planning.pipeline import plan_scenario
    from mavplan.world.free_space import World

    city = load_scenario(ROOT / "missions" / "city.yaml")
    line = plan_scenario(city, World.from_scenario(city), "prm", queries=[0])[0].smoothed.tolist()
    res = result_file(tmp_path, str(ROOT / "missions" / "city.yaml"),
                      [{"query": 0, "planner": "prm", "found": True, "smoothed": line}])
    out = tmp_path / "city.geojson"
    code, err = run(["export", str(res), "-o", str(out)], capsys)
    assert code == 0, err
    doc = json.loads(out.read_text())
    assert sum(f["properties"]["kind"] == "rally" for f in doc["features"]) == 3


@pytest.mark.parametrize("args, code, message", [
    (["--planner", "prm", "--query", "1"], 3, "planner prm found no path for query 1: start and goal are not connected"),
    ([], 2, "query 0 has results of several planners (prm, voronoi); choose one with --planner"),
    (["--planner", "rrt"], 2, "no result for planner rrt query 0"),
    (["--query", "4"], 2, "no result for query 4"),
])
def test_result_json_errors(tmp_path, capsys, args, code, message):
    res = result_file(tmp_path)
    out = tmp_path / "x.plan"
    got, err = run(["export", str(res), "-o", str(out), *args], capsys)
    assert got == code
    assert message in err and err.count("\n") == 1 and "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize("doc, message", [
    ({"results": []}, "scenario_file: missing"),
    ({"scenario_file": "<builtin>/nowhere.yaml", "results": []}, "no built-in scenario 'nowhere.yaml'"),
    ({"scenario_file": "<builtin>/paper.yaml", "results": {"a": 1}}, "results: expected a list"),
    ({"scenario_file": "<builtin>/paper.yaml",
      "results": [{"query": 0, "planner": "prm", "found": True, "smoothed": [[1, 2, 3]]}]},
     "results[0].smoothed: expected a list of [x, y] points"),
    ({"scenario_file": "missing.yaml", "results": []}, "missing.yaml: file not found"),
])
def test_bad_result_json(tmp_path, capsys, doc, message):
    res = tmp_path / "result.json"
    res.write_text(json.dumps(doc))
    out = tmp_path / "x.plan"
    code, err = run(["export", str(res), "-o", str(out)], capsys)
    assert code == 2 and message in err and err.count("\n") == 1
    assert not out.exists()


def test_export_plans_a_scenario(tmp_path, capsys):
    from mavplan.planning.pipeline import plan_scenario
    from mavplan.world.free_space import World

    out = tmp_path / "paper_q1.waypoints"
    code, err = run(["export", str(PAPER), "--query", "1", "--seed", "3", "-o", str(out)], capsys)
    assert code == 0, err
    scenario = load_scenario(PAPER)
    expected = plan_scenario(scenario, World.from_scenario(scenario), "prm", queries=[1], seed=3)[0].smoothed
    wps = [w for w in waypoints_of(out)[1:] if w.command == M.MAV_CMD_NAV_WAYPOINT]
    assert_flies(local([w.x for w in wps], [w.y for w in wps], scenario.origin), expected)


@pytest.mark.parametrize("args, message", [
    (["-o", "{tmp}/x.txt"], "cannot tell the format from the file name; use --format"),
    (["-o", "{tmp}/x.plan", "--query", "7"], "there is no query 7"),
    (["-o", "{tmp}/x.plan", "--max-fence-items", "3"], "the area alone needs 4 fence items, more than the 3"),
])
def test_scenario_errors(tmp_path, capsys, args, message):
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    code, err = run(["export", str(PAPER), *args], capsys)
    assert code == 2 and message in err and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_px4_scenario_refuses_terrain(tmp_path, capsys):
    text = PAPER.read_text().replace("autopilot: ardupilot", "autopilot: px4")
    scen = tmp_path / "px4.yaml"
    scen.write_text(text)
    res = result_file(tmp_path, str(scen), [{"query": 0, "planner": "prm", "found": True, "smoothed": SMOOTHED}])
    out = tmp_path / "x.plan"
    code, err = run(["export", str(res), "-o", str(out), "--alt-frame", "terrain"], capsys)
    assert code == 2 and "PX4 does not accept terrain" in err and not out.exists()
    code, err = run(["export", str(res), "-o", str(out)], capsys)
    assert code == 0, err
    assert read_plan(out).mission[0].command == M.MAV_CMD_NAV_TAKEOFF  # no home item for PX4


def test_bad_scenario_file(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("origin: {lat: 1, lon: 2}\narea: [[0, 0], [1, 0]]\n")
    code, err = run(["export", str(bad), "-o", str(tmp_path / "x.plan")], capsys)
    assert code == 2 and str(bad) in err and err.count("\n") == 1
    assert not (tmp_path / "x.plan").exists()


def test_mission_arguments_for_plan():
    p = argparse.ArgumentParser()
    add_mission_arguments(p)
    args = p.parse_args([])
    assert args.formats == DEFAULT_FORMATS == ("plan", "waypoints", "geojson", "fence", "rally")
    assert mission_options_from_args(args) == MissionOptions()
    args = p.parse_args(["--formats", "kml,plan,kml", "--end", "none", "--fence", "none", "--max-items", "50",
                         "--max-fence-vertices", "30", "--no-speed-item", "--fence-margin", "3.5"])
    assert args.formats == ("kml", "plan")
    opts = mission_options_from_args(args)
    assert (opts.end, opts.fence, opts.max_items, opts.max_polygon_vertices, opts.speed_item, opts.fence_margin) == \
        ("none", "none", 50, 30, False, 3.5)
    with pytest.raises(SystemExit):
        p.parse_args(["--formats", "plan,gpx"])
    with pytest.raises(argparse.ArgumentTypeError, match="unknown format gpx"):
        parse_formats("gpx")


def test_export_never_overwrites_its_own_input(tmp_path, capsys):
    src = result_file(tmp_path)
    before = src.read_text()
    code, err = run(["export", str(src), "-o", str(src), "--format", "plan"], capsys)
    assert code == 2 and "is the input file itself" in err and len(err.strip().splitlines()) == 1
    assert src.read_text() == before


@pytest.mark.parametrize("ref", ["<builtin>/../../../etc/passwd", "<builtin>/.hidden.yaml"])
def test_builtin_scenario_references_stay_inside_the_package(tmp_path, capsys, ref):
    code, err = run(["export", str(result_file(tmp_path, scenario_file=ref)), "-o", str(tmp_path / "x.plan")],
                    capsys)
    assert code == 2 and "no built-in scenario" in err and not (tmp_path / "x.plan").exists()
