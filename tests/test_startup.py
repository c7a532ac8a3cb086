"""The command line starts at once: the parser (every command's register()) loads no heavy module.

Timings are measured in benchmarks/bench_cli.py; here only what makes them possible: which
modules `mavplan --help`, `--version` and each `COMMAND --help` import, and that the light
copies of choices in mavplan.commands.flags agree with the modules that define them.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from mavplan.cli import COMMANDS

HEAVY = ("numpy", "scipy", "shapely", "matplotlib", "pyproj", "yaml", "pymavlink", "mavsdk")


def modules_loaded(argv: list[str] | None, extra: str = "") -> tuple[list[str], int]:
    """Heavy modules in sys.modules after the CLI ran with argv (in a fresh interpreter)."""
    code = (
        "import json, sys\n"
        "from mavplan.cli import build_parser, main\n"
        f"argv = {argv!r}\n"
        "code = 0\n"
        "if argv is None:\n"
        "    build_parser()\n"
        "else:\n"
        "    try:\n"
        "        code = main(argv) or 0\n"
        "    except SystemExit as exc:\n"
        "        code = exc.code or 0\n"
        f"{extra}"
        f"print(json.dumps([[m for m in {HEAVY!r} if m in sys.modules], code]))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    heavy, code = json.loads(proc.stdout.strip().splitlines()[-1])
    return heavy, code


@pytest.mark.parametrize("argv", [None, ["--help"], ["--version"], *[[name, "--help"] for name in COMMANDS]],
                         ids=lambda a: " ".join(a) if a else "build_parser")
def test_parser_and_help_import_nothing_heavy(argv):
    heavy, code = modules_loaded(argv)
    assert code == 0
    assert heavy == [], f"`mavplan {' '.join(argv or [])}` imported {heavy}: move those imports into run()"


def test_check_needs_no_scipy_matplotlib_or_pymavlink():
    heavy, code = modules_loaded(["check"])
    assert code == 0
    assert {"numpy", "shapely"} <= set(heavy)  # it did load a world
    assert not {"scipy", "matplotlib", "pymavlink"} & set(heavy)


def test_light_copies_of_choices_agree():
    import mavplan.bench
    import mavplan.formats.files
    import mavplan.mission.fence_fit
    import mavplan.commands.flags as flags
    import mavplan.formats.base
    import mavplan.mission.model
    import mavplan.mission.options
    from mavplan.commands import bench, plan
    from mavplan.planning.smoothing.smooth import SmoothOptions

    assert flags.FORMATS == mavplan.formats.base.FORMATS
    assert flags.SUFFIXES == mavplan.formats.base.SUFFIXES
    assert flags.ENDS == mavplan.mission.model.ENDS
    assert flags.ALT_FRAME_NAMES == tuple(mavplan.mission.model.ALT_FRAMES)
    assert flags.FENCE_MODES == mavplan.mission.model.FENCE_MODES
    assert flags.DEFAULT_FENCE_MARGIN_M == mavplan.mission.fence_fit.DEFAULT_MARGIN_M
    assert flags.AUTO_FENCE_MARGIN == mavplan.mission.fence_fit.AUTO_MARGIN == mavplan.mission.options.MissionOptions().fence_margin
    assert mavplan.formats.base.DEFAULT_FORMATS == flags.DEFAULT_FORMATS
    assert set(flags.DEFAULT_FORMATS) <= set(flags.FORMATS)
    assert bench.EXECUTORS == mavplan.bench.EXECUTORS
    from mavplan.commands import mavlink_common
    from mavplan.mavlink import operations

    assert mavlink_common.METHODS == operations.METHODS
    assert plan.DEFAULT_MIN_LEG == SmoothOptions.min_leg


@pytest.mark.parametrize("argv, registered", [
    (["plan", "--help"], ["plan"]),
    (["-q", "check", "--help"], ["check"]),
    (["--help"], list(COMMANDS)),
    (["--quiet", "--help", "plan"], list(COMMANDS)),
    (["--qu", "plan", "--help"], list(COMMANDS)),  # an abbreviation: the whole parser reads it
    (["plann"], list(COMMANDS)),  # an unknown command: the usage error lists them all
])
def test_a_run_of_one_command_registers_only_it(argv, registered):
    from mavplan.cli import build_parser, command_run

    parser = build_parser(only=command_run(argv))
    commands = next(a for a in parser._actions if a.dest == "command")
    assert list(commands.choices) == registered


def test_a_command_parsed_alone_reads_its_arguments_as_the_whole_parser_does():
    from mavplan.cli import build_parser

    argv = ["-q", "plan", "missions/paper.yaml", "--planner", "voronoi", "--seed", "3", "--turn-radius", "12"]
    alone, whole = build_parser(only="plan").parse_args(argv), build_parser().parse_args(argv)
    assert {k: v for k, v in vars(alone).items() if k != "func"} == {k: v for k, v in vars(whole).items() if k != "func"}


def test_upload_checks_a_plan_without_shapely_scipy_matplotlib_or_yaml(tmp_path):
    doc = {"fileType": "Plan", "version": 1, "geoFence": {"version": 2, "polygons": [], "circles": []},
           "rallyPoints": {"version": 2, "points": []},
           "mission": {"version": 2, "firmwareType": 3, "plannedHomePosition": [-35.36, 149.16, 584], "items": [
               {"type": "SimpleItem", "command": 16, "frame": 77, "autoContinue": True,
                "params": [0, 0, 0, None, -35.36, 149.16, 20]}]}}
    path = tmp_path / "m.plan"
    path.write_text(json.dumps(doc))
    heavy, code = modules_loaded(["upload", str(path), "--connect", "udpout:127.0.0.1:9"])
    assert code == 2  # frame 77: refused before any connection
    assert not {"scipy", "shapely", "matplotlib", "yaml"} & set(heavy), heavy


PLANNING = ("numpy", "scipy", "shapely", "pyproj")


@pytest.fixture(scope="module")
def mission_files(tmp_path_factory):
    """The paper mission as a .plan and a .waypoints file (written by this process, which may
    load anything)."""
    from mavplan.formats.render import render

    from mavlink_helpers import paper_mission

    folder = tmp_path_factory.mktemp("startup")
    mission = paper_mission("ardupilot")
    files = {}
    for fmt in ("plan", "waypoints"):
        files[fmt] = folder / f"paper.{fmt}"
        files[fmt].write_text(render(fmt, mission))
    return files


def test_the_simulated_vehicle_starts_without_the_planning_libraries():
    from mavlink_helpers import free_udp_port

    heavy, code = modules_loaded(["sim", "--listen", f"udpin:127.0.0.1:{free_udp_port()}", "--duration", "0.2",
                                  "--drop", "0.1"])
    assert code == 0
    assert not set(PLANNING) & set(heavy), heavy


@pytest.mark.parametrize("argv", [
    ["upload", "{plan}"], ["upload", "{waypoints}", "--no-verify"], ["upload", "{plan}", "--method", "mission"],
    ["download", "-o", "{out}/held.plan"], ["download", "-o", "{out}/held.waypoints"], ["verify", "{plan}"],
    ["clear"],
], ids=lambda a: " ".join(a))
def test_transfers_from_mission_files_load_no_planning_library(argv, mission_files, tmp_path):
    """upload/download/clear with a .plan or .waypoints: a whole transfer (with a simulated vehicle)
    and not one of numpy, scipy, shapely or pyproj imported on the way."""
    from mavlink_helpers import SimProcess

    sim = SimProcess()
    try:
        args = [a.format(plan=mission_files["plan"], waypoints=mission_files["waypoints"], out=tmp_path) for a in argv]
        heavy, code = modules_loaded([*args, "--connect", sim.url])
    finally:
        sim.stop()
    assert code == (6 if argv[0] == "verify" else 0)  # the fresh vehicle holds nothing: verify reads it all and differs
    assert not set(PLANNING) & set(heavy), f"`mavplan {' '.join(argv)}` imported {heavy}"
