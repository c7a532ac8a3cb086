"""`mavplan upload`: send a mission, its fence and rally points to a vehicle, and verify them."""

from __future__ import annotations

import argparse

from mavplan.commands.mavlink_common import add_connection_arguments, add_method_argument


def register(sub) -> None:
    p = sub.add_parser(
        "upload", help="upload a mission, fence and rally points to a vehicle over MAVLink, and verify them",
        description="Upload FILE (a .plan, a .waypoints file or a result.json) or a SCENARIO (planned first) to "
                    "the vehicle at --connect, then download it again and compare item by item. Exit codes: 0 "
                    "done and verified; 2 bad input; 4 no vehicle, or it stopped answering; 5 the vehicle "
                    "refused; 6 the vehicle holds something other than what was sent.")
    from mavplan.commands.mission_source import add_source_arguments

    add_source_arguments(p)
    add_connection_arguments(p)
    g = p.add_argument_group("upload")
    add_method_argument(g)
    g.add_argument("--verify", action=argparse.BooleanOptionalAction, default=True,
                   help="download what was uploaded and compare it item by item (default: yes; a mission written by "
                        "FTP is always read back: ArduPilot acknowledges a file it drops)")
    g.add_argument("--on-fail", choices=("keep", "clear"), default="keep", dest="on_fail",
                   help="after a failed upload: keep what the vehicle holds, or clear that list (an ArduPilot "
                        "vehicle holds a mix of old and new items after a failed mission upload) (default: keep)")
    g.add_argument("--set-params", action="store_true", dest="set_params",
                   help="set the vehicle parameters the upload needs (ArduPilot's FENCE_MARGIN, when it is larger "
                        "than the margin the fence keeps from the route) instead of only warning")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from mavplan.commands.mavlink_common import TransferProgress, info, open_vehicle, report, timing_from_args
    from mavplan.commands.mission_source import chosen_types, source_from_args
    from mavplan.mavlink.operations import upload
    from mavplan.mavlink.refusals import check_for_vehicle
    from mavplan.mavlink.results import TYPE_NAMES
    from mavplan.dialect import MAV

    source = source_from_args(args)  # input errors (exit 2) before any connection
    types = chosen_types(args, source)
    timing = timing_from_args(args)
    link, vehicle = open_vehicle(args)
    progress = TransferProgress()
    try:
        mission = source.for_vehicle(vehicle.flavour)
        check_for_vehicle(mission, vehicle.flavour, types)  # what it would refuse (exit 2), before MISSION_COUNT
        counts = ", ".join(f"{len(mission.items(t))} {TYPE_NAMES[t]}" for t in types)
        info(f"uploading {counts} items from {source.label}")
        results = upload(link, mission, types, verify=args.verify, timing=timing, on_fail=args.on_fail,
                         progress=progress, check=False, method=args.method)
        note = None
        if MAV.MAV_MISSION_TYPE_FENCE in types and mission.fence and all(r.ok for r in results):
            from mavplan.mavlink.fence_margin import hold_fence_margin

            note = hold_fence_margin(link, mission.fence_margin, set_it=args.set_params)
    finally:
        progress.end()
        link.close()
    code = report(results, args.json, "uploaded")
    if note:
        info(f"fence: {note}")
    return code
