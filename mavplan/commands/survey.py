"""`mavplan survey`: plan the scenario's surveys (lanes round the obstacles, camera triggers) and
write result.json, a figure and the mission files of each."""

from __future__ import annotations

import argparse

from mavplan.commands.flags import DEFAULT_SURVEY_FORMATS, add_mission_arguments, add_scenario_argument, parse_formats, \
    whole_number


def register(sub) -> None:
    p = sub.add_parser("survey", help="plan survey missions: lanes over a polygon round the obstacles in it",
                       description="Cover each survey polygon of the scenario with lanes: its free part (the "
                                   "obstacles that block at the survey's altitude, grown by the wingspan, left "
                                   "out) cut into boustrophedon cells, lanes at the survey's spacing in each, the "
                                   "cells joined by planned transits, the camera on along the lanes only. Writes "
                                   "result.json, a figure and mission files per survey into --out.")
    add_scenario_argument(p)
    p.add_argument("--survey", default="all", help="survey index, or 'all' (default)")
    p.add_argument("--planner", default="visibility",
                   help="planner for the transits (prm, voronoi, visibility: see `mavplan planners`; "
                        "default: visibility, the shortest)")
    p.add_argument("--seed", type=whole_number, default=0, help="random seed of the planner (default: 0)")
    p.add_argument("--param", action="append", default=[], metavar="PLANNER.KEY=VALUE",
                   help="override a planner parameter (repeatable)")
    p.add_argument("--out", default=None,
                   help="output directory (default: out/<scenario name>/survey/)")
    p.add_argument("--json", action="store_true", help="also print result.json to stdout (and nothing else there)")
    p.add_argument("--no-figures", action="store_true", help="do not draw figures")
    add_mission_arguments(p, with_formats=False)
    p.add_argument("--formats", type=parse_formats, default=DEFAULT_SURVEY_FORMATS, metavar="LIST",
                   help=f"mission files to write per survey, comma separated (default: {','.join(DEFAULT_SURVEY_FORMATS)}; "
                        "fence and rally files only where there is a fence or are rally points)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from mavplan.commands.survey_run import plan_surveys
    from mavplan.figures.process import Figures

    # the figure process starts first: it imports matplotlib while the surveys are planned
    with Figures(enabled=not args.no_figures) as figures:
        return plan_surveys(args, figures)
