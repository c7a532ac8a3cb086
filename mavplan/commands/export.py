"""`mavplan export`: one mission file from a scenario (planned here) or from a result.json."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mavplan.atomic import real_target, write_text
from mavplan.commands.common import info, warn
from mavplan.commands.flags import FORMATS, SUFFIXES, add_mission_arguments, whole_number
from mavplan.errors import MavplanError

STDOUT = "-"


def register(sub) -> None:
    p = sub.add_parser(
        "export", help="write one mission file (.plan, .waypoints, .geojson or .kml)",
        description="Turn a planned path into one mission file. SOURCE is either a scenario file, planned "
                    "here with --planner (default prm), or a result.json written by `mavplan plan`, whose "
                    "smoothed path for --query (and --planner) is used as it is.")
    p.add_argument("source", metavar="SCENARIO|RESULT", nargs="?", default=None,
                   help="scenario file (YAML/JSON) or result.json; default: the built-in paper scenario")
    p.add_argument("--format", choices=FORMATS, default=None,
                   help="file format (default: from the output file's suffix)")
    p.add_argument("-o", "--output", required=True, metavar="FILE",
                   help="file to write; '-' writes to stdout (then --format is needed)")
    p.add_argument("--planner", default=None, metavar="NAME",
                   help="planner to run on a scenario (default prm), or whose result to take from a result.json")
    p.add_argument("--query", type=int, default=0, metavar="N", help="query index (default 0)")
    p.add_argument("--seed", type=whole_number, default=0, metavar="S",
                   help="random seed when planning, a whole number >= 0 (default 0)")
    add_mission_arguments(p, with_formats=False)
    p.set_defaults(func=run)


def output_format(output: str, given: str | None) -> str:
    """--format, or the one the file name's suffix implies; a suffix of another format is an error."""
    from mavplan.formats.base import format_for_path

    if output == STDOUT:
        if given is None:
            raise MavplanError(f"-o {STDOUT}: writing to stdout needs --format ({', '.join(FORMATS)})")
        return given
    implied = format_for_path(output)
    if given is None:
        if implied is None:
            raise MavplanError(f"{output}: cannot tell the format from the file name; "
                               f"use --format ({', '.join(FORMATS)})")
        return implied
    if implied is not None and implied != given:
        raise MavplanError(f"-o {output}: the suffix {SUFFIXES[implied]} is for {implied} files, but --format is "
                           f"{given}; name the file *{SUFFIXES[given]} or drop --format")
    return given


def run(args: argparse.Namespace) -> int:
    from mavplan.commands.flags import mission_options_from_args
    from mavplan.formats.render import render
    from mavplan.mission.limits import build_checked_mission
    from mavplan.planning.results import load_path

    fmt = output_format(args.output, args.format)
    to_stdout = args.output == STDOUT
    if not to_stdout:
        target = real_target(args.output)  # a FIFO, directory, device or missing directory fails before planning
        if args.source and Path(args.source).exists() and target.resolve() == Path(args.source).resolve():
            raise MavplanError(f"-o {args.output}: is the input file itself; write the mission somewhere else")
    options = mission_options_from_args(args)
    scenario, world, smoothed = load_path(args.source, args.planner, args.query, args.seed, warn)
    mission = build_checked_mission(scenario, world, smoothed, options, f"{scenario.file}: mission", query=args.query)
    text = render(fmt, mission, scenario, smoothed)
    if to_stdout:
        sys.stdout.write(text)
    else:
        write_text(args.output, text)
    if mission.fence_report is not None and (mission.fence_report.simplified or mission.fence_report.left_out):
        info(mission.fence_report.summary(scenario))
    where = "to stdout" if to_stdout else args.output
    if fmt == "waypoints":  # the format has no fence or rally section
        info(f"wrote {where} ({fmt}: {len(mission.mission)} mission items)")
    else:
        info(f"wrote {where} ({fmt}: {len(mission.mission)} mission, {len(mission.fence)} fence, "
             f"{len(mission.rally)} rally items)")
    return 0


