"""What `mavplan upload`, `download`, `clear` and `fly` share: connection flags, finding the
vehicle, progress on a terminal, and reporting results as lines or JSON.

Only light modules are imported at the top; pymavlink and the planners load when a command runs.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from mavplan.commands.arg_types import mavlink_id, positive_seconds, retry_count

TYPE_CHOICES = ("mission", "fence", "rally", "all")
DEFAULT_WAIT_S = 10.0


def add_connection_arguments(p: argparse.ArgumentParser, with_types: bool = True, default_type: str | None = None,
                             fleet: bool = False) -> None:
    g = p.add_argument_group("connection")
    g.add_argument("--connect", required=True, metavar="NAME=URL" if fleet else "URL", action="append" if fleet else None,
                   help="pymavlink connection string: udpin:HOST:PORT, udpout:HOST:PORT, udp:..., tcp:HOST:PORT, "
                        "tcpin:HOST:PORT, or a serial device with ,BAUD" +
                        ("; for a scenario's fleet, NAME=URL once per vehicle" if fleet else ""))
    if with_types:
        g.add_argument("--type", choices=TYPE_CHOICES, default=default_type,
                       help="which list: mission, fence, rally or all (default: everything the input holds)"
                       if default_type is None else f"which list (default: {default_type})")
    g.add_argument("--timeout", type=positive_seconds, default=1.5, metavar="S",
                   help="how long to wait for each answer before trying again (default: 1.5 s, as QGroundControl)")
    g.add_argument("--retries", type=retry_count, default=5, metavar="N",
                   help="how many times to try again before giving up (default: 5, as QGroundControl and MAVSDK)")
    g.add_argument("--wait", type=positive_seconds, default=DEFAULT_WAIT_S, metavar="S",
                   help=f"how long to wait for the vehicle's heartbeat (default: {DEFAULT_WAIT_S:g} s)")
    g.add_argument("--target-system", type=mavlink_id, default=None, metavar="N",
                   help="the vehicle's system id (default: the first autopilot heard)")
    g.add_argument("--target-component", type=mavlink_id, default=None, metavar="N",
                   help="the vehicle's component id (default: the autopilot's)")
    g.add_argument("--source-system", type=mavlink_id, default=255, metavar="N",
                   help="mavplan's own system id (default: 255, as ground stations)")
    g.add_argument("--signing-key", default=None, metavar="HEX|FILE",
                   help="MAVLink 2 signing key: 64 hex digits, or a file (not readable by others) that holds it")
    g.add_argument("--allow-unsigned", action="store_true",
                   help="with --signing-key: also accept unsigned messages from the vehicle")
    g.add_argument("--json", action="store_true", help="one JSON object per transfer on stdout")


METHODS = ("auto", "ftp", "mission")  # as in mavplan.mavlink.operations


def add_method_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument("--method", choices=METHODS, default="auto",
                   help="how lists go: ftp (ArduPilot's @MISSION files over MAVLink FTP: the mission written, every "
                        "list read; fence and rally go up by the mission protocol), mission (the mission protocol), "
                        "or auto: FTP where the vehicle serves it, else or where it fails the mission protocol "
                        "(default: auto)")


def selected_types(choice: str | None, available: tuple[int, ...]) -> tuple[int, ...]:
    from mavplan.mavlink.results import TYPES_BY_NAME

    if choice is None:
        return available
    if choice == "all":
        return (0, 1, 2)
    return (TYPES_BY_NAME[choice],)


def timing_from_args(args: argparse.Namespace):
    from mavplan.mavlink.transfer import Timing

    return Timing(timeout_s=args.timeout, retries=args.retries)


def open_vehicle(args: argparse.Namespace):
    """Connect, and find the vehicle (or fail with exit code 4 saying what was heard)."""
    from mavplan.mavlink.link import connect
    from mavplan.mavlink.signing import signing_from_args

    signing = signing_from_args(args.signing_key, args.allow_unsigned)
    link = connect(args.connect, source_system=args.source_system, signing=signing, timeout=args.wait)
    try:
        vehicle = link.wait_vehicle(args.wait, args.target_system, args.target_component)
    except BaseException:
        link.close()
        raise
    info(f"vehicle: {vehicle.describe()} on {args.connect}")
    return link, vehicle


def info(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


class TransferProgress:
    """``mission: item 345 of 1000`` on a terminal's stderr, for transfers that take over a second."""

    def __init__(self, enabled: bool | None = None, after_s: float = 1.0):
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self.after_s = after_s
        self._start: float | None = None
        self._machine = None
        self._shown = False

    def __call__(self, machine) -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if machine is not self._machine:
            self.end()
            self._machine, self._start = machine, now
        if now - self._start < self.after_s:
            return
        done, total = machine.progress
        sys.stderr.write(f"\r{machine.type_name} {machine.operation}: item {done} of {total}   ")
        sys.stderr.flush()
        self._shown = True

    def end(self) -> None:
        if self._shown:
            sys.stderr.write("\n")
            self._shown = False


def report(results, as_json: bool, verb: str) -> int:
    """Print each result (a line on stderr, or JSON on stdout); the exit code of the first failure."""
    for r in results:
        if as_json:
            print(json.dumps(r.summary()), flush=True)
        if r.ok:
            timing = f" in {1e3 * r.elapsed_s:.1f} ms" if r.elapsed_s is not None else ""
            verified = f", verified in {1e3 * r.verify_s:.1f} ms" if r.verify_s is not None else ""
            retries = f" ({r.retries} re-sent)" if r.retries else ""
            what = "cleared" if r.operation == "clear" else "nothing to send: cleared" \
                if r.items == 0 and r.operation == "upload" else f"{r.items} items {verb}"
            info(f"{r.type_name}: {what}{timing}{verified}{retries}")
            for note in r.notes:
                if not note.startswith("nothing to send"):
                    info(f"{r.type_name}: note: {note}")
    failed = next((r for r in results if not r.ok), None)
    if failed is None:
        return 0
    info(f"mavplan: error: {failed.type_name} {failed.operation} failed: {failed.error}")
    return failed.exit_code
