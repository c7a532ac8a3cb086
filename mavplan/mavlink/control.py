"""Commanding a vehicle: telemetry, streams, modes, arming and COMMAND_LONG with its ACK in words.

:class:`Telemetry` watches a link (it is a link observer) and keeps what a flight needs: the
latest position, mode and armed state, pre-arm health, mission progress, the vehicle's own
clock, and what the vehicle said. :class:`Commander` sends commands the way ground stations do
(MAV_CMD in COMMAND_LONG, re-sent with ``confirmation`` counting up until a COMMAND_ACK comes)
and sets modes with each autopilot's numbers, taken from pymavlink's mode tables.

Timeouts here count the vehicle's time where it matters: a SITL runs at its speedup, and a
flight that takes 60 s of simulation time takes 6 s of wall time at speedup 10.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

from mavplan.dialect import MAV, command_name, message
from mavplan.mavlink.results import Failure, MavlinkError

PREARM = MAV.MAV_SYS_STATUS_PREARM_CHECK  # 0x10000000
RESULT_WORDS = {
    MAV.MAV_RESULT_ACCEPTED: "accepted",
    MAV.MAV_RESULT_TEMPORARILY_REJECTED: "temporarily rejected (the vehicle is not ready for it now)",
    MAV.MAV_RESULT_DENIED: "denied (not allowed in the vehicle's state, or its checks failed)",
    MAV.MAV_RESULT_UNSUPPORTED: "unsupported (the vehicle does not know this command)",
    MAV.MAV_RESULT_FAILED: "failed (the vehicle tried and could not)",
    MAV.MAV_RESULT_IN_PROGRESS: "in progress",
}


def command_result_words(result: int) -> str:
    entry = MAV.enums["MAV_RESULT"].get(result)
    name = entry.name if entry is not None else f"result {result}"
    return f"{name} ({RESULT_WORDS.get(result, 'unknown')})"


@dataclass
class Sample:
    """One GLOBAL_POSITION_INT: vehicle time (s since boot), degrees, metres."""

    t: float
    lat: float
    lon: float
    alt_amsl: float
    alt_rel: float
    vx: float = 0.0  # m/s north
    vy: float = 0.0  # m/s east


@dataclass
class Telemetry:
    """What the vehicle has told us, kept up to date as messages arrive."""

    system: int
    component: int
    heartbeat: object = None
    armed: bool = False
    custom_mode: int = 0
    base_mode: int = 0
    position: Sample | None = None
    track: list[Sample] = field(default_factory=list)
    recording: bool = False
    gps_fix: int = 0
    satellites: int = 0
    gps_heard: bool = False  # a GPS_RAW_INT has come
    sensors_present: int = 0
    sensors_health: int = 0
    landed_state: int = 0
    mission_current: int | None = None
    mission_state: int = 0
    reached: dict[int, float] = field(default_factory=dict)  # seq -> vehicle time of its MISSION_ITEM_REACHED
    passed: dict[int, float] = field(default_factory=dict)  # seq -> vehicle time MISSION_CURRENT first went beyond it
    home: tuple[float, float, float] | None = None  # lat, lon, alt AMSL
    texts: list[tuple[float, str]] = field(default_factory=list)  # (vehicle time, text)
    boot_s: float = 0.0  # the vehicle's clock: latest time_boot_ms seen
    boot_wall: float = 0.0  # wall clock when boot_s was seen
    fence_breach: int = 0  # FENCE_STATUS.breach_status
    fence_breaches: int = 0  # FENCE_STATUS.breach_count
    fence_breach_type: int = 0  # FENCE_STATUS.breach_type (FENCE_BREACH)
    fence_seen: bool = False  # a FENCE_STATUS came
    heading_deg: float | None = None  # GLOBAL_POSITION_INT.hdg (ArduPilot: its yaw, on the ground too)
    ekf_flags: int | None = None  # EKF_STATUS_REPORT.flags (ArduPilot)
    acks: list = field(default_factory=list)  # COMMAND_ACKs not yet taken

    def __call__(self, msg, now: float) -> None:
        if msg.get_srcSystem() != self.system:
            return
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            if msg.get_srcComponent() != self.component:
                return
            self.heartbeat = msg
            self.armed = bool(msg.base_mode & MAV.MAV_MODE_FLAG_SAFETY_ARMED)
            self.custom_mode, self.base_mode = int(msg.custom_mode), int(msg.base_mode)
            return
        boot_ms = getattr(msg, "time_boot_ms", None)
        if boot_ms is not None and kind in ("GLOBAL_POSITION_INT", "ATTITUDE", "SYSTEM_TIME", "LOCAL_POSITION_NED"):
            self.boot_s, self.boot_wall = boot_ms / 1000.0, now
        if kind == "GLOBAL_POSITION_INT":
            s = Sample(msg.time_boot_ms / 1000.0, msg.lat / 1e7, msg.lon / 1e7, msg.alt / 1000.0,
                       msg.relative_alt / 1000.0, msg.vx / 100.0, msg.vy / 100.0)
            self.position = s
            if msg.hdg != 65535:  # UINT16_MAX: not known
                self.heading_deg = msg.hdg / 100.0
            if self.recording:
                self.track.append(s)
        elif kind == "SYS_STATUS":
            self.sensors_present = int(msg.onboard_control_sensors_present)
            self.sensors_health = int(msg.onboard_control_sensors_health)
        elif kind == "GPS_RAW_INT":
            self.gps_fix, self.satellites = int(msg.fix_type), int(msg.satellites_visible)
            self.gps_heard = True
        elif kind == "EXTENDED_SYS_STATE":
            self.landed_state = int(msg.landed_state)
        elif kind == "MISSION_CURRENT":
            seq = int(msg.seq)
            if self.recording and self.mission_current is not None and seq > self.mission_current:
                for s in range(self.mission_current, seq):
                    self.passed.setdefault(s, self.vehicle_time(now))
            self.mission_current = seq
            self.mission_state = int(getattr(msg, "mission_state", 0) or 0)
        elif kind == "MISSION_ITEM_REACHED":
            self.reached.setdefault(int(msg.seq), self.vehicle_time(now))
        elif kind == "HOME_POSITION":
            self.home = (msg.latitude / 1e7, msg.longitude / 1e7, msg.altitude / 1000.0)
        elif kind == "STATUSTEXT":
            text = msg.text if isinstance(msg.text, str) else msg.text.decode("utf-8", "replace")
            self.texts.append((self.vehicle_time(now), text.rstrip("\x00")))
        elif kind == "FENCE_STATUS":
            self.fence_breach = int(msg.breach_status)
            self.fence_breaches = max(self.fence_breaches, int(msg.breach_count))
            self.fence_breach_type = int(msg.breach_type)
            self.fence_seen = True
        elif kind == "EKF_STATUS_REPORT":
            self.ekf_flags = int(msg.flags)
        elif kind == "COMMAND_ACK":
            self.acks.append(msg)

    def vehicle_time(self, now: float | None = None) -> float:
        """The vehicle's clock now: its last time_boot_ms plus the wall time since (scaled by
        the speedup measured between messages would be better; this bound is conservative)."""
        return self.boot_s

    def prearm_ok(self, flavour: str) -> bool:
        """SYS_STATUS MAV_SYS_STATUS_PREARM_CHECK: ArduPilot's pre-arm checks pass when the bit is
        present and healthy; PX4 sets only the health bit, never the present one (measured on
        PX4 1.15 SITL), so there health alone counts."""
        if flavour == "px4":
            return bool(self.sensors_health & PREARM)
        return bool(self.sensors_health & self.sensors_present & PREARM)

    def waiting_for(self, flavour: str) -> str | None:
        """What the vehicle still lacks before it can arm, in words (None when ready).

        GPS fix first; then, for ArduPilot, an EKF with an absolute position: ArduCopter 4.6.2
        reports its pre-arm checks healthy about 20 s (simulation time) before its EKF leaves
        constant-position mode, and refuses to arm until then ("Arm: Need Position Estimate",
        measured on SITL); then the pre-arm checks themselves."""
        if not self.gps_heard:
            return ("a 3D GPS fix (the vehicle sends no GPS_RAW_INT: a vehicle that does not fly, such as "
                    "`mavplan sim` without --fly, cannot be flown)")
        if self.gps_fix < 3:
            return f"a 3D GPS fix (fix type {self.gps_fix}, {self.satellites} satellites)"
        if flavour == "ardupilot":
            f = self.ekf_flags
            if f is None:
                return "the EKF status"
            if f & MAV.EKF_CONST_POS_MODE or not f & MAV.EKF_POS_HORIZ_ABS or not f & MAV.EKF_POS_VERT_ABS:
                return "the EKF to have an absolute position (it is still initialising)"
        if not self.prearm_ok(flavour):
            said = next((t for _, t in reversed(self.texts) if "prearm" in t.lower() or "preflight" in t.lower()),
                        None)
            return "the pre-arm checks" + (f' ("{said}")' if said else "")
        return None

    def last_text(self, since: float = -math.inf) -> str | None:
        for t, text in reversed(self.texts):
            if t >= since:
                return text
        return None


ARMING_REFUSALS = ("arming denied", "preflight fail", "arm:")  # PX4's and ArduPilot's STATUSTEXT


def _refuses_to_arm(text: str) -> bool:
    return text.lower().startswith(ARMING_REFUSALS)


class Commander:
    """Commands for one vehicle over a link: modes, arming, mission start, message rates."""

    def __init__(self, link, flavour: str, plane: bool = False):
        self.link = link
        self.flavour = flavour
        self.plane = plane
        v = link.vehicle
        self.target = (v.system, v.component)
        self.telemetry = Telemetry(v.system, v.component)
        if v.heartbeat is not None:
            self.telemetry(v.heartbeat, time.monotonic())
        link.observers.append(self.telemetry)

    # ------------------------------------------------------------------ the loop
    def pump(self, timeout: float = 0.05) -> list:
        """Let messages in for up to ``timeout`` s (telemetry updates as they arrive)."""
        msgs = self.link.receive(timeout)
        self.check_link()
        return msgs

    def check_link(self) -> None:
        v = self.link.vehicle
        silent = self.link.vehicle_silent_for()
        if silent > v.lost_after:
            raise MavlinkError(f"the link is lost: no heartbeat from the vehicle for {silent:.1f} s", Failure.LINK_LOST)

    # ------------------------------------------------------------------ commands
    def command(self, cmd: int, *params: float, timeout: float = 1.5, retries: int = 5,
                accept_in_progress: bool = True, patience: float = 0.0) -> int:
        """COMMAND_LONG until its COMMAND_ACK; a refusal raises with the result in words.

        ``patience`` (wall seconds) keeps asking again while the vehicle answers DENIED or
        TEMPORARILY_REJECTED: PX4 denies MAV_CMD_MISSION_START until it has checked a mission
        that has just been uploaded."""
        give_up = time.monotonic() + patience
        said = len(self.telemetry.texts)
        while True:
            try:
                return self._command_once(cmd, params, timeout, retries, accept_in_progress)
            except MavlinkError as exc:
                if time.monotonic() >= give_up or getattr(exc, "result", None) not in (
                        MAV.MAV_RESULT_DENIED, MAV.MAV_RESULT_TEMPORARILY_REJECTED):
                    raise
                if any(_refuses_to_arm(text) for _, text in self.telemetry.texts[said:]):
                    raise  # the vehicle said why it will not arm: asking again will not change that
                end = time.monotonic() + 0.2
                while time.monotonic() < end:
                    self.pump(0.05)

    def _command_once(self, cmd: int, params, timeout: float, retries: int, accept_in_progress: bool) -> int:
        p = list(params) + [0.0] * (7 - len(params))
        for confirmation in range(retries + 1):
            self.link.send(message("COMMAND_LONG", target_system=self.target[0], target_component=self.target[1],
                                   command=cmd, confirmation=confirmation, param1=p[0], param2=p[1], param3=p[2],
                                   param4=p[3], param5=p[4], param6=p[5], param7=p[6]))
            end = time.monotonic() + timeout
            while time.monotonic() < end:
                self.pump(min(0.05, max(0.0, end - time.monotonic())))
                for ack in list(self.telemetry.acks):
                    if int(ack.command) != cmd:
                        continue
                    self.telemetry.acks.remove(ack)
                    result = int(ack.result)
                    if result == MAV.MAV_RESULT_ACCEPTED or (accept_in_progress and result == MAV.MAV_RESULT_IN_PROGRESS):
                        return result
                    said = self.telemetry.last_text(self.telemetry.vehicle_time() - 2.0)
                    extra = f' (the vehicle says: "{said}")' if said else ""
                    err = MavlinkError(f"the vehicle refused {command_name(cmd)}: {command_result_words(result)}{extra}",
                                       Failure.REFUSED)
                    err.result = result
                    raise err
        raise MavlinkError(f"no COMMAND_ACK for {command_name(cmd)} after {retries + 1} tries of {timeout:g} s",
                           Failure.TIMEOUT)

    def set_message_interval(self, msg_id: int, hz: float) -> None:
        """MAV_CMD_SET_MESSAGE_INTERVAL: ``hz`` per second of vehicle time, 0 to stop the stream."""
        interval = -1.0 if hz <= 0 else 1e6 / hz
        self.command(MAV.MAV_CMD_SET_MESSAGE_INTERVAL, float(msg_id), interval, timeout=1.0, retries=3)

    def request_streams(self, rates: dict[int, float]) -> None:
        for msg_id, hz in rates.items():
            try:
                self.set_message_interval(msg_id, hz)
            except MavlinkError as exc:
                if exc.failure is not Failure.REFUSED:
                    raise

    def request_message(self, msg_id: int) -> None:
        self.command(MAV.MAV_CMD_REQUEST_MESSAGE, float(msg_id), timeout=1.0, retries=3)

    def set_param(self, name: str, value: float, param_type: int = MAV.MAV_PARAM_TYPE_INT32,
                  timeout: float = 1.0, retries: int = 3) -> float:
        """PARAM_SET, confirmed by the PARAM_VALUE the vehicle answers with (mavplan.mavlink.params)."""
        from mavplan.mavlink.params import write_param

        return write_param(self.link, name, value, param_type, timeout, retries)

    # ------------------------------------------------------------------ modes
    def mode_number(self, name: str) -> tuple[int, int, int]:
        """(base_mode, custom mode / main mode, sub mode) for a mode name, from pymavlink's tables."""
        from pymavlink import mavutil

        if self.flavour == "px4":
            if name not in mavutil.px4_map:
                raise MavlinkError(f"PX4 has no mode {name!r}", Failure.REFUSED)
            return mavutil.px4_map[name]
        table = mavutil.mode_mapping_apm if self.plane else mavutil.mode_mapping_acm
        by_name = {v: k for k, v in table.items()}
        if name not in by_name:
            raise MavlinkError(f"ArduPilot {'Plane' if self.plane else 'Copter'} has no mode {name!r}", Failure.REFUSED)
        return MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, by_name[name], 0

    def mode_name(self) -> str:
        from pymavlink import mavutil

        t = self.telemetry
        if self.flavour == "px4":
            main, sub = (t.custom_mode >> 16) & 0xFF, (t.custom_mode >> 24) & 0xFF
            for name, (_, m, s) in mavutil.px4_map.items():
                if m == main and (s == sub or main != 4):
                    return name
            return f"mode {main}.{sub}"
        table = mavutil.mode_mapping_apm if self.plane else mavutil.mode_mapping_acm
        return table.get(t.custom_mode, f"mode {t.custom_mode}")

    def set_mode(self, name: str, wait: float = 3.0) -> None:
        """MAV_CMD_DO_SET_MODE, then wait until the HEARTBEAT shows the mode."""
        base, main, sub = self.mode_number(name)
        self.command(MAV.MAV_CMD_DO_SET_MODE, float(base | MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float(main),
                     float(sub))
        end = time.monotonic() + wait
        while time.monotonic() < end:
            if self.mode_name() == name:
                return
            self.pump(0.05)
        raise MavlinkError(f"the vehicle accepted mode {name} but its heartbeat still says {self.mode_name()}",
                           Failure.REFUSED)

    def arm(self, wait: float = 3.0) -> None:
        self.command(MAV.MAV_CMD_COMPONENT_ARM_DISARM, 1.0)
        self.wait_armed(wait)

    def wait_armed(self, wait: float = 3.0) -> None:
        """Until the HEARTBEAT says armed (after a command that arms); raises if it does not."""
        end = time.monotonic() + wait
        while time.monotonic() < end and not self.telemetry.armed:
            self.pump(0.05)
        if not self.telemetry.armed:
            raise MavlinkError("the vehicle accepted arming but its heartbeat does not say armed", Failure.REFUSED)


__all__ = ["Telemetry", "Commander", "Sample", "command_result_words"]
