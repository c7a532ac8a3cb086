"""`mavplan bench`: output shapes and counts, ratios to the optimum, the growth grid, parallel runs
that reproduce serial ones, the Dask executor, and one-line errors for bad input.

Speed bars (workers ratio, OMPL speed-up) are measured by benchmarks/, never asserted here.
"""

from __future__ import annotations

import csv
import importlib.util
import io
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from cli_run import mavplan_process
from mavplan.bench import Progress, ScenarioSource, run_bench
from mavplan.cli import main

PNG = b"\x89PNG\r\n\x1a\n"
# The exact optima of the paper scenario's queries, from ../shared/reference/planner-anchors.md
# (three independent implementations; the true values are at most 0.004 m longer).
ANCHOR_OPTIMUM = [111.892, 67.868, 100.181, 93.218, 91.458]
PAPER_PLANNERS = ["prm", "voronoi", "visibility"]
RUNS = 2


def run_cli(*args: str) -> int:
    return main(["bench", *args])


def one_line_error(capsys, code: int, *needles: str) -> str:
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1, err
    assert err.startswith("mavplan: error: ")
    for needle in needles:
        assert needle in err
    return err


# ------------------------------------------------------------------------------ the paper bench


@pytest.fixture(scope="module")
def paper(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("bench") / "paper"
    assert run_cli("--runs", str(RUNS), "--planners", ",".join(PAPER_PLANNERS), "--out", str(out)) == 0
    return out


@pytest.fixture(scope="module")
def doc(paper) -> dict:
    return json.loads((paper / "bench.json").read_text())


def test_writes_every_output(paper):
    names = {"bench.json", "bench.csv", "report.md", "fig22_time.png", "fig23_length.png",
             *(f"query_{q}.png" for q in range(5))}
    assert {p.name for p in paper.iterdir()} == names  # and no temporary leftovers
    for name in names:
        if name.endswith(".png"):
            assert (paper / name).read_bytes()[:8] == PNG


def test_json_has_every_run_and_metadata(doc):
    runs = doc["runs"]
    assert len(runs) == len(PAPER_PLANNERS) * 5 * RUNS
    seen = {(r["planner"], r["query"], r["seed"]) for r in runs}
    assert seen == {(p, q, s) for p in PAPER_PLANNERS for q in range(5) for s in range(RUNS)}
    meta = doc["metadata"]
    assert meta["workers"] == 1 and meta["executor"] == "process"
    assert meta["machine"]["cpus"] >= 1 and meta["versions"]["mavplan"]
    assert "tracemalloc" in meta["memory"]
    assert len(doc["summary"]) == len(PAPER_PLANNERS) * 5
    for s in doc["summary"]:
        assert s["runs"] == RUNS and s["success"] == RUNS
        assert s["build_s"]["min"] <= s["build_s"]["median"] <= s["build_s"]["max"]
    for r in runs:
        assert r["found"] and r["success"] and r["raw_free"] and r["smoothed_free"]
        assert r["build_s"] > 0 and r["query_s"] > 0 and r["smooth_s"] >= 0
        assert r["peak_mem_mib"] > 0
        assert len(r["smoothed"]) >= 2 and r["smoothed"][0] == r["start"] and r["smoothed"][-1] == r["goal"]


def test_optimum_matches_the_anchors(doc):
    # The anchors wrap arcs from inside (vertices on the arc); the world wraps them from outside
    # (circumscribed 64-gons, 1/cos(pi/64) = 1.0012 times the radius: 1.7 cm on the 14 m inflated
    # circle), and keep 1 cm more than the wingspan (SAFETY_EPS, for coordinate rounding), so
    # ours may be a little longer, never shorter.
    for o, anchor in zip(doc["optimum"], ANCHOR_OPTIMUM):
        assert anchor - 1e-3 <= o["length_m"] <= anchor + 0.04


def test_ratios_to_the_optimum_are_never_below_one(doc):
    for r in doc["runs"]:
        best = doc["optimum"][r["query"]]["length_m"]
        assert r["optimum_m"] == best
        assert r["ratio"] == pytest.approx(r["length_m"] / best)
        assert r["ratio"] >= 1 - 1e-9 and r["smoothed_ratio"] >= 1 - 1e-9
        assert r["smoothed_length_m"] <= r["length_m"] * (1 + 1e-3) + 1e-9  # the short-leg merge adds <= 0.1 %
        assert r["smoothed_length_m"] >= ANCHOR_OPTIMUM[r["query"]] - 1e-3  # an independent lower bound


def test_csv_matches_json(paper, doc):
    rows = list(csv.DictReader(io.StringIO((paper / "bench.csv").read_text())))
    assert len(rows) == len(doc["runs"])
    for row, run in zip(rows, doc["runs"]):
        assert (row["planner"], int(row["query"]), int(row["seed"])) == (run["planner"], run["query"], run["seed"])
        assert float(row["smoothed_length_m"]) == run["smoothed_length_m"]
        assert float(row["total_s"]) == pytest.approx(run["build_s"] + run["query_s"] + run["smooth_s"])


def test_report_has_the_paper_table_and_every_run(paper, doc):
    text = (paper / "report.md").read_text()
    table = text.split("## Table 1")[1].split("\n## ")[0]
    header = next(line for line in table.splitlines() if line.startswith("|  |"))
    assert [c.strip() for c in header.strip("|").split("|")][1:] == \
        ["sim 1-2", "sim 3-4", "sim 5-6", "sim 7-8", "sim 9-10", "all"]
    assert "**paper**" in table and "≈ 24" in table and "≈ 30" in table and "no large differences" in table
    assert "[10 90]" in table and "[95 70]" in table
    for name in PAPER_PLANNERS:
        assert f"| {name}: roadmap time [s] |" in table and f"| {name}: success | {RUNS}/{RUNS} |" in table
    every = text.split("## Every run")[1]
    assert sum(1 for line in every.splitlines() if line.startswith("| ") and "planner" not in line) == len(doc["runs"])
    assert "1 worker(s)" in text


# ------------------------------------------------------------------------------ generate and grid


def test_generated_scenario_goes_to_its_default_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert run_cli("--generate", "8", "--size", "80", "--queries", "2", "--runs", "1", "--planners", "prm,voronoi",
                   "--no-figures", "--no-memory") == 0
    [out] = list((tmp_path / "out").iterdir())
    assert out.name.startswith("random-8x80m")
    doc = json.loads((out / "bench" / "bench.json").read_text())
    assert len(doc["optimum"]) == 2 and len(doc["runs"]) == 2 * 2
    assert all(r["obstacles"] == 8 for r in doc["runs"])
    assert all(r["peak_mem_mib"] is None for r in doc["runs"])
    assert not any(name.endswith(".png") for name in os.listdir(out / "bench"))


def test_tiny_grid(tmp_path):
    out = tmp_path / "grid"
    assert run_cli("--grid", "--grid-nodes", "100,300", "--grid-points", "80,240", "--grid-obstacles", "0,6",
                   "--size", "60", "--queries", "1", "--runs", "1", "--out", str(out)) == 0
    assert {p.name for p in out.iterdir()} == {"growth.csv", "growth.md", "growth.png"}
    rows = list(csv.DictReader(io.StringIO((out / "growth.csv").read_text())))
    cells = {(int(r["obstacles"]), r["planner"], int(r["size"])) for r in rows}
    assert cells == {(n, p, s) for n in (0, 6) for p, sizes in (("prm", (100, 300)), ("voronoi", (80, 240)))
                     for s in sizes}
    for r in rows:
        assert float(r["build_s_median"]) > 0 and float(r["peak_mem_mib_median"]) > 0
    prm = {(int(r["obstacles"]), int(r["size"])): float(r["roadmap_nodes"]) for r in rows if r["planner"] == "prm"}
    assert prm[(0, 300)] > prm[(0, 100)] >= 100
    md = (out / "growth.md").read_text()
    assert md.count("\n| 0 |") + md.count("\n| 6 |") == len(rows)


# ------------------------------------------------------------------------------ executors


def _lengths(bench) -> list[tuple]:
    return [(r.planner, r.query, r.seed, r.length_m, r.smoothed_length_m, r.roadmap_nodes) for r in bench.records]


@pytest.fixture(scope="module")
def serial():
    return run_bench(ScenarioSource(), ["prm", "voronoi"], runs=1, seed=3, memory=False)


def test_two_workers_reproduce_one(serial):
    parallel = run_bench(ScenarioSource(), ["prm", "voronoi"], runs=1, seed=3, workers=2, memory=False)
    assert _lengths(parallel) == _lengths(serial)
    assert parallel.execution.workers == 2
    assert {r.worker_pid for r in serial.records} == {os.getpid()}
    assert os.getpid() not in {r.worker_pid for r in parallel.records}


def test_dask_local_cluster(serial):
    pytest.importorskip("dask.distributed")
    # one worker process: what is under test is the way through dask (two workers in parallel:
    # test_two_workers_reproduce_one); each more worker process is a second of CPU to start
    on_dask = run_bench(ScenarioSource(), ["prm", "voronoi"], runs=1, seed=3, workers=1, executor="dask",
                        memory=False)
    assert _lengths(on_dask) == _lengths(serial)
    assert on_dask.execution.executor == "dask" and on_dask.execution.scheduler == "LocalCluster"
    assert os.getpid() not in {r.worker_pid for r in on_dask.records}


def test_progress_bar_only_on_a_terminal():
    quiet = io.StringIO()
    bar = Progress(2, stream=quiet)
    bar.update(), bar.update()
    assert quiet.getvalue() == ""
    loud = io.StringIO()
    bar = Progress(2, stream=loud, enabled=True)
    bar.update()
    assert "[" + "#" * 15 + "." * 15 + "] 1/2 runs" in loud.getvalue()
    bar.update()
    assert loud.getvalue().endswith("\n") and "2/2 runs" in loud.getvalue()


# ------------------------------------------------------------------------------ OMPL


# OMPL runs in a process of its own, as a user runs it: its nanobind bindings report their
# objects as leaked when the interpreter that imported them exits, which would trail the test
# run's summary (so the test process never imports ompl; find_spec does not).
needs_ompl = pytest.mark.skipif(importlib.util.find_spec("ompl") is None, reason="the ompl extra is not installed")


def bench_process(*args: str) -> subprocess.CompletedProcess:
    return mavplan_process("bench", *args, timeout=600)


@needs_ompl
def test_ompl_planners_are_checked_by_our_world(tmp_path):
    out = tmp_path / "ompl"
    r = bench_process("--runs", "1", "--planners", "prm,ompl:PRM,ompl:RRTConnect", "--param", "ompl:PRM.milestones=300",
                      "--no-memory", "--no-figures", "--out", str(out))
    assert r.returncode == 0, r.stderr
    doc = json.loads((out / "bench.json").read_text())
    ompl = [r for r in doc["runs"] if r["planner"].startswith("ompl:")]
    assert len(ompl) == 2 * 5
    for r in ompl:
        assert r["found"], r["reason"]
        assert isinstance(r["smoothed_free"], bool) and isinstance(r["raw_free"], bool)
        assert r["success"] == (r["smoothed_free"] and r["intrusion_m"] <= 1e-6)
        assert r["smoothed_length_m"] <= r["length_m"] + 1e-9
    prm = [r for r in ompl if r["planner"] == "ompl:PRM"]
    assert all(r["roadmap_nodes"] >= 300 for r in prm)
    [comparison] = [c for c in doc["ompl_comparison"] if c["planner"] == "ompl:PRM"]
    assert comparison["reference"] == "prm" and comparison["build_s_speedup"] > 0
    assert "## Against OMPL" in (out / "report.md").read_text()


# ------------------------------------------------------------------------------ one-line errors


def test_unknown_planner(tmp_path, capsys):
    code = run_cli("--planners", "prm,nope", "--out", str(tmp_path / "o"))
    one_line_error(capsys, code, "unknown planner 'nope'")
    assert not (tmp_path / "o").exists()


def _hide(monkeypatch, *modules: str) -> None:
    for name in modules:
        monkeypatch.setitem(sys.modules, name, None)  # import now raises ImportError


def test_ompl_without_the_package(tmp_path, capsys, monkeypatch):
    _hide(monkeypatch, "ompl", "ompl.base", "ompl.geometric", "ompl.util")
    code = run_cli("--planners", "prm,ompl:PRM", "--out", str(tmp_path / "o"))
    one_line_error(capsys, code, "ompl:PRM", "pip install -e '.[ompl]'")
    assert not (tmp_path / "o").exists()


@needs_ompl
def test_unknown_ompl_planner(tmp_path):
    r = bench_process("--planners", "ompl:Nope", "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert r.stderr.startswith("mavplan: error: ") and "ompl:Nope" in r.stderr and "ompl:PRM" in r.stderr


def test_dask_without_the_package(tmp_path, capsys, monkeypatch):
    _hide(monkeypatch, "dask", "dask.distributed", "distributed")
    code = run_cli("--executor", "dask", "--runs", "1", "--planners", "prm", "--out", str(tmp_path / "o"))
    one_line_error(capsys, code, "pip install -e '.[dask]'")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("args, needle", [
    (("no-such-file.yaml",), "no-such-file.yaml: file not found"),
    (("--runs", "0"), "--runs"),
    (("--workers", "0"), "--workers"),
    (("--scheduler", "tcp://127.0.0.1:1"), "--scheduler"),
    (("--param", "prm.nodes=many"), "nodes"),
    (("--param", "voronoi.points=50"), "not being run"),
    (("--generate", "5", "missions/paper.yaml"), "not both"),
    (("--size", "50"), "--size"),
    (("--grid", "--grid-nodes", "1k"), "--grid-nodes"),
    (("--grid", "--generate", "5"), "--grid"),
    (("--param", "prm.nodes=abc"), "--param prm.nodes: expected a whole number"),
    (("--seed", "-5"), "--seed: must be a whole number >= 0"),
    (("--generate", "0", "--size", "12"), "--size: the generated area's side must be 20 to 70,710 m, got 12"),
    (("--generate", "5", "--size", "inf"), "--size"),
    (("--generate", "5", "--size", "2e5"), "--size"),
    (("--grid", "--size", "5"), "--size"),
    (("--queries", "2"), "--queries: only with --generate or --grid"),
    (("--grid-obstacles", "5"), "--grid-obstacles: only with --grid"),
    (("--executor", "dask", "--scheduler", "notanaddress"), "not a Dask scheduler address"),
])
def test_bad_input(tmp_path, capsys, args, needle):
    code = run_cli("--planners", "prm", "--out", str(tmp_path / "o"), *args)
    one_line_error(capsys, code, needle)
    assert not (tmp_path / "o").exists()


def test_unknown_planner_section_in_the_scenario(tmp_path, capsys):
    """The same file is refused by check and plan: bench must not run it with defaults."""
    scenario = tmp_path / "typo.yaml"
    text = (Path(__file__).parent.parent / "missions" / "paper.yaml").read_text()
    assert "\nplanners:\n" in text
    scenario.write_text(text.replace("\nplanners:\n", "\nplanners:\n  pmr: {nodes: 3000}\n"))
    code = run_cli(str(scenario), "--planners", "prm", "--runs", "1", "--out", str(tmp_path / "o"))
    one_line_error(capsys, code, "typo.yaml: planners.pmr: unknown planner")
    assert not (tmp_path / "o").exists()


def test_out_is_checked_before_any_run(tmp_path, capsys, monkeypatch):
    (tmp_path / "afile").write_text("x")
    import mavplan.bench  # the command imports run_bench from here when it runs

    monkeypatch.setattr(mavplan.bench, "run_bench", lambda *a, **k: pytest.fail("ran before checking --out"))
    code = run_cli("--planners", "prm", "--out", str(tmp_path / "afile" / "x"))
    one_line_error(capsys, code, "afile is not a directory")


def test_reused_out_keeps_nothing_stale_and_a_failed_write_changes_nothing(tmp_path, capsys):
    out = tmp_path / "o"
    assert run_cli("--planners", "visibility", "--runs", "1", "--out", str(out)) == 0
    assert {p.name for p in out.glob("query_*.png")} == {f"query_{q}.png" for q in range(5)}
    single = tmp_path / "single.yaml"
    single.write_text("origin: {lat: 47.0, lon: 8.0, alt: 400}\narea: [[0, 0], [50, 0], [50, 50], [0, 50]]\n"
                      "vehicle: {wingspan: 1}\nqueries: [{start: [5, 5], goal: [45, 45]}]\n")
    assert run_cli(str(single), "--planners", "visibility", "--runs", "3", "--out", str(out)) == 0
    assert {p.name for p in out.glob("query_*.png")} == {"query_0.png"}
    header = next(l for l in (out / "report.md").read_text().splitlines() if l.startswith("|  |"))
    assert "sim 1-3" in header and "ran 3 times" in (out / "report.md").read_text()
    capsys.readouterr()
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    (out / "query_0.png").unlink()
    (out / "query_0.png").mkdir()  # a directory where a figure must go: nothing may be written
    code = run_cli(str(single), "--planners", "visibility", "--runs", "1", "--out", str(out))
    one_line_error(capsys, code, "query_0.png: exists and is not a regular file")
    after = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    assert after == {k: v for k, v in before.items() if k != "query_0.png"}
    assert not [p for p in out.iterdir() if p.name.startswith(".mavplan-staging")]


def test_results_on_stdout_and_the_worker_count_that_ran(tmp_path, capsys):
    assert run_cli("--planners", "visibility", "--runs", "1", "--workers", "8", "--out", str(tmp_path / "o")) == 0
    out = capsys.readouterr().out
    assert "optimum q0: 111.9" in out and "5 runs with 5 worker(s)" in out
