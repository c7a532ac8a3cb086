"""The steps of a scripted flight (mavplan.fly.session puts them together), and what was flown.

A flight waits for the vehicle to be ready to arm (GPS fix, ArduPilot's EKF, the pre-arm
checks: it says which it is still waiting for), plans from where the vehicle stands
(:mod:`mavplan.fly.plan`), uploads mission, fence and rally points (verified), arms and starts
the mission the way each autopilot expects, and follows MISSION_CURRENT, MISSION_ITEM_REACHED
and GLOBAL_POSITION_INT to the end:

- ArduCopter: GUIDED, arm, MAV_CMD_MISSION_START (in AUTO with SITL's throttle at idle a copter
  never takes off, and disarms 10 s later);
- ArduPlane: AUTO, then arm (it takes off by itself);
- PX4: MAV_CMD_MISSION_START, which arms it too (asked again while PX4 checks a new mission).

A refused command (its COMMAND_ACK in words), a lost link, a fence breach, a disarm before the
end, or the flight time-out (counted in the vehicle's own time) ends the flight with an error,
and mavplan then tries to leave the vehicle safe: RTL, or LAND where RTL is refused, or a
disarm on the ground.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from mavplan.mavlink.control import Commander, Sample
from mavplan.dialect import MAV
from mavplan.mavlink.results import Failure, MavlinkError, TransferResult
from mavplan.mavlink.transfer import Timing
from mavplan.mission.options import MissionOptions

EXIT_FLIGHT_FAILED = 7  # the flight was aborted (fence breach, time-out, disarmed early)
EXIT_CLEARANCE = 8  # flown to the end, but the track came closer than the wingspan to an obstacle
# Wall seconds to keep asking PX4 for MISSION_START while it answers DENIED (a new mission not
# checked yet) or TEMPORARILY_REJECTED (arming refused for now): the vehicle is still disarmed.
PX4_START_PATIENCE_S = 10.0
NO_GPS_WALL_S = 30.0  # a vehicle that has sent no GPS_RAW_INT in this long (streams asked for) never will

STREAMS = {  # messages the flight follows, per second of vehicle time
    MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 10, MAV.MAVLINK_MSG_ID_SYS_STATUS: 2, MAV.MAVLINK_MSG_ID_GPS_RAW_INT: 2,
    MAV.MAVLINK_MSG_ID_MISSION_CURRENT: 2, MAV.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 2,
    MAV.MAVLINK_MSG_ID_HOME_POSITION: 1,
}
ARDUPILOT_STREAMS = {MAV.MAVLINK_MSG_ID_EKF_STATUS_REPORT: 2, MAV.MAVLINK_MSG_ID_FENCE_STATUS: 2}
# PX4 streams these at up to 50 Hz of simulation time on its links; at high SITL speedups a
# Python client falls behind them and misses replies, so they are turned off.
PX4_QUIET = (MAV.MAVLINK_MSG_ID_ATTITUDE, MAV.MAVLINK_MSG_ID_ATTITUDE_QUATERNION, MAV.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
             MAV.MAVLINK_MSG_ID_ATTITUDE_TARGET, MAV.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED,
             MAV.MAVLINK_MSG_ID_POSITION_TARGET_GLOBAL_INT, MAV.MAVLINK_MSG_ID_HIGHRES_IMU,
             MAV.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW, MAV.MAVLINK_MSG_ID_VFR_HUD, MAV.MAVLINK_MSG_ID_ALTITUDE,
             MAV.MAVLINK_MSG_ID_ESTIMATOR_STATUS, MAV.MAVLINK_MSG_ID_VIBRATION, MAV.MAVLINK_MSG_ID_ODOMETRY,
             MAV.MAVLINK_MSG_ID_UTM_GLOBAL_POSITION, MAV.MAVLINK_MSG_ID_BATTERY_STATUS,
             MAV.MAVLINK_MSG_ID_SCALED_IMU, MAV.MAVLINK_MSG_ID_ATTITUDE_QUATERNION,
             MAV.MAVLINK_MSG_ID_PING, MAV.MAVLINK_MSG_ID_RC_CHANNELS, MAV.MAVLINK_MSG_ID_DISTANCE_SENSOR,
             MAV.MAVLINK_MSG_ID_SCALED_PRESSURE, MAV.MAVLINK_MSG_ID_OPEN_DRONE_ID_LOCATION,
             MAV.MAVLINK_MSG_ID_OPEN_DRONE_ID_SYSTEM)
GROUND = MAV.MAV_LANDED_STATE_ON_GROUND


@dataclass
class FlyOptions:
    planner: str = "prm"
    queries: list[int] | None = None  # None: the first
    mission: MissionOptions = field(default_factory=MissionOptions)
    margin: float | None = None  # tracking margin beyond the wingspan (default: by airframe)
    corner_hold_s: float | None = None  # stop this long at corners (default: by airframe)
    timeout_s: float | None = None  # the whole flight, vehicle seconds (default: from the mission)
    ready_timeout_s: float = 300.0  # vehicle seconds to wait until it can arm
    timing: Timing = field(default_factory=Timing)
    seed: int = 0
    params: dict | None = None
    smoothing: object = None
    loiter_turns: float = 1.0  # a flight that ends circling is followed for this many turns
    restore_params: bool = False  # put back every parameter the flight changed, after it
    tick: Callable[[Commander, object], None] | None = None  # (commander, plan) as the flight is followed
    survey: int | None = None  # fly this survey of the scenario (mavplan.fly.survey), not queries


@dataclass
class FlightResult:
    ok: bool
    error: str | None = None
    failure: str | None = None  # "refused" | "link_lost" | "timeout" | "fence_breach" | "aborted" | ...
    exit_code: int = 0
    plan: object = None  # FlightPlan
    uploads: list[TransferResult] = field(default_factory=list)
    track: list[Sample] = field(default_factory=list)
    reached: dict[int, float] = field(default_factory=dict)
    passed: dict[int, float] = field(default_factory=dict)  # seq -> when the mission moved beyond it
    texts: list[tuple[float, str]] = field(default_factory=list)
    armed_at: float | None = None  # vehicle time
    ended_at: float | None = None
    safe_action: str | None = None
    flavour: str = ""
    vehicle: str = ""
    home: tuple[float, float, float] | None = None
    ended_mode: str = ""
    param_changes: object = None  # mavplan.fly.params.ParamChanges
    fence: dict | None = None  # the fence's state after it was enabled (ArduPlane)
    fence_breaches_before: int = 0  # FENCE_STATUS.breach_count at arming
    fence_breaches: int = 0
    fence_breach_status: int = 0
    end_started: float | None = None  # vehicle time the end (loiter, landing) began


Progress = Callable[[str], None]


class FlightError(MavlinkError):
    def __init__(self, message: str, failure: str, exit_code: int = EXIT_FLIGHT_FAILED):
        super().__init__(message, Failure.TIMEOUT)
        self.kind = failure
        self.exit_code = exit_code


def planned_type(scenario, vehicle, say: Progress) -> str:
    """What to plan for: the scenario's vehicle.type where the file gives one, else what the
    vehicle's HEARTBEAT says it is. A disagreement is said, and the scenario wins."""
    from mavplan.errors import MavplanError
    from mavplan.scenario.vehicles import heartbeat_type

    reported = heartbeat_type(vehicle.mav_type)
    if scenario.vehicle.typed:
        planned = scenario.vehicle.type
        if reported is not None and reported != planned:
            say(f"warning: {scenario.file}: vehicle.type is {planned}, but the vehicle reports itself as a "
                f"{reported} ({vehicle.describe()}): the mission is planned for a {planned}")
    else:
        planned = reported or scenario.vehicle.type
    if planned == "vtol":
        raise MavplanError(f"{scenario.file}: mavplan fly does not fly VTOLs (their transitions are not followed); "
                           "upload the mission of mavplan plan instead")
    return planned


def _autopilot(flavour: str) -> str:
    return "px4" if flavour != "ardupilot" else "ardupilot"


def _length(path: np.ndarray) -> float:
    return float(np.sum(np.hypot(*np.diff(path, axis=0).T))) if len(path) > 1 else 0.0


# PX4's RTL_TYPE 2: "Return to a planned mission landing, if available, using the mission path,
# otherwise return to home via the reverse mission path" (PX4 1.15 parameter reference). Its
# default, 0, returns in a straight line, which is what crosses obstacles: the planned mission
# path is free, the line home often is not. RTL_RETURN_ALT and the land parameters are left
# at PX4's defaults: the way back is the mission path, free at the mission's altitude, and
# mavplan never relies on a climb to clear an obstacle.
PX4_PARAMS = {"RTL_TYPE": 2.0}
# ArduPlane's RTL_AUTOLAND 2: "go directly to the landing sequence" (DO_LAND_START); it refuses
# to arm a mission that has one while this is 0.
ARDUPLANE_AUTOLAND = ("RTL_AUTOLAND", 2.0)


def configure(cmd: Commander, say: Progress, changes=None, known: dict | None = None) -> None:
    """Parameters that make the autopilot's own returns follow planned paths (PX4), and let
    ArduPlane arm a mission with a landing sequence: it will not while RTL_AUTOLAND is 0 ("Arm:
    DO_LAND_START set and RTL_AUTOLAND disabled", ArduPlane 4.6), a mission already on board
    included. Before the pre-arm checks are waited for."""
    if cmd.flavour == "ardupilot" and cmd.plane:
        from mavplan.fly.params import ParamChanges

        name, value = ARDUPLANE_AUTOLAND
        why = "an RTL goes to the mission's landing sequence, where it has one"
        try:
            if (changes if changes is not None else ParamChanges()).set(cmd, name, value, why, known) is not None:
                say(f"set {name} = {value:g} ({why})")
                if known is not None:
                    known[name] = value
        except MavlinkError as exc:
            say(f"could not set {name}: {exc}")
    if cmd.flavour != "px4":
        return
    for name, value in PX4_PARAMS.items():
        try:
            cmd.set_param(name, value)
            say(f"set {name} = {value:g} (return along the mission path, not a straight line)")
        except MavlinkError as exc:
            say(f"could not set {name}: {exc}")


def wait_ready(cmd: Commander, timeout_s: float, say: Progress) -> None:
    """Until the vehicle can arm; says what it is still waiting for when that changes."""
    t = cmd.telemetry
    began = time.monotonic()
    wall_end = began + max(timeout_s, 30.0)  # a vehicle whose clock does not run
    start_vt = None
    last = None
    quiet_until = time.monotonic() + 0.5  # the first telemetry takes a moment to arrive
    while True:
        cmd.pump(0.1)
        if t.position is not None and start_vt is None:
            start_vt = t.vehicle_time()
        missing = t.waiting_for(cmd.flavour)
        if t.position is None:
            missing = missing or "its position (GLOBAL_POSITION_INT)"
        if missing is None:
            return
        if missing != last and time.monotonic() >= quiet_until:
            say(f"waiting for {missing}")
            last = missing
        vt = t.vehicle_time()
        silent_gps = not t.gps_heard and time.monotonic() - began > NO_GPS_WALL_S
        if (start_vt is not None and vt - start_vt > timeout_s) or time.monotonic() > wall_end or silent_gps:
            waited = time.monotonic() - began if silent_gps else timeout_s
            raise FlightError(f"the vehicle was not ready to arm after {waited:.0f} s: still waiting for {missing}",
                              "not_ready")


def start(cmd: Commander) -> None:
    """Arm and start the mission the way the autopilot expects (see the module docstring)."""
    if cmd.flavour == "ardupilot" and cmd.plane:
        # from the first item, whatever the last flight left current: after a landing ArduPlane
        # stays "in landing sequence" and refuses to arm ("Arm: In landing sequence")
        try:
            cmd.command(MAV.MAV_CMD_DO_SET_MISSION_CURRENT, 1.0, 1.0)
        except MavlinkError as exc:
            if getattr(exc, "result", None) != MAV.MAV_RESULT_UNSUPPORTED:
                raise
        cmd.set_mode("AUTO")
        cmd.arm()
    elif cmd.flavour == "ardupilot":
        cmd.set_mode("GUIDED")
        cmd.arm()
        cmd.command(MAV.MAV_CMD_MISSION_START, 0, 0)
    else:
        # PX4's MISSION_START switches to AUTO.MISSION and arms as well (Commander). Arming first
        # would start PX4's auto-disarm timer (COM_DISARM_PRFLT, 10 s of vehicle time: 1.4 s of
        # wall time at speedup 7) while PX4 still denies MISSION_START for a mission it has not
        # checked yet; disarmed, asking again costs nothing.
        cmd.command(MAV.MAV_CMD_MISSION_START, 0, 0, patience=PX4_START_PATIENCE_S)
        cmd.wait_armed()


def default_timeout(plan, scenario, loiter_turns: float = 1.0) -> float:
    """Vehicle seconds the flight may take: twice the estimate (with the loiter turns it is
    followed for), plus a minute."""
    speed = max(plan.planning_scenario.vehicle.speed, 0.5)
    stops = int(np.sum(np.asarray([it.param1 for it in plan.mission.mission
                                   if it.command == MAV.MAV_CMD_NAV_WAYPOINT]) > 0))
    climb = 2 * scenario.vehicle.altitude / 1.5
    estimate = 2 * _length(plan.path) / speed + stops * (plan.corner_hold_s + 4) + climb + 30
    end = getattr(plan, "end", None)
    if end is not None and end.kind == "loiter":
        estimate += loiter_turns * 2 * np.pi * end.flown[1] / speed
    return 2 * estimate + 60


def follow(cmd: Commander, plan, timeout_s: float, say: Progress, loiter_turns: float = 1.0,
           result: FlightResult | None = None, tick: Callable[[Commander, object], None] | None = None) -> None:
    """Until the mission's end (for a plane that ends circling: ``loiter_turns`` turns round
    the loiter's centre); raises FlightError on a breach, an early disarm or the time-out.
    ``tick`` is called with the commander and the plan at every turn of the loop."""
    t = cmd.telemetry
    items = plan.mission.mission
    last_wp = max(i for i, it in enumerate(items) if it.command == MAV.MAV_CMD_NAV_WAYPOINT)
    end = items[-1].command
    started = t.vehicle_time()
    took_off = False
    shown = None
    progress = _ProgressLine(plan, items)
    circling = _Turns(plan.scenario.frame.to_local(items[-1].x, items[-1].y)) \
        if end == MAV.MAV_CMD_NAV_LOITER_UNLIM else None
    while True:
        cmd.pump(0.05)
        if tick is not None:
            tick(cmd, plan)
        now = t.vehicle_time()
        if t.mission_current == len(items) - 1 and result is not None and result.end_started is None:
            result.end_started = now
        if t.position is not None and t.position.alt_rel > 1.0:
            took_off = True
        done_wps = last_wp in t.reached or last_wp in t.passed
        breach = fence_breach(t)
        if breach:
            raise FlightError(f"fence breach: {breach}", "fence_breach")
        if took_off and not t.armed:
            if done_wps and end in (MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH, MAV.MAV_CMD_NAV_LAND):
                if end == MAV.MAV_CMD_NAV_LAND:  # touchdown ends the landing (ArduPlane reports no reach)
                    t.passed.setdefault(len(items) - 1, now)
                return  # landed and disarmed at the end
            said = t.last_text(now - 5)
            raise FlightError(f"the vehicle disarmed before the end of the mission (at item "
                              f"{t.mission_current} of {len(items)})" + (f': "{said}"' if said else ""), "aborted")
        if end == MAV.MAV_CMD_NAV_LOITER_UNLIM:
            if done_wps and t.position is not None and t.mission_current == len(items) - 1 and circling is not None:
                if circling.add(plan.scenario.frame.to_local(t.position.lat, t.position.lon)) >= loiter_turns:
                    return  # circled the loiter's centre as often as asked: the flight is over
                if circling.started is None:
                    circling.started = now
                elif now - circling.started > _loiter_patience(plan, loiter_turns):
                    return  # a vehicle that holds there instead of circling (a multicopter)
        elif done_wps and end not in (MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH, MAV.MAV_CMD_NAV_LAND):
            return  # --end none: the vehicle holds at the last waypoint
        if done_wps and cmd.plane and cmd.mode_name() == "RTL":
            return  # ArduPlane loiters over home after its RTL; the flight is over
        if now - started > timeout_s:
            raise FlightError(f"the flight took longer than {timeout_s:.0f} s of vehicle time (at item "
                              f"{t.mission_current} of {len(items)})", "timeout")
        text = progress.text(t)
        if text is not None and text != shown:
            say(text)
            shown = text


def _loiter_patience(plan, turns: float) -> float:
    """Vehicle seconds to wait for ``turns`` turns of the loiter: three times what they take."""
    end = getattr(plan, "end", None)
    radius = end.flown[1] if end is not None and end.kind == "loiter" else float(abs(plan.mission.mission[-1].param3) or 80.0)
    return 3.0 * turns * 2 * np.pi * radius / max(plan.planning_scenario.vehicle.speed, 1.0) + 10.0


class _Turns:
    """Turns flown round a centre, counted from the first position given."""

    def __init__(self, centre):
        self.centre = np.asarray(centre, float).reshape(2)
        self.angle = 0.0
        self.last: float | None = None
        self.started: float | None = None  # vehicle time the loiter began

    def add(self, xy) -> float:
        d = np.asarray(xy, float).reshape(2) - self.centre
        a = float(np.arctan2(d[1], d[0]))
        if self.last is not None:
            self.angle += (a - self.last + np.pi) % (2 * np.pi) - np.pi
        self.last = a
        return abs(self.angle) / (2 * np.pi)


class _ProgressLine:
    """The "item N of M, D m to go" line, worked out at most 10 times a second of wall time (or
    at once when the item changes): telemetry can arrive far faster than anyone reads, and each
    line costs two geodetic conversions."""

    PERIOD_S = 0.1

    def __init__(self, plan, items):
        self.frame = plan.scenario.frame
        self.items = items
        self.targets: dict[int, np.ndarray] = {}
        self.last: tuple[float, int | None] = (-1e9, None)

    def text(self, t) -> str | None:
        cur = t.mission_current
        wall = time.monotonic()
        if cur == self.last[1] and wall - self.last[0] < self.PERIOD_S:
            return None
        self.last = (wall, cur)
        items = self.items
        if cur is None or t.position is None or not 0 <= cur < len(items):
            return "starting"
        it = items[cur]
        if it.command in (MAV.MAV_CMD_NAV_WAYPOINT, MAV.MAV_CMD_NAV_TAKEOFF, MAV.MAV_CMD_NAV_LAND):
            if cur not in self.targets:
                self.targets[cur] = np.asarray(self.frame.to_local(it.x, it.y), float).reshape(2)
            here = np.asarray(self.frame.to_local(t.position.lat, t.position.lon), float).reshape(2)
            togo = float(np.hypot(*(self.targets[cur] - here)))
            return f"item {cur} of {len(items) - 1}, {togo:.0f} m to go"
        return f"item {cur} of {len(items) - 1}"


def fence_breach(t) -> str | None:
    if t.fence_breach:
        return f"FENCE_STATUS breach_status {t.fence_breach}"
    for _, text in t.texts[-5:]:
        low = text.lower()
        if ("fence" in low and ("breach" in low or "violat" in low)) or "geofence" in low and "breach" in low:
            return f'the vehicle says "{text}"'
    return None


def make_safe(cmd: Commander, say: Progress) -> str:
    """Leave the vehicle as safe as can be: on the ground, disarm; in the air, RTL (or LAND)."""
    t = cmd.telemetry
    try:
        on_ground = t.landed_state == GROUND or (t.position is not None and t.position.alt_rel < 0.3)
        if on_ground:
            cmd.command(MAV.MAV_CMD_COMPONENT_ARM_DISARM, 0.0, timeout=1.0, retries=2)
            say("disarmed on the ground")
            return "disarmed"
        # ArduCopter's SMART_RTL retraces the path it flew (which was planned), where RTL flies
        # straight home; PX4's RTL follows the mission path back (RTL_TYPE 2, set above).
        modes = ("SMART_RTL", "RTL", "LAND") if cmd.flavour == "ardupilot" and not cmd.plane else ("RTL", "LAND")
        for mode in modes:
            try:
                cmd.set_mode(mode)
                say(f"commanded {mode} to leave the vehicle safe")
                return mode
            except MavlinkError:
                continue
    except MavlinkError as exc:
        return f"tried to make it safe, but: {exc}"
    return "tried RTL and LAND; both were refused"


__all__ = ["FlyOptions", "FlightResult", "FlightError", "wait_ready", "start", "follow", "make_safe", "configure",
           "planned_type", "default_timeout", "EXIT_FLIGHT_FAILED", "EXIT_CLEARANCE"]
