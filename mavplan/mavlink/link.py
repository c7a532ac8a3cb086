"""A MAVLink connection to one vehicle: pymavlink's transports and framing, mavplan's loop.

:func:`connect` opens any pymavlink connection string (``udpin:``, ``udpout:``, ``udp:``,
``tcp:``, ``tcpin:``, a serial device with ``,BAUD``), speaking MAVLink 2: sockets without
``mavutil`` (:mod:`mavplan.mavlink.sockets`; it imports numpy), anything else with it. From
then on a ground-station HEARTBEAT goes out once a second, as QGroundControl sends it: some
vehicles (MAVSDK's mission server on a ``udpin`` port, PX4's links before their first peer)
say nothing until the ground station speaks. :meth:`Link.wait_vehicle` finds the vehicle by
its HEARTBEAT - the autopilot component, not a camera or a gimbal - and :meth:`Link.run` drives a sans-I/O protocol machine (:mod:`mavplan.mavlink.transfer`) with
received messages and the clock until it is done.

Bytes go in and out through :mod:`mavplan.mavlink.transport`; framing, parsing and signing
are pymavlink's.
"""

from __future__ import annotations

import errno
import os
import select
import threading
import time
from dataclasses import dataclass
from typing import Callable, Iterable

from mavplan.autopilots import from_heartbeat
from mavplan.errors import MavplanError
from mavplan.dialect import GCS_COMPONENT, GCS_SYSTEM, MAV, use_mavlink2
from mavplan.mavlink.results import Failure, MavlinkError, TransferResult
from mavplan.mavlink.signing import Signing
from mavplan.mavlink.sockets import open_socket
from mavplan.mavlink.transfer import RoundTrip
from mavplan.mavlink.transport import transport_for

HEARTBEAT_INTERVAL_S = 1.0
# During a transfer the reply to each message comes within a fraction of a millisecond over a
# local link. Reading without sleeping for that long spares the vehicle's end the cost of waking
# a blocked reader with every reply, which on a virtual machine costs as much as serving the item.
# Only with a second core to spin on (on one core it would take the time the vehicle needs), and
# only while the link's measured round trip is within the spin.
SPIN_S = 0.002 if (os.cpu_count() or 1) > 1 else 0.0
# A vehicle whose heartbeat has not been heard for this long is gone (QGC's vehicle-lost
# timeout is 3.5 s of missed 1 Hz heartbeats; MAVSDK's heartbeat timeout is 3 s).
HEARTBEAT_LOST_S = 3.5
LOST_FLOOR_S = 1.5  # wall seconds
# HEARTBEATs of these MAV_TYPEs are not a vehicle's autopilot.
NOT_AUTOPILOT_TYPES = frozenset({
    MAV.MAV_TYPE_GCS, MAV.MAV_TYPE_ONBOARD_CONTROLLER, MAV.MAV_TYPE_GIMBAL, MAV.MAV_TYPE_ADSB, MAV.MAV_TYPE_CAMERA,
    MAV.MAV_TYPE_ANTENNA_TRACKER, MAV.MAV_TYPE_CHARGING_STATION, MAV.MAV_TYPE_FLARM, MAV.MAV_TYPE_SERVO,
    MAV.MAV_TYPE_ODID, MAV.MAV_TYPE_BATTERY, MAV.MAV_TYPE_PARACHUTE, MAV.MAV_TYPE_LOG, MAV.MAV_TYPE_OSD,
    MAV.MAV_TYPE_IMU, MAV.MAV_TYPE_GPS, MAV.MAV_TYPE_WINCH,
})
FIXED_WING_TYPES = frozenset({MAV.MAV_TYPE_FIXED_WING, MAV.MAV_TYPE_FLAPPING_WING, MAV.MAV_TYPE_KITE})


@dataclass
class Vehicle:
    """The vehicle a link talks to, from its HEARTBEAT."""

    system: int
    component: int
    autopilot: int  # MAV_AUTOPILOT
    mav_type: int  # MAV_TYPE
    first_seen: float  # link clock (time.monotonic)
    last_heartbeat: float
    signs: bool = False  # its messages carry MAVLink 2 signatures
    heartbeat: object = None  # the latest HEARTBEAT message
    heartbeat_interval: float = 1.0  # seconds between its heartbeats, as heard (SITL sends faster when sped up)

    heartbeats: int = 1
    capabilities: int | None = None  # AUTOPILOT_VERSION's MAV_PROTOCOL_CAPABILITY bits, once asked (identify.py)

    def heard(self, now: float) -> None:
        gap = now - self.last_heartbeat
        if 0.0 < gap < 5.0:
            first = self.heartbeats == 1
            self.heartbeat_interval = gap if first else 0.8 * self.heartbeat_interval + 0.2 * gap
        self.heartbeats += 1
        self.last_heartbeat = now

    @property
    def lost_after(self) -> float:
        """Silence that means the link is lost: HEARTBEAT_LOST_S of 1 Hz heartbeats, scaled to the
        rate this vehicle really sends at (a SITL at speedup 10 heartbeats ten times a second), but
        never under LOST_FLOOR_S: on a busy machine either end may stall that long."""
        return max(HEARTBEAT_LOST_S * min(self.heartbeat_interval, 1.0), LOST_FLOOR_S)

    @property
    def flavour(self) -> str:
        """"ardupilot", "px4", or "generic" for any other autopilot (MAVSDK's server, say)."""
        return from_heartbeat(self.autopilot).name

    @property
    def is_plane(self) -> bool:
        return self.mav_type in FIXED_WING_TYPES

    @property
    def target(self) -> tuple[int, int]:
        return self.system, self.component

    def describe(self) -> str:
        rules = from_heartbeat(self.autopilot)
        name = rules.title if rules.mav_autopilot is not None else f"autopilot {self.autopilot}"
        kind = MAV.enums["MAV_TYPE"][self.mav_type].name if self.mav_type in MAV.enums["MAV_TYPE"] else self.mav_type
        return f"{name} {kind} (system {self.system}, component {self.component})"


class Link:
    """One MAVLink connection: send, receive, find the vehicle, and run protocol machines."""

    def __init__(self, conn, url: str, signing: Signing | None = None, heartbeat: bool = True):
        self.url = url
        self.transport = transport_for(conn)
        self.mav = conn.mav
        self.mav.file = self  # pymavlink's MAVLink.send() writes through self.write
        self.mav.robust_parsing = True
        self.own_system = conn.source_system
        self.own_component = conn.source_component
        self.signing = signing
        if signing is not None:
            signing.apply(conn)
        self.vehicle: Vehicle | None = None
        self.rtt = RoundTrip()
        self.round_trips: dict[str, RoundTrip] = {}
        self.heard: dict[tuple[int, int], object] = {}  # (sys, comp) -> latest HEARTBEAT
        self.observers: list[Callable[[object, float], None]] = []
        self.closed = False
        self.spin_s = 0.0  # set while a transfer runs (see SPIN_S)
        self._lock = threading.Lock()
        self._pending: list = []
        self._heartbeat_thread: threading.Thread | None = None
        if heartbeat:
            self._heartbeat_thread = threading.Thread(target=self._heartbeats, name="mavplan-heartbeat", daemon=True)
            self._heartbeat_thread.start()

    # ------------------------------------------------------------------ sending
    def write(self, buf: bytes) -> None:  # called by pymavlink's MAVLink.send
        self.transport.write(buf)

    def send(self, msg) -> None:
        with self._lock:
            self.mav.send(msg)

    def send_all(self, msgs: Iterable) -> None:
        for m in msgs:
            self.send(m)

    def _heartbeats(self) -> None:
        while not self.closed:
            try:
                with self._lock:
                    self.mav.heartbeat_send(MAV.MAV_TYPE_GCS, MAV.MAV_AUTOPILOT_INVALID, 0, 0, MAV.MAV_STATE_ACTIVE)
            except (ConnectionError, OSError):
                pass  # the reader notices a lost link and says so
            deadline = time.monotonic() + HEARTBEAT_INTERVAL_S
            while not self.closed and time.monotonic() < deadline:
                time.sleep(0.05)

    # ------------------------------------------------------------------ receiving
    def receive(self, timeout: float) -> list:
        """Messages that arrive within ``timeout`` seconds (returns as soon as some have)."""
        if self._pending:
            out, self._pending = self._pending, []
            return out
        end = time.monotonic() + max(timeout, 0.0)
        if self.spin_s > 0.0:
            msgs = self._spin(min(end, time.monotonic() + self.spin_s))
            if msgs:
                return msgs
        while True:
            left = end - time.monotonic()
            ready, _, _ = select.select([self.transport], [], [], max(left, 0.0))
            if ready:
                msgs = self._read_available()
                if msgs:
                    return msgs
            if time.monotonic() >= end:
                return []

    def _spin(self, until: float) -> list:
        """Reads without sleeping until ``until``: a reply within a transfer then costs no wake-up."""
        read = self._read_available
        clock = time.monotonic
        while True:
            msgs = read()
            if msgs or clock() >= until:
                return msgs

    def _read_available(self) -> list:
        out = []
        datagrams = self.transport.datagrams
        for _ in range(64):
            data = self.transport.read()
            if not data:
                break
            parsed = decode_datagram(self.mav, data) if datagrams else self.mav.parse_buffer(data)
            if parsed:
                now = time.monotonic()
                for m in parsed:
                    if m.get_type() == "BAD_DATA":
                        continue
                    self._note(m, now)
                    out.append(m)
            if datagrams and out:
                break  # answer this one first; select says at once whether another is waiting
        return out

    def _note(self, msg, now: float) -> None:
        if msg.get_type() == "HEARTBEAT":
            key = (msg.get_srcSystem(), msg.get_srcComponent())
            self.heard[key] = msg
            v = self.vehicle
            if v is not None and key == v.target:
                v.heard(now)
                v.heartbeat = msg
                v.signs = v.signs or _is_signed(msg)
        for observer in self.observers:
            observer(msg, now)

    # ------------------------------------------------------------------ the vehicle
    def wait_vehicle(self, timeout: float, system: int | None = None, component: int | None = None) -> Vehicle:
        """The first autopilot heard (of ``system``/``component`` when given); waits up to ``timeout`` s."""
        end = time.monotonic() + timeout
        while True:
            for m in self.receive(max(0.0, min(0.2, end - time.monotonic()))):
                if m.get_type() != "HEARTBEAT":
                    continue
                sysid, compid = m.get_srcSystem(), m.get_srcComponent()
                if system is not None and sysid != system:
                    continue
                if component is not None and compid != component:
                    continue
                if component is None and (m.autopilot == MAV.MAV_AUTOPILOT_INVALID or m.type in NOT_AUTOPILOT_TYPES):
                    continue
                now = time.monotonic()
                self.vehicle = Vehicle(sysid, compid, int(m.autopilot), int(m.type), now, now,
                                       signs=_is_signed(m), heartbeat=m)
                return self.vehicle
            if time.monotonic() >= end:
                raise MavlinkError(self._no_vehicle_message(timeout, system, component), Failure.NO_VEHICLE)

    def _no_vehicle_message(self, timeout: float, system: int | None, component: int | None) -> str:
        want = "an autopilot" if system is None else f"system {system}" + (
            f" component {component}" if component is not None else "")
        heard = sorted(self.heard)
        parts = [f"no heartbeat from {want} on {self.url} within {timeout:g} s"]
        if heard:
            parts.append("heard only " + ", ".join(f"{s}/{c} ({_type_name(self.heard[(s, c)].type)})" for s, c in heard))
        signing = self.mav.signing
        if self.signing is not None and signing.reject_count:
            if signing.badsig_count:
                parts.append(f"{signing.badsig_count} messages had a signature that does not match the key "
                             "(wrong --signing-key?)")
            unsigned = signing.reject_count - signing.badsig_count
            if unsigned > 0:
                parts.append(f"{unsigned} unsigned messages were refused (--allow-unsigned accepts them)")
        return "; ".join(parts)

    def vehicle_silent_for(self) -> float:
        return time.monotonic() - self.vehicle.last_heartbeat if self.vehicle else 0.0

    # ------------------------------------------------------------------ running a protocol machine
    def run(self, machine, progress: Callable[[object], None] | None = None) -> TransferResult:
        """Drive ``machine`` (a :class:`~mavplan.mavlink.transfer.Transfer`) until it is done."""
        if self.vehicle is None:
            raise RuntimeError("wait_vehicle() first")
        machine.own_system = self.own_system
        # round trips measured by earlier transfers on this link (FTP's 250-byte messages apart)
        key = getattr(machine, "round_trip_key", None)
        machine.timer.rtt = self.rtt if key is None else self.round_trips.setdefault(key, RoundTrip())
        rtt = machine.timer.rtt
        try:
            self.send_all(machine.start(time.monotonic()))
            while not machine.done:
                # spin only while replies come within the spin: on a radio link (tens of ms a
                # round trip) it would only burn the CPU before each wait
                self.spin_s = SPIN_S if rtt.srtt is None or rtt.srtt <= SPIN_S else 0.0
                wait = machine.deadline - time.monotonic()
                for m in self.receive(min(max(wait, 0.0), 0.5)):
                    self.send_all(machine.handle(m, time.monotonic()))
                    if machine.done:
                        break
                self.send_all(machine.poll(time.monotonic()))
                if progress is not None:
                    progress(machine)
        except ConnectionError as exc:
            return _lost(machine, str(exc))
        finally:
            self.spin_s = 0.0
        result = machine.result
        if not result.ok and result.failure is Failure.TIMEOUT and self.vehicle_silent_for() > self.vehicle.lost_after:
            result.failure = Failure.LINK_LOST
            result.error += f"; the link is lost: no heartbeat from the vehicle for {self.vehicle_silent_for():.1f} s"
        elif not result.ok and result.failure is Failure.TIMEOUT:
            hint = self.signing_hint()
            if hint:
                result.error += f"; {hint}"
        return result

    def signing_hint(self) -> str:
        """Why a vehicle that heartbeats may still ignore us, as far as signing tells."""
        v = self.vehicle
        if v is not None and v.signs and self.signing is None:
            return "the vehicle signs its messages and may ignore unsigned ones: give --signing-key"
        s = self.mav.signing
        if self.signing is not None and s.badsig_count:
            return f"{s.badsig_count} of the vehicle's messages had a signature that does not match the key"
        return ""

    def close(self) -> None:
        self.closed = True
        if self._heartbeat_thread is not None:
            self._heartbeat_thread.join(timeout=1.0)
        self.transport.close()

    def __enter__(self) -> "Link":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _is_signed(msg) -> bool:
    """Whether a received message carried a MAVLink 2 signature (checked or not)."""
    header = msg.get_header()
    return bool(getattr(header, "incompat_flags", 0) & MAV.MAVLINK_IFLAG_SIGNED)


def frame_length(data: bytes) -> int:
    """The length of the MAVLink frame at the start of ``data`` (0 if it does not start one)."""
    if len(data) < 8:
        return 0
    if data[0] == 0xFD:  # MAVLink 2: 10 header bytes, payload, 2 CRC bytes, 13 signature bytes if flagged
        return 12 + data[1] + (13 if data[2] & 0x01 else 0)
    if data[0] == 0xFE:
        return 8 + data[1]
    return 0


def decode_datagram(mav, data: bytes) -> list:
    """The messages of one UDP datagram. A datagram that is exactly one frame (the usual case)
    goes straight to pymavlink's ``decode``, skipping the byte-stream parser's buffering; any
    other goes through ``parse_buffer``. Both check CRC and signature the same way."""
    if frame_length(data) == len(data):
        try:
            return [mav.decode(bytearray(data))]
        except Exception:  # noqa: BLE001 - pymavlink raises MAVError and struct errors on bad frames
            mav.total_receive_errors += 1
            return []
    return mav.parse_buffer(data) or []


def _type_name(mav_type: int) -> str:
    entry = MAV.enums["MAV_TYPE"].get(mav_type)
    return entry.name.replace("MAV_TYPE_", "").lower() if entry is not None else str(mav_type)


def _lost(machine, why: str) -> TransferResult:
    machine._finish(time.monotonic(), False, getattr(machine, "count", 0) or 0, Failure.LINK_LOST,
                    f"the link is lost during the {machine.type_name} {machine.operation}: {why}")
    return machine.result


def open_connection(url: str, source_system: int, source_component: int, listen_udp: bool = True):
    """A socket connection (:mod:`mavplan.mavlink.sockets`), or pymavlink's ``mavutil`` for any
    other connection string (serial devices)."""
    conn = open_socket(url, source_system, source_component, listen_udp)
    if conn is not None:
        return conn
    use_mavlink2()
    from pymavlink import mavutil

    return mavutil.mavlink_connection(url, source_system=source_system, source_component=source_component,
                                      retries=0, autoreconnect=False, input=listen_udp)


def connect(url: str, source_system: int = GCS_SYSTEM, source_component: int = GCS_COMPONENT,
            signing: Signing | None = None, timeout: float = 10.0, heartbeat: bool = True) -> Link:
    """Open ``url`` (a pymavlink connection string). A TCP peer that is not listening yet is
    tried again until ``timeout`` (SITL takes a moment to open its port)."""
    end = time.monotonic() + timeout
    while True:
        try:
            conn = open_connection(url, source_system, source_component)
            break
        except ConnectionRefusedError:
            if time.monotonic() >= end:
                raise MavlinkError(f"{url}: connection refused (nothing is listening there) for {timeout:g} s",
                                   Failure.NO_VEHICLE) from None
            time.sleep(0.2)
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                raise MavlinkError(f"{url}: the address is already in use (another program listens there)",
                                   Failure.NO_VEHICLE) from None
            raise MavlinkError(f"{url}: cannot open the connection ({exc.strerror or exc})", Failure.NO_VEHICLE) \
                from None
        except ValueError as exc:  # the user's input, not the vehicle: exit 2
            raise MavplanError(f"{url}: not a connection string pymavlink understands ({exc})") from None
        except ImportError:
            raise MavlinkError(f"{url}: serial devices need the pyserial package (pip install pyserial)",
                               Failure.NO_VEHICLE) from None
        except Exception as exc:  # noqa: BLE001 - pyserial and friends raise their own types
            raise MavlinkError(f"{url}: cannot open the connection ({exc.__class__.__name__}: {exc})",
                               Failure.NO_VEHICLE) from None
    return Link(conn, url, signing=signing, heartbeat=heartbeat)


__all__ = ["Link", "Vehicle", "connect", "HEARTBEAT_LOST_S"]
