"""`mavplan plan` end to end: the default run as a program (python -m mavplan, as scripts call it),
the rest through mavplan.cli.main in the test's process."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

import independent as ind
from cli_run import mavplan, mavplan_process
from mavplan.planners.prm import PRMPlanner
from mavplan.planning.pipeline import run_planner
from mavplan.scenario.files import load_scenario, parse_scenario
from mavplan.world.free_space import World

TOP_KEYS = {"scenario", "seed", "results"}
# Additions to the contract: where the scenario came from (the export command uses it),
# and the smallest margin any mission's fence keeps from its route (FENCE_MARGIN must be no more).
EXTRA_TOP_KEYS = {"scenario_file", "fence"}
RESULT_KEYS = {"query", "planner", "found", "start", "goal", "path", "smoothed", "length_m", "smoothed_length_m",
               "min_clearance_m", "build_s", "query_s", "smooth_s", "roadmap"}
ORIGIN = {"lat": -35.363262, "lon": 149.165237, "alt": 584.0}


def write_scenario(path, obstacles, queries):
    doc = {"name": path.stem, "origin": ORIGIN, "area": [[0, 0], [100, 0], [100, 100], [0, 100]],
           "vehicle": {"wingspan": 2.0}, "obstacles": obstacles, "queries": queries}
    path.write_text(yaml.safe_dump(doc))
    return path


def box(x0, y0, x1, y1):
    return {"polygon": [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]}


WALLED_IN = [box(60, 60, 80, 62), box(60, 78, 80, 80), box(60, 60, 62, 80), box(78, 60, 80, 80)]


def check_result(r, scenario):
    # (a path's mission with a fence adds "fence": its margin and items)
    assert set(r) - {"fence"} == RESULT_KEYS | ({"reason", "no_path_reason"} if not r["found"] else set()), sorted(r)
    q = scenario.queries[r["query"]]
    assert r["start"] == list(q.start) and r["goal"] == list(q.goal)
    for key in ("build_s", "query_s", "smooth_s"):
        assert isinstance(r[key], float) and r[key] >= 0
    if r["found"]:
        for key in ("path", "smoothed"):
            path = np.asarray(r[key], float)
            ind.assert_safe(scenario, path, q.start, q.goal, f"{r['planner']} q{r['query']} {key}")
        assert r["length_m"] == pytest.approx(ind.length(r["path"]), rel=1e-9)
        assert r["smoothed_length_m"] == pytest.approx(ind.length(r["smoothed"]), rel=1e-9)
        assert r["smoothed_length_m"] <= r["length_m"] * (1 + 1e-3) + 1e-9  # the short-leg merge adds <= 0.1 %
        assert r["min_clearance_m"] == pytest.approx(ind.clearance(scenario, r["smoothed"]), abs=1e-6)
        assert set(r["roadmap"]) == {"nodes", "edges"}
        assert all(isinstance(v, int) and v > 0 for v in r["roadmap"].values())
    else:
        assert r["path"] is None and r["smoothed"] is None and isinstance(r["reason"], str) and r["reason"]
        assert r["no_path_reason"] in ("unreachable", "planner")
        assert r["length_m"] is None and r["smoothed_length_m"] is None and r["min_clearance_m"] is None


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    """`mavplan plan` with no arguments at all, in an empty directory."""
    cwd = tmp_path_factory.mktemp("default")
    proc = mavplan_process("plan", cwd=cwd)
    return proc, cwd / "out" / "paper"


def test_default_run_writes_the_result_contract(default_run):
    proc, out = default_run
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == ""  # messages go to stderr; stdout only with --json
    assert "query 0" in proc.stderr
    doc = json.loads((out / "result.json").read_text())
    assert TOP_KEYS <= set(doc) <= TOP_KEYS | EXTRA_TOP_KEYS
    assert doc["scenario"] == "paper" and doc["seed"] == 0
    scenario = load_scenario()
    assert [r["query"] for r in doc["results"]] == [0, 1, 2, 3, 4]
    assert {r["planner"] for r in doc["results"]} == {"prm"}
    for r in doc["results"]:
        assert r["found"]
        check_result(r, scenario)
    assert len({r["build_s"] for r in doc["results"]}) == 1  # one roadmap serves every query
    assert (out / "prm.png").stat().st_size > 0


def test_the_result_matches_the_library(default_run):
    """The CLI's paths are the library's for the same seed (local metres, full precision)."""
    _, out = default_run
    doc = json.loads((out / "result.json").read_text())
    s = load_scenario()
    run = run_planner(s, World.from_scenario(s), "prm", seed=0)
    for r, lib in zip(doc["results"], run.results):
        assert np.array_equal(np.asarray(r["path"]), lib.path)
        assert np.array_equal(np.asarray(r["smoothed"]), lib.smoothed)


def test_all_planners_one_query_seed_out_and_json(tmp_path, default_run):
    out = tmp_path / "run"
    proc = mavplan("plan", "--planner", "all", "--query", "2", "--seed", "5", "--out", out, "--json", "--no-figures")
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)  # stdout holds the JSON and nothing else
    assert doc == json.loads((out / "result.json").read_text())
    assert doc["seed"] == 5
    assert sorted(r["planner"] for r in doc["results"]) == ["prm", "visibility", "voronoi"]
    assert all(r["query"] == 2 for r in doc["results"])
    s = load_scenario()
    for r in doc["results"]:
        assert r["found"]
        check_result(r, s)
    assert "query 2" in proc.stderr and "wrote" in proc.stderr
    # a different seed gives a different PRM path than the default run's query 2
    default = json.loads((default_run[1] / "result.json").read_text())["results"][2]
    prm = next(r for r in doc["results"] if r["planner"] == "prm")
    assert prm["path"] != default["path"]
    vis = next(r for r in doc["results"] if r["planner"] == "visibility")
    assert vis["length_m"] == pytest.approx(100.181, rel=5e-4)


def test_param_takes_effect(tmp_path):
    proc = mavplan("plan", "--param", "prm.nodes=300", "--query", "0", "--out", tmp_path, "--json", "--no-figures")
    assert proc.returncode == 0, proc.stderr
    r = json.loads(proc.stdout)["results"][0]
    expand = PRMPlanner.Params().expand
    assert r["roadmap"]["nodes"] == 300 + round(expand * 300)
    proc = mavplan("plan", "--param", "prm.nodes=300", "--param", "prm.expand=0", "--query", "0",
                   "--out", tmp_path, "--json", "--no-figures")
    assert json.loads(proc.stdout)["results"][0]["roadmap"]["nodes"] == 300


def test_turn_radius_and_min_leg_take_effect(tmp_path):
    """--turn-radius is reported as flown (the tightest turn the waypoints ask for); --min-leg 0
    keeps every vertex of the rounded obstacle corners, the default merges short legs."""
    base = ("plan", "--planner", "visibility", "--query", "0", "--json", "--no-figures")
    proc = mavplan(*base, "--turn-radius", "10", "--out", tmp_path / "r")
    assert proc.returncode == 0, proc.stderr
    r = json.loads(proc.stdout)["results"][0]
    assert r["min_turn_radius_m"] == pytest.approx(10.0, abs=1e-6)
    assert "tightest turn 10 m" in proc.stderr and "allows no wider" not in proc.stderr
    merged = json.loads(mavplan(*base, "--out", tmp_path / "m").stdout)["results"][0]
    every = json.loads(mavplan(*base, "--min-leg", "0", "--out", tmp_path / "e").stdout)["results"][0]
    assert len(merged["smoothed"]) < len(every["smoothed"])
    assert every["smoothed_length_m"] == pytest.approx(every["length_m"], rel=1e-9)
    assert every["length_m"] < merged["smoothed_length_m"] <= every["length_m"] * (1 + 1e-3)


def test_a_rerun_leaves_no_mission_files_it_did_not_plan(tmp_path):
    """Mission files of planners or queries a rerun did not plan would look current (and may
    cross obstacles added since): they are removed; other files are left alone."""
    out = tmp_path / "o"
    assert mavplan("plan", "--planner", "all", "--query", "0", "--out", out, "--no-figures").returncode == 0
    assert {p.name for p in out.glob("*_q0.plan")} == {"prm_q0.plan", "voronoi_q0.plan", "visibility_q0.plan"}
    (out / "notes.plan").write_text("mine")
    proc = mavplan("plan", "--planner", "prm", "--query", "1", "--out", out, "--no-figures")
    assert proc.returncode == 0, proc.stderr
    assert {p.name for p in out.glob("*.plan")} == {"prm_q1.plan", "notes.plan"}
    assert "removed 12 files of an earlier run that this one did not write" in proc.stderr  # 3 planners x 4 files


def test_no_path_exits_3_with_the_reason(tmp_path):
    scenario = write_scenario(tmp_path / "walled.yaml", WALLED_IN,
                              [{"start": [10, 10], "goal": [70, 70]}, {"start": [10, 10], "goal": [90, 10]}])
    proc = mavplan("plan", scenario, "--planner", "all", "--out", tmp_path / "o", "--json", "--no-figures")
    assert proc.returncode == 3, proc.stderr
    doc = json.loads(proc.stdout)
    s = parse_scenario(yaml.safe_load(scenario.read_text()))
    assert len(doc["results"]) == 6
    for r in doc["results"]:
        check_result(r, s)
        assert r["found"] == (r["query"] == 1)
        if not r["found"]:  # every planner: the goal is walled in, whatever the roadmap
            assert r["no_path_reason"] == "unreachable"
            assert r["reason"].startswith("no path exists: the goal is walled in by obstacles[0].polygon")
    assert "no path" in proc.stderr


def test_a_missed_passage_exits_3_and_says_the_planner_missed_it(tmp_path):
    # a 7 m gap in a wall: 3 m of room for the centre line, which 20 random Voronoi sites miss
    scenario = write_scenario(tmp_path / "gap.yaml", [box(48, -5, 52, 46.5), box(48, 53.5, 52, 105)],
                              [{"start": [10, 20], "goal": [90, 80]}])
    proc = mavplan("plan", scenario, "--planner", "voronoi", "--param", "voronoi.preset=paper", "--param",
                   "voronoi.points=20", "--out", tmp_path / "o", "--json", "--no-figures")
    assert proc.returncode == 3, proc.stderr
    (r,) = json.loads(proc.stdout)["results"]
    assert not r["found"] and r["no_path_reason"] == "planner"
    assert "a path exists in free space" in r["reason"] and "voronoi.sites=boundary" in r["reason"]
    check = mavplan("check", scenario)
    assert check.returncode == 0 and "goal reachable" in check.stdout


@pytest.mark.parametrize("args", [
    ["--planner", "rrt"],
    ["--param", "prm.nodes=abc"],
    ["--param", "prm.bogus=1"],
    ["--param", "nodes300"],
    ["--param", "voronoi.points=1000"],  # a planner that is not being run
    ["--query", "7"],
    ["--query", "first"],
    ["--turn-radius", "-1"],
    ["--min-leg", "-1"],
    ["--max-leg", "inf"],
], ids=["planner", "param-value", "param-name", "param-form", "param-planner", "query-range", "query-text",
        "turn-radius", "min-leg", "max-leg"])
def test_bad_input_is_one_line_and_exit_2(tmp_path, args):
    out = tmp_path / "o"
    proc = mavplan("plan", "--no-figures", "--out", out, *args)
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mavplan: error:"), proc.stderr
    assert proc.stdout == ""
    assert not (out / "result.json").exists()


def test_start_inside_an_obstacle_is_one_line_and_exit_2(tmp_path):
    scenario = write_scenario(tmp_path / "inside.yaml", [box(40, 40, 60, 60)], [{"start": [50, 50], "goal": [90, 90]}])
    proc = mavplan("plan", scenario, "--out", tmp_path / "o", "--json", "--no-figures")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mavplan: error:") and "queries[0].start" in lines[0]
    assert proc.stdout == ""


SMALL = "name: t\norigin: {lat: 0, lon: 0}\narea: [[0,0],[10,0],[10,10],[0,10]]\nvehicle: {wingspan: 1}\n"


@pytest.mark.parametrize("body, words", [
    ("queries:\n  - {start: [2,2], goal: [8,8]}\nplanners:\n  prn: {nodes: 3}\n",
     ["planners.prn", "unknown planner"]),
    ("obstacles:\n  - circle: {center: [5,5], radius: 2}\nqueries:\n  - {start: [1.5,1.5], goal: [8,8]}\n"
     "rally: [[5,5.5]]\n", ["rally[0]", "inside obstacles[0].circle"]),
    ("queries:\n  - {start: [2,2], goal: [2,2]}\n", ["queries[0]", "same point"]),
], ids=["unknown-planner-section", "rally-in-obstacle", "start-is-goal"])
def test_scenario_errors_found_beyond_the_schema(tmp_path, body, words):
    path = tmp_path / "bad.yaml"
    path.write_text(SMALL + body)
    proc = mavplan("plan", path, "--out", tmp_path / "o")
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1
    assert all(w in proc.stderr for w in words), proc.stderr
    assert not (tmp_path / "o").exists()


def test_command_line_parameter_errors_name_the_flag():
    proc = mavplan("plan", "--param", "prm.nodes=abc", "--no-figures")
    assert proc.returncode == 2
    assert "--param prm.nodes" in proc.stderr
    assert "paper.yaml" not in proc.stderr
