"""Outputs are never half-written: `plan` swaps its whole output set in at once, a failure
part-way leaves the previous set byte for byte, a rerun removes what it no longer writes;
`-o -` is stdout; a missing directory outside --out is an error, not created."""

from __future__ import annotations

import errno
import itertools
import os
from contextlib import contextmanager
from pathlib import Path

import pytest
import yaml

import mavplan.atomic as atomic
import mavplan.figures.map as plotting
import mavplan.figures.planner as planner_module
from mavplan.cli import main
from mavplan.formats.base import FORMATS
from mavplan.outputset import STAGING_PREFIX

ORIGIN = {"lat": -35.363262, "lon": 149.165237, "alt": 584.0}


def scenario(tmp_path: Path, goal=(90, 50)) -> Path:
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump({
        "name": "s", "origin": ORIGIN, "area": [[0, 0], [100, 0], [100, 100], [0, 100]], "vehicle": {"wingspan": 2.0},
        "obstacles": [{"polygon": [[45, 30], [55, 30], [55, 70], [45, 70]]}],
        "queries": [{"start": [10, 50], "goal": list(goal)}, {"start": [10, 20], "goal": [90, 80]}]}))
    return path


def snapshot(directory: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(directory.iterdir())}


def one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert err and err[-1].startswith("mavplan: error: ") and not any("Traceback" in e for e in err), err
    return err[-1]


@contextmanager
def disk_full_at(k: int, monkeypatch):
    """The k-th file written (1-based, counted over every atomic write: mission files, figures,
    result.json) fails after its data went out, as a full disk fails a write."""
    counter = itertools.count(1)
    original = atomic.atomic_path

    @contextmanager
    def failing(target):
        n = next(counter)
        with original(target) as tmp:
            yield tmp
            if n == k:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(atomic, "atomic_path", failing)
    monkeypatch.setattr(plotting, "atomic_path", failing)
    monkeypatch.setattr(planner_module, "atomic_path", failing)
    yield counter


def test_a_full_disk_part_way_leaves_the_previous_set_byte_for_byte(tmp_path, capsys, monkeypatch):
    scen = scenario(tmp_path)
    out = tmp_path / "out"
    assert main(["plan", str(scen), "--out", str(out), "--query", "0"]) == 0
    before = snapshot(out)
    assert {"result.json", "prm.png", "prm_q0.plan", "prm_q0.geojson"} <= set(before)
    # a different run (another seed, both queries) would change or add every file
    with disk_full_at(10 ** 9, monkeypatch) as counter:
        assert main(["plan", str(scen), "--out", str(tmp_path / "count"), "--seed", "3"]) == 0
    files = next(counter) - 1
    assert files >= 8
    capsys.readouterr()
    for k in range(1, files + 1):
        with disk_full_at(k, monkeypatch):
            code = main(["plan", str(scen), "--out", str(out), "--seed", "3"])
        assert code == 2
        line = one_line(capsys)
        assert f"{out}/" in line and STAGING_PREFIX not in line  # names the file as the user knows it
        assert line.endswith(f": cannot write (No space left on device); the files in {out} are as they were")
        assert snapshot(out) == before, f"failure at file {k} of {files} changed the previous set"
        assert not any(p.name.startswith(STAGING_PREFIX) for p in out.iterdir())


def test_a_rerun_removes_the_figures_it_does_not_draw(tmp_path, capsys):
    scen = scenario(tmp_path)
    out = tmp_path / "out"
    assert main(["plan", str(scen), "--out", str(out), "--planner", "all", "--query", "0"]) == 0
    assert {"prm.png", "voronoi.png", "visibility.png"} <= set(snapshot(out))
    assert main(["plan", str(scen), "--out", str(out), "--query", "1"]) == 0
    names = set(snapshot(out))
    assert "voronoi.png" not in names and "visibility.png" not in names and "voronoi_q0.plan" not in names
    assert {"prm.png", "prm_q1.plan", "result.json"} <= names and "prm_q0.plan" not in names
    assert "files of an earlier run that this one did not write" in capsys.readouterr().err
    assert main(["plan", str(scen), "--out", str(out), "--query", "1", "--no-figures"]) == 0
    assert "prm.png" not in set(snapshot(out))  # it would show an older run


def test_replaced_files_keep_their_permissions_and_links_are_followed(tmp_path, capsys):
    scen = scenario(tmp_path)
    out = tmp_path / "out"
    assert main(["plan", str(scen), "--out", str(out), "--no-figures"]) == 0
    os.chmod(out / "prm_q0.plan", 0o600)
    elsewhere = tmp_path / "kept" / "result.json"
    elsewhere.parent.mkdir()
    elsewhere.write_text("old")
    (out / "result.json").unlink()
    (out / "result.json").symlink_to(elsewhere)
    assert main(["plan", str(scen), "--out", str(out), "--no-figures", "--seed", "1"]) == 0
    assert (out / "prm_q0.plan").stat().st_mode & 0o777 == 0o600
    assert (out / "result.json").is_symlink() and '"seed": 1' in elsewhere.read_text()


def test_a_target_that_is_not_a_regular_file_fails_before_anything_moves(tmp_path, capsys):
    scen = scenario(tmp_path)
    out = tmp_path / "out"
    assert main(["plan", str(scen), "--out", str(out), "--no-figures"]) == 0
    before = snapshot(out)
    os.mkfifo(out / "prm.png")
    capsys.readouterr()
    assert main(["plan", str(scen), "--out", str(out), "--seed", "2"]) == 2
    assert "prm.png: exists and is a FIFO" in one_line(capsys)
    after = {p.name: p.read_bytes() for p in out.iterdir() if p.name != "prm.png"}
    assert after == before


def test_export_to_stdout(tmp_path, capsys):
    scen = scenario(tmp_path)
    assert main(["export", str(scen), "-o", "-", "--format", "waypoints"]) == 0
    captured = capsys.readouterr()
    assert main(["export", str(scen), "-o", str(tmp_path / "m.waypoints")]) == 0
    assert captured.out == (tmp_path / "m.waypoints").read_text()
    assert "wrote to stdout (waypoints: " in captured.err
    assert not (Path.cwd() / "-").exists() and not (tmp_path / "-").exists()
    assert main(["export", str(scen), "-o", "-"]) == 2
    assert one_line(capsys) == f"mavplan: error: -o -: writing to stdout needs --format ({', '.join(FORMATS)})"


def test_show_to_stdout(tmp_path, capsysbinary):
    assert main(["show", str(scenario(tmp_path)), "-o", "-"]) == 0
    assert capsysbinary.readouterr().out.startswith(b"\x89PNG\r\n\x1a\n")


@pytest.mark.parametrize("command", ["show", "export"])
def test_a_missing_directory_is_an_error_not_created(tmp_path, capsys, command):
    target = tmp_path / "no" / "such" / ("x.png" if command == "show" else "x.plan")
    assert main([command, str(scenario(tmp_path)), "-o", str(target)]) == 2
    assert one_line(capsys) == (f"mavplan: error: {target}: cannot write: the directory {target.parent} does not "
                                "exist (mavplan does not create it; make it first)")
    assert not (tmp_path / "no").exists()


def test_plan_creates_its_out_directory(tmp_path):
    out = tmp_path / "a" / "b"
    assert main(["plan", str(scenario(tmp_path)), "--out", str(out), "--no-figures"]) == 0
    assert (out / "result.json").is_file()
