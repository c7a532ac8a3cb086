"""`mavplan show`: draw a scenario."""

from __future__ import annotations

import argparse

from mavplan.atomic import real_target
from mavplan.commands.common import add_scenario_argument, info, load_world, safe_name


def register(sub) -> None:
    p = sub.add_parser("show", help="draw the area, obstacles and queries to an image file",
                       description="Draw the area, the raw and inflated obstacles and the queries. The image "
                                   "format follows the file's suffix (.png, .svg, .pdf, .jpg, ...).")
    add_scenario_argument(p)
    p.add_argument("-o", "--output", default=None, metavar="FILE",
                   help="image file to write (default: <scenario name>.png in the current directory)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from mavplan.plotting import figure_format, scenario_figure

    if args.output is not None:  # a bad suffix or target fails before the scenario is loaded
        figure_format(args.output)
        real_target(args.output)
    scenario, world = load_world(args.scenario)
    output = args.output if args.output is not None else f"{safe_name(scenario.name)}.png"
    scenario_figure(scenario, world, output)
    info(f"wrote {output}")
    return 0
