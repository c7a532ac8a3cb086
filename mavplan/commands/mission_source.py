"""FILE|SCENARIO for the commands that send a mission: the arguments, and the source they name
(mavplan.formats.source)."""

from __future__ import annotations

import argparse

from mavplan.commands.flags import add_mission_arguments, whole_number


def add_source_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("source", metavar="FILE|SCENARIO", nargs="?", default=None,
                   help="a .plan, a .waypoints file, a mavplan result.json, or a scenario to plan now "
                        "(default: the built-in paper scenario)")
    g = p.add_argument_group("planning (result.json and scenario inputs)")
    g.add_argument("--planner", default=None, metavar="NAME",
                   help="planner to run on a scenario (default prm), or whose path to take from a result.json "
                        "(default: the first found)")
    g.add_argument("--query", type=int, default=None, metavar="N", help="query index (default: the first)")
    g.add_argument("--seed", type=whole_number, default=0, metavar="S", help="random seed when planning (default 0)")
    add_mission_arguments(p, with_formats=False)


def source_from_args(args: argparse.Namespace):
    """mavplan.formats.source.load_source with the command line's choices; warnings on stderr."""
    from mavplan.commands.common import warn
    from mavplan.commands.flags import mission_options_from_args
    from mavplan.formats.source import load_source

    return load_source(args.source, args.planner, args.query, args.seed, mission_options_from_args(args),
                       with_fence=getattr(args, "type", None) not in ("mission", "rally"), warn=warn)


def chosen_types(args: argparse.Namespace, source) -> tuple[int, ...]:
    """The lists --type picks from what the input holds (a .waypoints file holds only the mission)."""
    from mavplan.commands.mavlink_common import selected_types
    from mavplan.errors import MavplanError
    from mavplan.mavlink.results import TYPE_NAMES

    types = selected_types(args.type, source.types)
    if any(t not in source.types for t in types):
        missing = ", ".join(TYPE_NAMES[t] for t in types if t not in source.types)
        raise MavplanError(f"{source.label}: a {source.kind} file holds only the mission, not the {missing} "
                           "(--type mission, or use a .plan)")
    return types
