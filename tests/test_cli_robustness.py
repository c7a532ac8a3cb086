"""User mistakes and hostile inputs at the command line: one line, exit code 2, nothing
written where it should not be, no file trusted that no longer fits its scenario."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from mavplan.cli import main
from mavplan.commands.common import safe_name

ORIGIN = {"lat": -35.363262, "lon": 149.165237, "alt": 584.0}
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def scenario_file(path: Path, obstacles=(), queries=None, name=None, planners=None) -> Path:
    doc = {"name": name or path.stem, "origin": ORIGIN, "area": [[0, 0], [100, 0], [100, 100], [0, 100]],
           "vehicle": {"wingspan": 2.0}, "obstacles": list(obstacles),
           "queries": queries or [{"start": [10, 50], "goal": [90, 50]}]}
    if planners:
        doc["planners"] = planners
    path.write_text(yaml.safe_dump(doc))
    return path


def box(x0, y0, x1, y1):
    return {"polygon": [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]}


def run(capsys, *args) -> tuple[int, str]:
    code = main([str(a) for a in args])
    return code, capsys.readouterr().err


def usage(capsys, *args) -> tuple[int, str]:
    """An argparse error: SystemExit with its code, and stderr."""
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in args])
    return exc.value.code, capsys.readouterr().err


def one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mavplan"), err
    assert "Traceback" not in err and "internal error" not in err
    return lines[0]


# --------------------------------------------------------------------------- export re-checks its path


def planned(tmp_path: Path, capsys) -> tuple[Path, Path]:
    scen = scenario_file(tmp_path / "s.yaml")
    code, err = run(capsys, "plan", scen, "--out", tmp_path / "out", "--no-figures")
    assert code == 0, err
    return scen, tmp_path / "out" / "result.json"


def test_export_of_a_result_still_valid(tmp_path, capsys):
    _, res = planned(tmp_path, capsys)
    code, err = run(capsys, "export", res, "-o", tmp_path / "x.plan")
    assert code == 0, err
    assert (tmp_path / "x.plan").is_file()


def test_export_refuses_a_path_through_an_obstacle_added_since(tmp_path, capsys):
    scen, res = planned(tmp_path, capsys)
    scenario_file(scen, obstacles=[box(45, 0, 55, 90)])  # across the planned route, a gap at the top
    code, err = run(capsys, "export", res, "-o", tmp_path / "x.plan")
    assert code == 2
    line = one_error_line(err)
    assert str(res) in line and "planner prm query 0" in line and str(scen.resolve()) in line
    assert "no longer collision-free" in line and "re-run mavplan plan" in line
    assert not (tmp_path / "x.plan").exists()


@pytest.mark.parametrize("edit, words", [
    (lambda p: p.insert(1, [1e9, 0.0]), "point 1 (1e+09, 0) is outside the area"),
    (lambda p: p.__setitem__(0, [1e9, 0.0]), "the path's start"),
    (lambda p: p.insert(1, [50.0, 98.5]), "no longer collision-free"),  # within the wingspan of the boundary
])
def test_export_refuses_a_hand_edited_path(tmp_path, capsys, edit, words):
    _, res = planned(tmp_path, capsys)
    doc = json.loads(res.read_text())
    edit(doc["results"][0]["smoothed"])
    res.write_text(json.dumps(doc))
    code, err = run(capsys, "export", res, "-o", tmp_path / "x.plan")
    assert code == 2 and words in one_error_line(err) and "results[0].smoothed" in err
    assert not (tmp_path / "x.plan").exists()


def test_export_names_the_result_file_when_its_scenario_is_gone(tmp_path, capsys):
    scen, res = planned(tmp_path, capsys)
    scen.unlink()
    code, err = run(capsys, "export", res, "-o", tmp_path / "x.plan")
    line = one_error_line(err)
    assert code == 2 and line.startswith(f"mavplan: error: {res}: scenario_file: {scen.resolve()}: file not found")
    assert "comes from the result file" in line


@pytest.mark.parametrize("args, words", [
    (["--format", "waypoints", "-o", "{tmp}/b.plan"], "the suffix .plan is for plan files, but --format is waypoints"),
    (["--format", "plan", "-o", "{tmp}/b.kml"], "the suffix .kml is for kml files"),
])
def test_export_suffix_contradicting_format(tmp_path, capsys, args, words):
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    code, err = run(capsys, "export", scenario_file(tmp_path / "s.yaml"), *args)
    assert code == 2 and words in one_error_line(err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.yaml"]


def test_export_format_with_a_neutral_suffix(tmp_path, capsys):
    code, err = run(capsys, "export", scenario_file(tmp_path / "s.yaml"), "--format", "waypoints",
                    "-o", tmp_path / "m.txt")
    assert code == 0, err
    assert (tmp_path / "m.txt").read_text().startswith("QGC WPL 110")


# --------------------------------------------------------------------------- names as paths


@pytest.mark.parametrize("name, safe", [
    ("paper", "paper"), ("../../escaped", "_.._escaped"), ("/tmp/abs", "_tmp_abs"), ("..", "scenario"),
    ("a b/c\\d:e", "a_b_c_d_e"), ("v1.2-x_y", "v1.2-x_y"), (".hidden", "hidden"), ("", "scenario"),
])
def test_safe_name(name, safe):
    assert safe_name(name) == safe


@pytest.mark.parametrize("name", ["../../escaped", "/tmp/mavplan_abs_escape_test", "a/../../b"])
def test_plan_and_show_keep_names_inside_the_output_root(tmp_path, capsys, monkeypatch, name):
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    scen = scenario_file(tmp_path / "s.yaml", name=name)
    code, err = run(capsys, "plan", scen, "--no-figures")
    assert code == 0, err
    code, err = run(capsys, "show", scen)
    assert code == 0, err
    outside = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*") if work not in p.parents and p != work)
    assert outside == [Path("a"), Path("s.yaml")]
    assert not Path("/tmp/mavplan_abs_escape_test").exists()
    assert (work / "out" / safe_name(name) / "result.json").is_file()
    assert (work / f"{safe_name(name)}.png").read_bytes()[:8] == PNG_SIGNATURE


# --------------------------------------------------------------------------- stale outputs


def test_a_rerun_removes_every_file_it_does_not_write_again(tmp_path, capsys):
    """Files of an earlier run that this one does not write (the failed query's mission files,
    those of a planner, a query and a format this run did not plan, old figures) would look
    current: they are removed. Files with other names are left alone."""
    walled = [box(60, 60, 80, 62), box(60, 78, 80, 80), box(60, 60, 62, 80), box(78, 60, 80, 80)]
    scen = scenario_file(tmp_path / "w.yaml", walled,
                         [{"start": [10, 10], "goal": [70, 70]}, {"start": [10, 10], "goal": [90, 10]}])
    out = tmp_path / "out"
    out.mkdir()
    old = ["prm_q0.plan", "prm_q0.waypoints", "prm_q0.geojson", "prm_q0.kml", "voronoi_q0.plan", "prm_q10.plan",
           "prm_q1.kml", "voronoi.png", "prm.png"]
    kept = ["prm_q0.plan.bak", "notes.txt", "plan.png", "voronoi_q1.plan~"]
    for name in old + kept:
        (out / name).write_text("from an earlier run")
    code, err = run(capsys, "plan", scen, "--out", out, "--no-figures")
    assert code == 3, err
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(kept + ["prm_q1.plan", "prm_q1.waypoints", "prm_q1.geojson", "prm_q1.fence.txt",
                                   "result.json"])
    assert all((out / name).read_text() == "from an earlier run" for name in kept)
    assert f"removed {len(old)} files of an earlier run that this one did not write" in err


# --------------------------------------------------------------------------- mission limits


def many_boxes(n: int) -> list:
    """n small squares in rows of 10 above y = 55, away from the query below them."""
    return [box(5 + 9 * (i % 10), 55 + 6 * (i // 10), 7 + 9 * (i % 10), 57 + 6 * (i // 10)) for i in range(n)]


def test_a_fence_over_the_limit_is_fitted_to_it(tmp_path, capsys):
    """40 boxes need 164 fence items as drawn; with room for 100, the fence is fitted: every
    shape contains its boxes and keeps 2 m from the route, and the summary says what changed."""
    from independent_fence import fence_problems
    from mavplan.scenario.files import load_scenario

    scen = scenario_file(tmp_path / "city.yaml", many_boxes(40), [{"start": [10, 10], "goal": [90, 40]}])
    out = tmp_path / "out"
    code, err = run(capsys, "plan", scen, "--out", out, "--max-fence-items", "100", "--no-figures")
    assert code == 0, err
    assert "prm query 0: fence: " in err and "each still containing its obstacles" in err
    assert fence_problems(out / "prm_q0.plan", load_scenario(scen), 100) == []


def test_a_fence_whose_area_cannot_fit_fails_before_planning(tmp_path, capsys):
    scen = scenario_file(tmp_path / "s.yaml")
    out = tmp_path / "out"
    code, err = run(capsys, "plan", scen, "--out", out, "--max-fence-items", "3")
    line = one_error_line(err)
    assert code == 2 and line == (f"mavplan: error: {scen}: fence: the area alone needs 4 fence items, more than the "
                                  "3 the vehicle stores (--max-fence-items); use --fence none")
    assert not out.exists()  # failed before planning: nothing written


def test_the_inflated_fence_is_a_usage_error(capsys):
    code, err = usage(capsys, "plan", "--fence", "inflated")
    assert code == 2 and "argument --fence: invalid choice: 'inflated'" in one_error_line(err)


def test_a_mission_too_long_keeps_result_json_and_names_the_query(tmp_path, capsys):
    scen = scenario_file(tmp_path / "s.yaml", [box(45, 20, 55, 80)])
    out = tmp_path / "out"
    code, err = run(capsys, "plan", scen, "--out", out, "--max-items", "8", "--max-leg", "5", "--no-figures")
    assert code == 2
    line = err.strip().splitlines()[-1]
    assert line.startswith(f"mavplan: error: {scen}: prm query 0: mission: the mission has ")
    assert "more than the limit of 8 (set by --max-items)" in line and str(out / "result.json") in line
    doc = json.loads((out / "result.json").read_text())
    assert doc["results"][0]["found"]
    assert not (out / "prm_q0.plan").exists()


# --------------------------------------------------------------------------- bad options


@pytest.mark.parametrize("args, words", [
    (["plan", "--seed", "-1"], "mavplan plan: error: argument --seed: must be a whole number >= 0, got -1 "
                               "(see mavplan plan --help)"),
    (["plan", "--seed", "1.5"], "mavplan plan: error: argument --seed: invalid int value: '1.5' "
                                "(see mavplan plan --help)"),
    (["export", "x.yaml", "-o", "x.plan", "--seed", "-3"], "mavplan export: error: argument --seed: must be"),
    (["export", "x.yaml"], "mavplan export: error: the following arguments are required: -o/--output "
                           "(see mavplan export --help)"),
    (["plan", "--fence", "big"], "mavplan plan: error: argument --fence: invalid choice: 'big'"),
    (["nosuch"], "mavplan: error: argument COMMAND: invalid choice: 'nosuch'"),
])
def test_usage_errors_are_one_line(capsys, args, words):
    code, err = usage(capsys, *args)
    assert code == 2
    assert one_error_line(err).startswith(words), err


def test_output_locations_that_are_files(tmp_path, capsys):
    scen = scenario_file(tmp_path / "s.yaml")
    (tmp_path / "afile").write_text("keep")
    for args, words in ((["plan", scen, "--out", tmp_path / "afile"], "--out: "),
                        (["plan", scen, "--out", tmp_path / "afile" / "sub"], "is a file"),
                        (["export", scen, "-o", tmp_path / "afile" / "x.plan"], "a parent directory is a file"),
                        (["show", scen, "-o", tmp_path / "afile" / "x.png"], "a parent directory is a file")):
        code, err = run(capsys, *args)
        assert code == 2 and words in one_error_line(err), err
    assert (tmp_path / "afile").read_text() == "keep"


def test_export_to_a_fifo_is_refused(tmp_path, capsys):
    import os

    fifo = tmp_path / "m.plan"
    os.mkfifo(fifo)
    code, err = run(capsys, "export", scenario_file(tmp_path / "s.yaml"), "-o", fifo)
    assert code == 2 and "exists and is a FIFO" in one_error_line(err)


def test_broken_pipe_is_quiet(tmp_path):
    """`mavplan check | head -1`: the reader goes away; no traceback, no message."""
    proc = subprocess.Popen([sys.executable, "-c", "import sys; from mavplan.cli import main; sys.exit(main(['check']))"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()  # as `head` does once it has its lines
    _, err = proc.communicate(timeout=120)
    assert err == b""
    assert proc.returncode in (0, 141)


# --------------------------------------------------------------------------- check, show


def test_check_validates_planner_settings_as_plan_does(tmp_path, capsys):
    scen = scenario_file(tmp_path / "p.yaml", planners={"prm": {"nodes": -5}})
    code, err = run(capsys, "check", scen)
    line = one_error_line(err)
    assert code == 2 and line == f"mavplan: error: {scen}: planners.prm.nodes: must be at least 2, got -5"
    code, err_plan = run(capsys, "plan", scen, "--out", tmp_path / "o")
    assert code == 2 and err_plan == err
    scen = scenario_file(tmp_path / "q.yaml", planners={"voronoi": {"sites": "grid"}})
    code, err = run(capsys, "check", scen)
    assert code == 2 and "planners.voronoi.sites: expected one of boundary, random" in one_error_line(err)


@pytest.mark.parametrize("suffix, magic", [(".svg", b"<?xml"), (".jpg", b"\xff\xd8"), (".pdf", b"%PDF"),
                                           (".png", PNG_SIGNATURE)])
def test_show_writes_the_format_of_the_suffix(tmp_path, capsys, suffix, magic):
    out = tmp_path / f"fig{suffix}"
    code, err = run(capsys, "show", "-o", out)
    assert code == 0, err
    assert out.read_bytes().startswith(magic)


def test_show_refuses_an_unknown_suffix(tmp_path, capsys):
    code, err = run(capsys, "show", "-o", tmp_path / "fig.xyz")
    assert code == 2 and "unsupported figure format 'xyz'" in one_error_line(err)
    assert list(tmp_path.iterdir()) == []


def test_show_default_file_is_named_after_the_scenario(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, err = run(capsys, "show")
    assert code == 0, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["paper.png"]
    assert (tmp_path / "paper.png").read_bytes().startswith(PNG_SIGNATURE)


# --------------------------------------------------------------------------- leaving at once

def _entry(code: str, *args: str) -> subprocess.CompletedProcess:
    """Run ``code`` and then the ``mavplan`` program's entry with ``args``, in a new interpreter."""
    script = f"import sys\n{code}\nsys.argv = ['mavplan', *{list(args)!r}]\nfrom mavplan.cli import entry\nentry()\n"
    return subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)


def test_the_program_leaves_with_mains_exit_code_its_whole_output_and_its_exit_handlers_run(tmp_path):
    proc = _entry("import atexit; atexit.register(lambda: print('exit handler ran', file=sys.stderr))", "planners")
    assert proc.returncode == 0 and "exit handler ran" in proc.stderr
    through_main = subprocess.run([sys.executable, "-c", "import sys; from mavplan.cli import main; "
                                   "sys.exit(main(['planners']))"], capture_output=True, text=True, timeout=120)
    assert through_main.returncode == 0 and len(through_main.stdout) > 200
    assert proc.stdout == through_main.stdout  # all of it, though the process ended without Python's teardown
    bad = _entry("", "check", str(tmp_path / "missing.yaml"))
    assert bad.returncode == 2 and bad.stderr.startswith("mavplan: error:")


_COUNT_THREADS = ("import atexit, os\n"
                  "def threads():\n"
                  "    import numpy, scipy.linalg  # each loads an OpenBLAS, with its thread pool\n"
                  "    print('threads', len(os.listdir('/proc/self/task')), os.environ['OPENBLAS_NUM_THREADS'], "
                  "file=sys.stderr)\n"
                  "atexit.register(threads)")


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="counts threads in /proc (Linux)")
def test_the_program_runs_without_a_blas_thread_pool_unless_the_user_asks_for_one(monkeypatch):
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    proc = _entry(_COUNT_THREADS, "planners")
    assert proc.returncode == 0 and "threads 1 1" in proc.stderr
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")
    chosen = _entry(_COUNT_THREADS, "planners")
    assert chosen.returncode == 0 and "threads 1 2" not in chosen.stderr and " 2\n" in chosen.stderr


def test_the_program_collects_cycles_less_often_unless_it_was_told_otherwise():
    show = "import atexit, gc; atexit.register(lambda: print('thresholds', gc.get_threshold(), file=sys.stderr))"
    proc = _entry(show, "planners")
    assert proc.returncode == 0 and "thresholds (10000, 10, 10)" in proc.stderr
    chosen = _entry(f"{show}\ngc.set_threshold(500, 5, 5)", "planners")
    assert chosen.returncode == 0 and "thresholds (500, 5, 5)" in chosen.stderr


def test_the_program_waits_for_a_thread_that_is_not_a_daemon():
    proc = _entry("import threading, time\n"
                  "threading.Thread(target=lambda: (time.sleep(0.5), print('thread done', flush=True))).start()",
                  "planners")
    assert proc.returncode == 0 and proc.stdout.rstrip().endswith("thread done")


def test_the_program_is_quiet_when_its_reader_goes_away():
    proc = subprocess.Popen([sys.executable, "-m", "mavplan", "check"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()
    _, err = proc.communicate(timeout=120)
    assert err == b"" and proc.returncode in (0, 141)
