"""The command line as a user runs it: real processes, `python -m mavplan ...`."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import mavplan
from mavplan.cli import COMMANDS
from mavplan.scenario.files import load_scenario
from mavplan.scenario.model import CircleObstacle, PolygonObstacle

REPO = Path(__file__).resolve().parent.parent
MISSIONS = sorted(p for p in (REPO / "missions").iterdir() if p.suffix in (".yaml", ".yml", ".json"))
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
CONSOLE_SCRIPT = Path(sys.executable).with_name("mavplan")  # present when run from a virtualenv


ENV = {k: v for k, v in os.environ.items() if k != "MAVPLAN_DEBUG"}


def mavplan_run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mavplan", *args], capture_output=True, text=True,
                          cwd=cwd, env=ENV, timeout=120)


# Commands that need no files of their own all start at once (each process spends most of its
# time importing), and each test then reads its result.
BATCH = {
    "check-default": ("check",),
    **{f"check-{p.name}": ("check", str(p)) for p in MISSIONS},
    "version": ("--version",),
    "help": ("--help",),
    "none": (),
    **{f"help-{name}": (name, "--help") for name in COMMANDS},
}


@pytest.fixture(scope="module")
def batch(tmp_path_factory) -> dict[str, subprocess.CompletedProcess]:
    cwd = tmp_path_factory.mktemp("cwd")  # an unrelated directory: the built-in scenario must still load
    commands = {key: [sys.executable, "-m", "mavplan", *args] for key, args in BATCH.items()}
    if CONSOLE_SCRIPT.exists():  # its absence fails test_console_script, not every test here
        commands["console-script"] = [str(CONSOLE_SCRIPT), "--version"]
    procs = {key: subprocess.Popen(cmd, cwd=cwd, env=ENV, text=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
             for key, cmd in commands.items()}
    out = {}
    for key, proc in procs.items():
        stdout, stderr = proc.communicate(timeout=120)
        out[key] = subprocess.CompletedProcess(proc.args, proc.returncode, stdout, stderr)
    return out


def test_check_default_scenario_from_any_directory(batch):
    proc = batch["check-default"]
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    assert "scenario paper (<builtin>/paper.yaml)" in proc.stdout
    assert "obstacles 3 (1 circle, 2 polygons)" in proc.stdout
    assert re.search(r"free space \d+\.\d %", proc.stdout)
    assert len(re.findall(r"^query \d", proc.stdout, flags=re.M)) == 5


def test_missions_directory_has_the_examples():
    names = {p.name for p in MISSIONS}
    assert {"paper.yaml", "city.yaml", "maze.yaml"} <= names


@pytest.mark.parametrize("path", MISSIONS, ids=[p.name for p in MISSIONS])
def test_check_every_mission(batch, path):
    proc = batch[f"check-{path.name}"]
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    n = len(load_scenario(path).queries)
    lines = re.findall(r"^query \d+ .*straight line [\d.]+ m (clear|blocked), goal (reachable|unreachable: .+)$",
                       proc.stdout, flags=re.M)
    assert len(lines) == n


def test_example_scenarios_are_what_they_claim():
    city = load_scenario(REPO / "missions" / "city.yaml")
    from_geojson = [o for o in city.obstacles if "city_buildings.geojson" in o.source]
    assert 5 <= sum(isinstance(o, PolygonObstacle) for o in from_geojson) <= 10
    assert any(isinstance(o, CircleObstacle) for o in from_geojson)  # the no-fly zone
    assert 3 <= len(city.queries) <= 5 and city.rally
    maze = load_scenario(REPO / "missions" / "maze.yaml")
    assert 30 <= len(maze.obstacles) <= 60
    assert 4 <= len(maze.queries) <= 6


@pytest.mark.parametrize("scenario", [None, "city.yaml"])
def test_show_writes_a_png(tmp_path, scenario):
    out = tmp_path / "figs" / "x.png"
    out.parent.mkdir()  # show never creates directories
    args = ["show"] + ([str(REPO / "missions" / scenario)] if scenario else []) + ["-o", str(out)]
    proc = mavplan_run(*args, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    data = out.read_bytes()
    assert data[:8] == PNG_SIGNATURE
    assert len(data) > 10_000
    assert str(out) in proc.stderr
    assert not [p for p in out.parent.iterdir() if p.name != "x.png"]  # no temporary files left


def test_show_bad_scenario_writes_nothing(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("origin: {lat: 1, lon: 2}\n")
    proc = mavplan_run("show", str(bad), "-o", str(tmp_path / "x.png"))
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "bad.yaml: area: missing required key" in proc.stderr
    assert not (tmp_path / "x.png").exists()


def test_version_matches_package_and_pyproject(batch):
    proc = batch["version"]
    assert proc.returncode == 0
    assert proc.stdout.strip() == f"mavplan {mavplan.__version__}"
    with open(REPO / "pyproject.toml", "rb") as fh:
        assert tomllib.load(fh)["project"]["version"] == mavplan.__version__


def test_help_lists_every_command(batch):
    proc = batch["help"]
    assert proc.returncode == 0
    assert proc.stdout.startswith("usage: mavplan")
    for name in COMMANDS:
        assert re.search(rf"^\s+{name}\s", proc.stdout, flags=re.M), name


def test_foundation_commands_are_registered():
    assert {"check", "show"} <= set(COMMANDS)


@pytest.mark.parametrize("name", COMMANDS)
def test_each_subcommand_has_help(batch, name):
    proc = batch[f"help-{name}"]
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith(f"usage: mavplan {name}")
    assert proc.stderr == ""


def test_no_command_is_a_usage_error(batch):
    proc = batch["none"]
    assert proc.returncode == 2
    assert proc.stderr == "mavplan: error: the following arguments are required: COMMAND (see mavplan --help)\n"


def test_console_script(batch):
    """The install puts a `mavplan` script beside the interpreter that runs the tests."""
    assert CONSOLE_SCRIPT.exists(), f"no mavplan console script beside {sys.executable}"
    proc = batch["console-script"]
    assert proc.returncode == 0 and proc.stdout.strip() == f"mavplan {mavplan.__version__}"


def test_every_subpackage_is_packaged():
    """A plain (non-editable) `pip install .`, as in docker/Dockerfile, ships only the packages
    pyproject.toml lists: every directory of the package with an __init__.py must be there."""
    with open(REPO / "pyproject.toml", "rb") as fh:
        listed = set(tomllib.load(fh)["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(REPO).parts) for p in (REPO / "mavplan").rglob("__init__.py")}
    missing = sorted(found - listed)
    assert not missing, f"add {missing} to [tool.setuptools] packages in pyproject.toml"
    assert "mavplan.missions" in listed  # the built-in scenarios, mapped from missions/
