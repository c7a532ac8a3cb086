"""The simulated vehicle's MAVLink endpoint: a socket, a clock, faults, and the vehicle's parts.

:class:`SimVehicle` listens on a pymavlink connection string, sends HEARTBEAT once a second
of simulation time with the flavour's MAV_AUTOPILOT, and hands what it receives to the
mission protocol (:class:`~mavplan.mavlink.server.MissionServer`). Faults (drop, duplicate,
reorder, delay) apply to both directions and come from ``seed``; a telemetry radio
(:mod:`mavplan.mavlink.radio`: latency, a serialiser per direction, frame loss) comes after
them. Simulation time runs at ``speedup`` times the wall clock, and every vehicle timer
(heartbeat, re-requests, protocol time-outs) counts simulation time, as SITL's do.

The endpoint is only the wire: what the vehicle stores lives in a
:class:`~mavplan.mavlink.server.MissionStore`, and its protocol rules in the server.
"""

from __future__ import annotations

import math
import random
import select
import threading
import time
from dataclasses import dataclass, field, replace

from mavplan.frame import GeoPoint
from mavplan.dialect import MAV
from mavplan.mavlink.background import Served
from mavplan.mavlink.link import decode_datagram, open_connection
from mavplan.mavlink.radio import Chain, RadioChannel, RadioLink
from mavplan.mavlink.transport import transport_for
from mavplan.mavlink.server import FLAVOURS, MissionServer, MissionStore, TransferFaults
from mavplan.mavlink.signing import Signing
from mavplan.mavlink.sim.faults import FaultyChannel, LinkFaults
from mavplan.mavlink.sim.flight_config import FlightConfig
from mavplan.mavlink.sim.ftp_server import FILE_TYPES, FtpServer
from mavplan.mavlink.sim.identity import answers_request, version_reply
from mavplan.mavlink.sim.params import SimParams

# ArduPilot SITL's default home (CMAC, Tools/autotest/locations.txt; ../run-sitl's default).
DEFAULT_HOME = GeoPoint(-35.363262, 149.165237, 584.0)
HEARTBEAT_PERIOD_S = 1.0  # simulation time
# Unsigned messages each autopilot lets through when signing is on: PX4's allowlist
# (HEARTBEAT, RADIO_STATUS, ADSB_VEHICLE, COLLISION); ArduPilot's accept_unsigned_callback
# (RADIO_STATUS, RADIO) on links other than the first serial port.
UNSIGNED_ALLOWED = {
    "px4": frozenset({MAV.MAVLINK_MSG_ID_HEARTBEAT, MAV.MAVLINK_MSG_ID_RADIO_STATUS,
                      MAV.MAVLINK_MSG_ID_ADSB_VEHICLE, MAV.MAVLINK_MSG_ID_COLLISION}),
    "ardupilot": frozenset({MAV.MAVLINK_MSG_ID_RADIO_STATUS, MAV.MAVLINK_MSG_ID_RADIO}),
}


@dataclass
class SimConfig:
    autopilot: str = "ardupilot"  # "ardupilot" | "px4"
    sysid: int = 1
    capacity: int | None = None  # mission items it stores (default: the flavour's)
    link: LinkFaults = field(default_factory=LinkFaults)
    radio: RadioLink = RadioLink()  # a telemetry radio after the faults (latency, baud, frame loss)
    transfer: TransferFaults = field(default_factory=TransferFaults)
    signing_key: bytes | None = None
    seed: int = 0
    speedup: float = 1.0
    home: GeoPoint = DEFAULT_HOME
    plane: bool = False
    boot_not_ready_s: float | None = None  # ArduPilot's NO_SPACE after boot (None: the flavour's 2 s)
    fly: bool = False  # answer commands and fly the mission (mavplan.mavlink.sim.flight)
    flight: FlightConfig = field(default_factory=FlightConfig)

    def __post_init__(self) -> None:
        if self.autopilot not in FLAVOURS:
            raise ValueError(f"autopilot must be one of {', '.join(FLAVOURS)}, got {self.autopilot!r}")
        if not 1 <= self.sysid <= 255:
            raise ValueError(f"system id must be 1 to 255, got {self.sysid}")
        if not (self.speedup > 0 and math.isfinite(self.speedup)):
            raise ValueError(f"speedup must be a positive number, got {self.speedup}")


class SimVehicle(Served):
    """A MAVLink vehicle on ``url`` that serves the mission protocol like PX4 or ArduPilot."""

    thread_name = "mavplan-sim"

    def __init__(self, url: str, config: SimConfig = SimConfig()):
        self.url = url
        self.config = config
        flavour = FLAVOURS[config.autopilot]
        if config.boot_not_ready_s is not None:
            flavour = replace(flavour, boot_not_ready_s=config.boot_not_ready_s)
        self.flavour = flavour
        self.conn = open_connection(url, config.sysid, 1)
        self.transport = transport_for(self.conn)
        self.mav = self.conn.mav
        self.mav.file = self
        self.mav.robust_parsing = True
        if config.signing_key is not None:
            Signing(config.signing_key, allow=UNSIGNED_ALLOWED[config.autopilot], link_id=1).apply(self.conn)
        # One random stream per direction, both from the seed (Python's own generator: the sim
        # starts without numpy).
        self.inbound = FaultyChannel(config.link, random.Random(f"{config.seed}/in"))
        self.outbound = FaultyChannel(config.link, random.Random(f"{config.seed}/out"))
        if config.radio.active:
            self.inbound = Chain(self.inbound, RadioChannel(config.radio, random.Random(f"{config.seed}/radio-in"),
                                                            size=lambda m: len(m.get_msgbuf())))
            self.outbound = Chain(self.outbound, RadioChannel(config.radio, random.Random(f"{config.seed}/radio-out"),
                                                              size=lambda item: len(item[0])))
        self.store = MissionStore(flavour, config.home, plane=config.plane)
        self.server = MissionServer(flavour, self.store, sysid=config.sysid, faults=config.transfer,
                                    capacity=config.capacity)
        self.params = SimParams(config.autopilot, plane=config.plane)
        # ArduPilot's @MISSION files over MAVLink FTP; PX4 has none of them (it answers FileNotFound)
        self.ftp = FtpServer(self.store, config.sysid, protocol=self.server,
                             files=FILE_TYPES if flavour.name == "ardupilot" else {})
        self.autopilot = None  # a SimAutopilot when flying
        if config.fly:
            from mavplan.mavlink.sim.flight import SimAutopilot  # numpy and pyproj: only when flying

            flight = config.flight if config.flight.plane == config.plane else replace(config.flight, plane=config.plane)
            self.autopilot = SimAutopilot(config.autopilot, self.store, config.home, config.sysid, flight)
            self.server.mission_busy = lambda: self.autopilot.mission_running
        self._faulty = config.link.any or config.radio.active
        self._peer_of: dict[int, object] = {}  # system id -> where its last message came from
        self._to: object = None  # where the message being sent goes (None: every peer)
        self._fds = [self.transport]
        self._t0 = time.monotonic()
        self._next_heartbeat = 0.0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.received = 0

    # ------------------------------------------------------------------ output
    def write(self, buf: bytes) -> None:  # pymavlink's MAVLink.send writes here
        if self._faulty:
            self.outbound.push((bytes(buf), self._to), time.monotonic())
        else:
            self._write_now(buf, self._to)

    def _write_now(self, buf: bytes, peer: object = None) -> None:
        try:
            if peer is None:
                self.transport.write(buf)
            else:
                self.transport.write_to(buf, peer)
        except (ConnectionError, OSError):
            pass  # a ground station that went away; the next one is served

    def send(self, msgs) -> None:
        """Send each message where MAVLink routing would: one addressed to a system goes to where
        that system was last heard from; heartbeats, telemetry and STATUSTEXT go to every peer.
        Two ground stations on one port then see each other's heartbeats, not each other's
        transfers (the rule of the MAVLink routing guide, and of ArduPilot's GCS channels)."""
        for m in msgs:
            target = getattr(m, "target_system", 0)
            self._to = self._peer_of.get(target) if target else None
            try:
                self.mav.send(m)
            finally:
                self._to = None

    # ------------------------------------------------------------------ the loop
    def step(self, timeout: float) -> None:
        """Wait up to ``timeout`` s for input or a timer, and do what is due."""
        now = time.monotonic()
        sim = (now - self._t0) * self.config.speedup
        server = self.server
        if self.autopilot is not None and self.autopilot.vanished:
            server.vanished = True
        if server.vanished:
            self._drain_input()
            time.sleep(min(timeout, 0.05))
            return
        if sim >= self._next_heartbeat:
            self._next_heartbeat = sim + HEARTBEAT_PERIOD_S
            self.send([self.heartbeat()])
        due = min(self._next_heartbeat, server.deadline)
        if self.autopilot is not None:
            due = min(due, sim + 0.05)  # the vehicle moves and streams: wake every 50 ms of sim time
        due = self._t0 + due / self.config.speedup if due != math.inf else math.inf
        if self._faulty:
            due = min(due, self.inbound.next_due, self.outbound.next_due)
        ready, _, _ = select.select(self._fds, [], [], max(0.0, min(timeout, due - now)))
        now = time.monotonic()
        sim = (now - self._t0) * self.config.speedup
        if ready:
            peers = self._peer_count()
            msgs = self._read()
            if self._peer_count() > peers:
                # A new ground station: greet it now rather than at the next 1 Hz heartbeat, so
                # that it finds the vehicle at once (a real one's phase is arbitrary).
                self.send([self.heartbeat()])
            if self._faulty:
                for m in msgs:
                    self.inbound.push(m, now)
            else:
                for m in msgs:
                    self._dispatch(m, sim)
        if self._faulty:
            for m in self.inbound.due(now):
                self._dispatch(m, sim)
        if server.deadline <= sim:
            self.send(server.poll(sim))
        if self.autopilot is not None:
            self.send(self.autopilot.update(sim))
        if self._faulty:
            for buf, peer in self.outbound.due(time.monotonic()):
                self._write_now(buf, peer)

    def _peer_count(self) -> int:
        return len(getattr(self.transport, "peers", ()))

    def _read(self) -> list:
        out = []
        for _ in range(64):
            try:
                data = self.transport.read()
            except ConnectionError:
                break
            if not data:
                break
            parsed = decode_datagram(self.mav, data) if self.transport.datagrams else self.mav.parse_buffer(data)
            peer = self.transport.last_peer
            for m in parsed or ():
                if m.get_type() != "BAD_DATA":
                    if peer is not None:
                        self._peer_of[m.get_srcSystem()] = peer
                    out.append(m)
            if self.transport.datagrams:
                break  # one datagram per wake-up: select says at once if there is another
        return out

    def _drain_input(self) -> None:
        ready, _, _ = select.select([self.transport], [], [], 0)
        if ready:
            self._read()

    def _dispatch(self, msg, sim_now: float) -> None:
        self.received += 1
        kind = msg.get_type()
        if kind == "COMMAND_LONG":
            out = self._command(msg, sim_now)
        elif kind == "FILE_TRANSFER_PROTOCOL":
            out = self.ftp.handle(msg, sim_now)
        elif kind in ("PARAM_SET", "PARAM_REQUEST_READ") and int(msg.target_system) == self.config.sysid:
            out = self.params.handle_set(msg) if kind == "PARAM_SET" else self.params.handle_read(msg)
        else:
            out = self.server.handle(msg, sim_now)
        self.send(out)

    def _command(self, msg, sim_now: float) -> list:
        if int(msg.target_system) not in (0, self.config.sysid):
            return []
        partner = (msg.get_srcSystem(), msg.get_srcComponent())
        if answers_request(msg):
            return version_reply(self.config.autopilot, partner)
        if self.autopilot is None:
            return [MAV.MAVLink_command_ack_message(int(msg.command), MAV.MAV_RESULT_UNSUPPORTED, 0, 0,
                                                    partner[0], partner[1])]
        return self.autopilot.handle_command(msg, partner, sim_now)

    def heartbeat(self):
        if self.autopilot is not None:
            return self.autopilot.heartbeat()
        flavour = self.config.autopilot
        # Idle on the ground: ArduCopter STABILIZE (custom mode 0); PX4 AUTO.LOITER (Hold),
        # main mode 4 in bits 16-23 and sub mode 3 in bits 24-31 (px4_custom_mode.h).
        custom = 0 if flavour == "ardupilot" else (4 << 16) | (3 << 24)
        mav_type = MAV.MAV_TYPE_FIXED_WING if self.config.plane else MAV.MAV_TYPE_QUADROTOR
        return MAV.MAVLink_heartbeat_message(mav_type, self.flavour.mav_autopilot,
                                             MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, custom,
                                             MAV.MAV_STATE_STANDBY, 3)

    def serve(self, duration: float | None = None) -> None:
        """Run until :meth:`stop` (or for ``duration`` wall seconds)."""
        end = math.inf if duration is None else time.monotonic() + duration
        while not self._stop.is_set() and time.monotonic() < end:
            self.step(0.05)

    def _close(self) -> None:
        self.transport.close()


__all__ = ["SimVehicle", "SimConfig", "DEFAULT_HOME"]
