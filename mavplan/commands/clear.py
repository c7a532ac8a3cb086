"""`mavplan clear`: delete a vehicle's mission, fence and rally points (MISSION_CLEAR_ALL)."""

from __future__ import annotations

import argparse

from mavplan.commands.mavlink_common import add_connection_arguments


def register(sub) -> None:
    p = sub.add_parser("clear", help="clear a vehicle's mission, fence and rally points",
                       description="Send MISSION_CLEAR_ALL for each chosen list to the vehicle at --connect. "
                                   "Exit codes as for mavplan upload.")
    add_connection_arguments(p, default_type="all")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from mavplan.commands.mavlink_common import open_vehicle, report, selected_types, timing_from_args
    from mavplan.mavlink.operations import clear

    types = selected_types(args.type, (0, 1, 2))
    timing = timing_from_args(args)
    link, _ = open_vehicle(args)
    try:
        results = clear(link, types, timing)
    finally:
        link.close()
    return report(results, args.json, "cleared")
