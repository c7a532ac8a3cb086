"""Inputs that must not hurt: devices, FIFOs, oversized and explosive files are refused in
one line with exit code 2, before they are read (or while, once past the limit)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from mavplan import errors
from mavplan.scenario import fields as scenario_fields, parser as scenario_parser
from mavplan.cli import main
from mavplan.errors import READ_LIMITS, InputFileError, ScenarioError, read_bytes_limited
from mavplan.formats.base import FormatError
from mavplan.formats.qgc_plan import read_plan
from mavplan.formats.waypoints import read_waypoints
from mavplan.scenario.files import load_scenario

ORIGIN = {"lat": -35.363262, "lon": 149.165237, "alt": 584.0}


def scenario_doc(**extra) -> dict:
    doc = {"name": "s", "origin": ORIGIN, "area": [[0, 0], [100, 0], [100, 100], [0, 100]],
           "vehicle": {"wingspan": 2.0}, "queries": [{"start": [10, 50], "goal": [90, 50]}]}
    doc.update(extra)
    return doc


def one_line(capsys) -> str:
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mavplan: error: "), err
    assert "Traceback" not in err and "internal error" not in err
    return lines[0]


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom", "/dev/null"])
def test_devices_are_refused_from_their_stat(capsys, device):
    if not os.path.exists(device):
        pytest.skip(f"{device} missing")
    assert main(["check", device]) == 2
    assert one_line(capsys) == (f"mavplan: error: {device}: is a character device, not a regular file; "
                                "mavplan reads only regular files")


def test_a_fifo_is_refused_without_being_opened(tmp_path):
    """Opening a FIFO that no one writes to would block forever: run it in a subprocess."""
    fifo = tmp_path / "s.yaml"
    os.mkfifo(fifo)
    proc = subprocess.run([sys.executable, "-m", "mavplan", "check", str(fifo)], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2
    assert proc.stderr == f"mavplan: error: {fifo}: is a FIFO (named pipe), not a regular file; " \
                          "mavplan reads only regular files\n"


def test_an_oversized_file_is_refused_before_it_is_read(tmp_path, capsys, monkeypatch):
    big = tmp_path / "big.yaml"
    with open(big, "wb") as f:  # sparse: costs no disk
        f.truncate(READ_LIMITS["scenario"] + 1)
    reads = []
    monkeypatch.setattr(errors.os, "read", lambda *a: reads.append(a) or b"")
    assert main(["check", str(big)]) == 2
    assert one_line(capsys) == (f"mavplan: error: {big}: is 8,388,609 bytes, more than the 8 MB (8,388,608 bytes) "
                                "a scenario file may have")
    assert reads == []


def test_a_file_that_grows_past_the_limit_while_read_is_refused(tmp_path, monkeypatch):
    path = tmp_path / "s.yaml"
    path.write_text("name: x\n")
    monkeypatch.setitem(READ_LIMITS, "scenario", 100)
    real_read = os.read
    monkeypatch.setattr(errors.os, "read", lambda fd, n: real_read(fd, n) or b"y" * n)  # endless
    with pytest.raises(ScenarioError, match="grew while being read past the 100 bytes a scenario file may have"):
        read_bytes_limited(path, str(path), ScenarioError, "scenario")


def test_a_geojson_device_names_the_scenario_field(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(scenario_doc(obstacles=[{"geojson": "/dev/zero"}])))
    with pytest.raises(ScenarioError) as exc:
        load_scenario(path)
    assert exc.value.file == str(path) and exc.value.field == "obstacles[0].geojson"
    assert exc.value.problem == "/dev/zero: is a character device, not a regular file; mavplan reads only regular files"


@pytest.mark.parametrize("reader, kind, suffix", [(read_plan, "plan", ".plan"),
                                                  (read_waypoints, "waypoints", ".waypoints")])
def test_mission_file_readers_have_limits(tmp_path, monkeypatch, reader, kind, suffix):
    fifo = tmp_path / f"m{suffix}"
    os.mkfifo(fifo)
    with pytest.raises(FormatError, match="is a FIFO"):
        reader(fifo)
    path = tmp_path / f"big{suffix}"
    path.write_text("x" * 2000)
    monkeypatch.setitem(READ_LIMITS, kind, 1000)
    with pytest.raises(FormatError, match=rf"is 1.95 kB, more than the 1000 bytes a \{suffix} file may have"):
        reader(path)


def test_export_reads_a_result_file_with_its_limit(tmp_path, capsys, monkeypatch):
    result = tmp_path / "result.json"
    result.write_text(json.dumps({"results": [], "scenario_file": "x.yaml", "pad": "x" * 5000}))
    monkeypatch.setitem(READ_LIMITS, "result", 4096)
    assert main(["export", str(result), "-o", str(tmp_path / "m.plan")]) == 2
    assert "more than the 4 kB a result file may have" in one_line(capsys)
    assert not (tmp_path / "m.plan").exists()


def test_aliases_cannot_multiply_a_scenario(tmp_path, monkeypatch):
    """A YAML alias costs a few bytes however much it stands for: the scenario's points are
    counted as they are read, and the count is bounded."""
    monkeypatch.setattr(scenario_fields, "MAX_POINTS", 500)
    square = "[[40, 40], [41, 40], [41, 41], [40, 41]]"
    text = (yaml.safe_dump(scenario_doc())
            + f"obstacles:\n  - &o {{polygon: {square}}}\n" + "  - *o\n" * 200)
    path = tmp_path / "s.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match="more than 500 points in the scenario") as exc:
        load_scenario(path)
    assert exc.value.field.startswith("obstacles[")


def test_a_nested_alias_bomb_is_quoted_briefly(tmp_path, capsys):
    """Nine levels of ten aliases stand for 10**9 strings; the message that quotes the value
    must not spell it out (a plain repr would never finish)."""
    value = "&a0 [x, x, x, x, x, x, x, x, x, x]"
    for i in range(1, 10):
        value = f"&a{i} [{value}, " + ", ".join([f"*a{i - 1}"] * 9) + "]"
    base = yaml.safe_dump(scenario_doc()).replace("name: s\n", "")
    path = tmp_path / "s.yaml"
    path.write_text(f"name: {value}\n{base}")
    assert main(["check", str(path)]) == 2
    line = one_line(capsys)
    assert "name: expected a non-empty string, got [[[" in line and len(line) < 200


@pytest.mark.parametrize("suffix, text", [(".json", "[" * 100_000), (".yaml", "[" * 100_000)])
def test_deep_nesting_is_one_line(tmp_path, capsys, suffix, text):
    path = tmp_path / f"s{suffix}"
    path.write_text(text)
    assert main(["check", str(path)]) == 2
    line = one_line(capsys)
    assert str(path) in line and ("nested too deeply" in line or "malformed" in line)


def test_counts_are_bounded(tmp_path, monkeypatch):
    monkeypatch.setattr(scenario_parser, "MAX_QUERIES", 3)
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(scenario_doc(queries=[{"start": [10, 50], "goal": [90, 50]}] * 4)))
    with pytest.raises(ScenarioError, match="4 queries, more than the 3 a scenario may have"):
        load_scenario(path)
    monkeypatch.setattr(scenario_parser, "MAX_OBSTACLES", 1)
    path.write_text(yaml.safe_dump(scenario_doc(obstacles=[{"circle": {"center": [50, 20], "radius": 1}}] * 2)))
    with pytest.raises(ScenarioError, match="2 obstacles, more than the 1 a scenario may have"):
        load_scenario(path)


def test_limits_are_documented():
    docs = (Path(__file__).parents[1] / "docs" / "scenario.md").read_text()
    for kind, limit in READ_LIMITS.items():
        assert f"{errors.KIND_NAMES[kind]}s: {limit >> 20} MB" in docs, kind


def test_input_file_error_is_exit_2():
    assert InputFileError.exit_code == 2
