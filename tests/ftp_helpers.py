"""A fake network for the FTP tests: a ground-station machine and the simulated vehicle's FTP
server, message by message, on a fake clock, with the faults a test asks for."""

from __future__ import annotations

import heapq
import itertools
import math
import random
from typing import Callable

from mavplan.frame import GeoPoint
from mavplan.dialect import MAV
from mavplan.mavlink.ftp import Packet
from mavplan.mavlink.radio import RadioChannel, RadioLink
from mavplan.mavlink.server import ARDUPILOT, MissionServer, MissionStore
from mavplan.mavlink.sim.ftp_server import FtpServer
from mavplan.mission.model import MISSION, MissionItem

V = (1, 1)
GCS = (255, 190)
HOME = GeoPoint(-35.363262, 149.165237, 584.0)
# fault(direction, index of the message in that direction, packet) -> "drop", "dup", a delay in s, or None
Fault = Callable[[str, int, Packet], object]


def waypoints(n: int, mission_type: int = MISSION) -> list[MissionItem]:
    """An ArduPilot mission of n items: the home placeholder, then waypoints."""
    out = [MissionItem(0, MAV.MAV_FRAME_GLOBAL, MAV.MAV_CMD_NAV_WAYPOINT, x=HOME.lat, y=HOME.lon, z=HOME.alt)]
    out += [MissionItem(i, MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV.MAV_CMD_NAV_WAYPOINT, current=int(i == 1),
                        x=-35.3630 + i * 1e-6, y=149.1652 - i * 1e-6, z=20.0 + (i % 7), mission_type=mission_type)
            for i in range(1, n)]
    return out


def vehicle(items: list[MissionItem] | None = None, **kw) -> tuple[MissionStore, FtpServer]:
    """An ArduPilot vehicle's FTP server (``kw``: its MissionServer's, such as faults)."""
    store = MissionStore(ARDUPILOT, HOME)
    if items:
        store.replace_all(MISSION, items)
    return store, FtpServer(store, protocol=MissionServer(ARDUPILOT, store, **kw))


class Wire:
    """Runs ``machine`` against ``server``: each message takes ``latency`` s (or goes through a
    radio), and ``fault`` may drop, duplicate or delay it."""

    def __init__(self, server: FtpServer, fault: Fault | None = None, latency: float = 0.01,
                 radio: RadioLink | None = None):
        self.server = server
        self.fault = fault or (lambda d, i, p: None)
        self.latency = latency
        self.radio = {d: RadioChannel(radio, random.Random(0), size=lambda item: len(item[1].get_msgbuf()))
                      for d in ("up", "down")} if radio else None
        self.codecs = {"up": MAV.MAVLink(None, *GCS), "down": MAV.MAVLink(None, *V)}
        self.events: list = []
        self._order = itertools.count()
        self.count = {"up": 0, "down": 0}
        self.sent: dict[str, list[Packet]] = {"up": [], "down": []}
        self.in_flight_max = 0
        self.now = 0.0

    def _emit(self, direction: str, msg, now: float) -> None:
        if msg.get_type() != "FILE_TRANSFER_PROTOCOL":
            return
        pkt = Packet.from_message(msg)
        i = self.count[direction]
        self.count[direction] += 1
        self.sent[direction].append(pkt)
        f = self.fault(direction, i, pkt)
        if f == "drop":
            return
        copies = 2 if f == "dup" else 1
        delay = f if isinstance(f, (int, float)) and not isinstance(f, bool) else 0.0
        msg.pack(self.codecs[direction])  # its bytes, and a header from its sender
        for _ in range(copies):
            if self.radio is not None:
                self.radio[direction].push((direction, msg), now)
            else:
                heapq.heappush(self.events, (now + self.latency + delay, next(self._order), direction, msg))

    def run(self, machine, limit_s: float = 600.0):
        machine.own_system = GCS[0]
        for m in machine.start(self.now):
            self._emit("up", m, self.now)
        while not machine.done:
            self.in_flight_max = max(self.in_flight_max, len(machine._pending))
            due = [machine.deadline]
            if self.events:
                due.append(self.events[0][0])
            if self.radio is not None:
                due += [ch.next_due for ch in self.radio.values()]
            t = min(due)
            assert t < math.inf, "nothing more will happen"
            assert t <= limit_s, "the transfer did not end"
            self.now = max(self.now, t)
            arrived = []
            while self.events and self.events[0][0] <= self.now:
                _, _, d, m = heapq.heappop(self.events)
                arrived.append((d, m))
            if self.radio is not None:
                for ch in self.radio.values():
                    arrived += ch.due(self.now)
            for direction, m in arrived:
                if direction == "up":
                    for reply in self.server.handle(m, self.now):
                        self._emit("down", reply, self.now)
                else:
                    for out in machine.handle(m, self.now):
                        self._emit("up", out, self.now)
                    if machine.done:
                        break
            for out in machine.poll(self.now):
                self._emit("up", out, self.now)
        return machine.result

    def opcodes(self, direction: str = "up") -> list[int]:
        return [p.opcode for p in self.sent[direction]]
