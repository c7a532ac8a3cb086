"""`mavplan show`: draw a scenario."""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from mavplan.atomic import real_target
from mavplan.commands.common import info, load_world, safe_name
from mavplan.commands.flags import add_scenario_argument
STDOUT = "-"


def register(sub) -> None:
    p = sub.add_parser("show", help="draw the area, obstacles and queries to an image file",
                       description="Draw the area, the raw and inflated obstacles and the queries. The image "
                                   "format follows the file's suffix (.png, .svg, .pdf, .jpg, ...); .html writes one "
                                   "self-contained page with the layers to switch on and off, zoom and pan, and "
                                   "the pointer's latitude and longitude.")
    add_scenario_argument(p)
    p.add_argument("-o", "--output", default=None, metavar="FILE",
                   help="image file to write (default: <scenario name>.png in the current directory); "
                        "'-' writes a PNG to stdout")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from mavplan.figures.map import figure_format, scenario_figure  # matplotlib: only when drawing

    if args.output == STDOUT:
        scenario, world = load_world(args.scenario)
        with tempfile.TemporaryDirectory(prefix="mavplan-show-") as tmp:
            figure = Path(tmp) / "figure.png"
            scenario_figure(scenario, world, figure)
            sys.stdout.buffer.write(figure.read_bytes())
        info("wrote a PNG to stdout")
        return 0
    if args.output is not None and Path(args.output).suffix.lower() in (".html", ".htm"):
        from mavplan.atomic import write_text
        from mavplan.figures.html import scenario_page

        real_target(args.output)
        scenario, world = load_world(args.scenario)
        write_text(args.output, scenario_page(scenario, world))
        info(f"wrote {args.output}")
        return 0
    if args.output is not None:  # a bad suffix or target fails before the scenario is loaded
        figure_format(args.output)
        real_target(args.output)
    scenario, world = load_world(args.scenario)
    output = args.output if args.output is not None else f"{safe_name(scenario.name)}.png"
    scenario_figure(scenario, world, output)
    info(f"wrote {output}")
    return 0
