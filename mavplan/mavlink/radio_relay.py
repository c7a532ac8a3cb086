"""A telemetry radio between a ground station and a vehicle: a relay with the radio's link.

The relay listens for the ground station on one socket (``--ground udpin:HOST:PORT``) and
talks to the vehicle on another (``--vehicle tcp:127.0.0.1:5760`` for ArduPilot SITL's
SERIAL0, ``udpin:...`` where PX4 SITL sends to). Every MAVLink frame passes through a
:class:`~mavplan.mavlink.radio.RadioChannel` of its direction (serialiser, latency, seeded
whole-frame loss), so any client - mavplan, MAVSDK, MAVProxy - and any vehicle see the same
radio. Bytes that are not a MAVLink frame (SITL's text banner) pass as a frame of their own::

    python -m mavplan.mavlink.radio_relay --ground udpin:127.0.0.1:14600 \\
        --vehicle tcp:127.0.0.1:5760 --latency 65 --baud 57600 --loss 0.1 --seed 3
"""

from __future__ import annotations

import argparse
import json
import math
import random
import select
import signal
import sys
import threading
import time

from mavplan.mavlink.background import Served
from mavplan.mavlink.link import frame_length
from mavplan.mavlink.radio import RadioChannel, RadioLink
from mavplan.mavlink.sockets import open_socket
from mavplan.mavlink.transport import transport_for


def split_frames(buf: bytearray) -> list[bytes]:
    """Whole MAVLink frames (and runs of other bytes) from the front of a byte stream; what is
    left in ``buf`` is the start of a frame still arriving."""
    out = []
    while buf:
        if buf[0] in (0xFD, 0xFE):
            n = frame_length(bytes(buf[:8]))
            if n == 0 or len(buf) < n:
                break
        else:
            starts = [i for i in (buf.find(b"\xfd"), buf.find(b"\xfe")) if i > 0]
            n = min(starts) if starts else len(buf)
        out.append(bytes(buf[:n]))
        del buf[:n]
    return out


class RadioRelay(Served):
    """Frames between ``ground`` and ``vehicle`` through a radio link, in a loop of its own."""

    thread_name = "mavplan-radio"

    def __init__(self, ground: str, vehicle: str, link: RadioLink, seed: int = 0):
        self.link = link
        g = open_socket(ground, 255, 0)
        v = open_socket(vehicle, 255, 0, listen_udp=True)
        if g is None or v is None:
            raise ValueError("the relay takes socket connection strings (udpin:, udpout:, tcp:, tcpin:)")
        self.ground, self.vehicle = transport_for(g), transport_for(v)
        self.up = RadioChannel(link, random.Random(f"{seed}/up"))  # ground -> vehicle
        self.down = RadioChannel(link, random.Random(f"{seed}/down"))
        self._buffers = {id(self.ground): bytearray(), id(self.vehicle): bytearray()}
        self._stop = threading.Event()
        self.closed_by: str | None = None

    def _read(self, side, channel: RadioChannel, now: float) -> None:
        for _ in range(64):
            data = side.read()
            if not data:
                return
            if side.datagrams:
                channel.push(bytes(data), now)
                continue
            buf = self._buffers[id(side)]
            buf += data
            for frame in split_frames(buf):
                channel.push(frame, now)

    def step(self, timeout: float) -> None:
        now = time.monotonic()
        due = min(self.up.next_due, self.down.next_due)
        wait = max(0.0, min(timeout, due - now)) if due != math.inf else timeout
        ready, _, _ = select.select([self.ground, self.vehicle], [], [], wait)
        now = time.monotonic()
        if self.ground in ready:
            self._read(self.ground, self.up, now)
        if self.vehicle in ready:
            self._read(self.vehicle, self.down, now)
        for frame in self.up.due(now):
            self.vehicle.write(frame)
        for frame in self.down.due(now):
            self.ground.write(frame)

    def serve(self, duration: float | None = None) -> None:
        end = math.inf if duration is None else time.monotonic() + duration
        try:
            while not self._stop.is_set() and time.monotonic() < end:
                self.step(0.05)
        except ConnectionError as exc:
            self.closed_by = str(exc)

    def _close(self) -> None:
        self.ground.close()
        self.vehicle.close()

    def stats(self) -> dict:
        return {"up": self.up.stats(), "down": self.down.stats()}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m mavplan.mavlink.radio_relay", description=__doc__.split("\n\n")[0])
    p.add_argument("--ground", required=True, metavar="URL", help="where the ground station connects (udpin:HOST:PORT)")
    p.add_argument("--vehicle", required=True, metavar="URL", help="the vehicle (tcp:HOST:PORT, udpin:HOST:PORT)")
    p.add_argument("--latency", type=float, default=0.0, metavar="MS", help="one-way latency (default 0)")
    p.add_argument("--baud", type=int, default=0, metavar="N", help="serial rate, 10 bits a byte (default: none)")
    p.add_argument("--loss", type=float, default=0.0, metavar="P", help="whole-frame loss, each direction")
    p.add_argument("--buffer", type=int, default=0, metavar="BYTES", help="queue limit per direction (default: none)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--duration", type=float, default=None, metavar="S")
    args = p.parse_args(argv)
    try:
        link = RadioLink(args.latency, args.baud, args.loss, args.buffer)
        relay = RadioRelay(args.ground, args.vehicle, link, args.seed)
    except (ValueError, OSError) as exc:
        print(f"radio_relay: error: {exc}", file=sys.stderr)
        return 2
    print(f"radio_relay: {args.ground} <-> {args.vehicle}: {link}", file=sys.stderr, flush=True)
    signal.signal(signal.SIGTERM, lambda *_: relay._stop.set())  # stop, and say what went through
    try:
        relay.serve(args.duration)
    except KeyboardInterrupt:
        pass
    finally:
        print(json.dumps(relay.stats()), file=sys.stderr, flush=True)
        relay.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
