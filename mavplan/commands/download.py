"""`mavplan download`: read a vehicle's mission, fence and rally points into a .plan or .waypoints file."""

from __future__ import annotations

import argparse

from mavplan.commands.mavlink_common import add_connection_arguments, add_method_argument


def register(sub) -> None:
    p = sub.add_parser("download", help="download a vehicle's mission, fence and rally points to a file",
                       description="Read the lists of the vehicle at --connect and write them to -o FILE: a .plan "
                                   "(mission, geoFence and rallyPoints) or a .waypoints file (mission only), by "
                                   "its suffix. Exit codes as for mavplan upload.")
    add_connection_arguments(p)
    add_method_argument(p)
    p.add_argument("-o", "--output", required=True, metavar="FILE", help="the .plan or .waypoints file to write")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from mavplan.atomic import real_target, write_text
    from mavplan.commands.mavlink_common import TransferProgress, info, open_vehicle, report, selected_types, \
        timing_from_args
    from mavplan.errors import MavplanError
    from mavplan.formats.render import render
    from mavplan.mavlink.operations import download
    from mavplan.mavlink.results import TYPE_NAMES

    suffix = Path(args.output).suffix.lower()
    if suffix not in (".plan", ".waypoints"):
        raise MavplanError(f"-o {args.output}: the file name must end in .plan or .waypoints (it says which "
                           "format to write)")
    fmt = suffix[1:]
    available = (0, 1, 2) if fmt == "plan" else (0,)
    types = selected_types(args.type, available)
    if any(t not in available for t in types):
        raise MavplanError(f"-o {args.output}: a .waypoints file holds only the mission; use a .plan for the "
                           f"{', '.join(TYPE_NAMES[t] for t in types if t != 0)}")
    real_target(args.output)  # a directory or a FIFO as -o fails before the transfer
    timing = timing_from_args(args)
    link, vehicle = open_vehicle(args)
    progress = TransferProgress()
    try:
        mission, results = download(link, types, timing, progress, method=args.method)
        if vehicle.flavour != "ardupilot" and all(r.ok for r in results):
            home = vehicle_home(link, vehicle)
            if home is not None:
                from mavplan.frame import GeoPoint

                mission.home = GeoPoint(*home)  # a .plan's plannedHomePosition
    finally:
        progress.end()
        link.close()
    code = report(results, args.json, "downloaded")
    if code:
        return code  # nothing is written when a list could not be read whole
    write_text(args.output, render(fmt, mission))
    info(f"wrote {args.output}")
    return 0


def vehicle_home(link, vehicle, wait: float = 1.5):
    """The vehicle's HOME_POSITION (lat, lon, alt AMSL), asked for with MAV_CMD_REQUEST_MESSAGE;
    None if it does not answer. ArduPilot's home is its mission's seq 0 instead."""
    import time

    from mavplan.mavlink.control import Commander
    from mavplan.dialect import MAV
    from mavplan.mavlink.results import MavlinkError

    cmd = Commander(link, vehicle.flavour, vehicle.is_plane)
    try:
        cmd.request_message(MAV.MAVLINK_MSG_ID_HOME_POSITION)
    except MavlinkError:
        pass  # some vehicles only stream it; wait for that
    end = time.monotonic() + wait
    while cmd.telemetry.home is None and time.monotonic() < end:
        cmd.pump(0.05)
    link.observers.remove(cmd.telemetry)
    return cmd.telemetry.home
