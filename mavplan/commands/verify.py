"""`mavplan verify`: does the vehicle hold a mission file's lists? Read them back and compare."""

from __future__ import annotations

import argparse

from mavplan.commands.mavlink_common import add_connection_arguments, add_method_argument


def register(sub) -> None:
    p = sub.add_parser(
        "verify", help="compare what a vehicle holds with a mission file, item by item",
        description="Read the lists of the vehicle at --connect (by FTP where it serves its mission files, else "
                    "by the mission protocol) and compare them with FILE (a .plan, a .waypoints file or a "
                    "result.json) or a SCENARIO (planned first), item by item, as the autopilot stores them. "
                    "Nothing is sent to the vehicle's lists. Exit codes: 0 the same; 2 bad input; 4 no vehicle, "
                    "or it stopped answering; 6 it holds something else.")
    from mavplan.commands.mission_source import add_source_arguments

    add_source_arguments(p)
    add_connection_arguments(p)
    add_method_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from mavplan.commands.mavlink_common import TransferProgress, open_vehicle, report, timing_from_args
    from mavplan.commands.mission_source import chosen_types, source_from_args
    from mavplan.mavlink.operations import verify

    source = source_from_args(args)
    types = chosen_types(args, source)
    timing = timing_from_args(args)
    link, vehicle = open_vehicle(args)
    progress = TransferProgress()
    try:
        results = verify(link, source.for_vehicle(vehicle.flavour), types, timing, progress, method=args.method)
    finally:
        progress.end()
        link.close()
    return report(results, args.json, "verified")
