"""The simulated vehicle's flight: modes, arming, commands, and flying the stored mission.

:class:`SimAutopilot` answers COMMAND_LONG the way ArduPilot or PX4 does (modes, arming and its
refusals, MAV_CMD_MISSION_START, message intervals), flies the mission in the
:class:`~mavplan.mavlink.server.MissionStore` with a simple kinematic model, and streams
HEARTBEAT (with the mode), GLOBAL_POSITION_INT, SYS_STATUS, GPS_RAW_INT, MISSION_CURRENT,
MISSION_ITEM_REACHED, EXTENDED_SYS_STATE, HOME_POSITION and FENCE_STATUS.

It is a test double, not a flight simulator. It models: a copter that climbs, flies straight
legs at the mission speed with limited acceleration and stops where a waypoint has a hold
time; a plane at constant airspeed with a minimum turn radius; RTL (straight home, then land;
a plane loiters over home), LAND, the uploaded geofence (a breach switches to RTL), GPS and
pre-arm readiness some seconds after boot. It does not model attitude, wind, sensors, EKF
behaviour, batteries, terrain, or the autopilots' path shaping (S-curves, L1): the tracks it
flies are the planned polylines, so clearance on real tracks is proved on SITL, not here.
"""

from __future__ import annotations

import math

import numpy as np

from mavplan.frame import GeoPoint, LocalFrame
from mavplan.dialect import MAV, message
from mavplan.mavlink.sim.flight_config import FlightConfig
from mavplan.mavlink.sim.motion import VehicleMotion
from mavplan.mavlink.sim.telemetry import VehicleTelemetry
from mavplan.mission.fence_items import fence_shapes
from mavplan.mission.model import FENCE, MISSION

STREAM_DEFAULTS = {  # Hz of simulation time before a ground station asks for anything
    "ardupilot": {},  # ArduPilot sends almost nothing but HEARTBEAT until streams are requested
    "px4": {MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 5, MAV.MAVLINK_MSG_ID_SYS_STATUS: 1,
            MAV.MAVLINK_MSG_ID_GPS_RAW_INT: 1, MAV.MAVLINK_MSG_ID_MISSION_CURRENT: 1,
            MAV.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 1, MAV.MAVLINK_MSG_ID_HOME_POSITION: 0.5},
}
PX4_MISSION_CHECK_S = 0.5  # PX4 denies MISSION_START this long after an upload (its feasibility check)
PX4_MODES = {"LOITER": (4, 3), "MISSION": (4, 4), "RTL": (4, 5), "LAND": (4, 6), "TAKEOFF": (4, 2),
             "POSCTL": (3, 0), "MANUAL": (1, 0)}
COPTER_MODES = {"STABILIZE": 0, "AUTO": 3, "GUIDED": 4, "LOITER": 5, "RTL": 6, "LAND": 9}
PLANE_MODES = {"MANUAL": 0, "AUTO": 10, "RTL": 11, "LOITER": 12, "GUIDED": 15}


class SimAutopilot(VehicleMotion, VehicleTelemetry):
    """Vehicle state and behaviour; the endpoint feeds it commands and the clock."""

    def __init__(self, flavour: str, store, home: GeoPoint, sysid: int, config: FlightConfig = FlightConfig()):
        self.flavour = flavour
        self.store = store
        self.home = home
        self.sysid = sysid
        self.cfg = config
        self.frame = LocalFrame(home)
        self.pos = np.zeros(2)  # local metres from home
        self.alt = 0.0  # above home
        self.vel = np.zeros(2)
        self.heading = math.radians(90.0 - config.heading_deg)  # radians, east = 0, counter-clockwise
        self.armed = False
        if flavour == "ardupilot":
            self.mode = "MANUAL" if config.plane else "STABILIZE"
        else:
            self.mode = "LOITER"  # PX4 boots into AUTO.LOITER (Hold)
        self.landed = True
        self.mission_running = False
        self.current = 0  # mission seq being flown
        self.reached_sent: set[int] = set()
        self.hold_until: float | None = None
        self.speed = config.speed if not config.plane else config.cruise
        self.armed_at: float | None = None
        self.rates = dict(STREAM_DEFAULTS[flavour])
        self.next_send: dict[int, float] = {}
        self.out: list = []
        self.vanished = False
        self.fence_breached = 0
        self.fence_enabled = True
        self.last_t = 0.0
        self.rtl_phase = "none"  # "climb" | "return" | "land" | "loiter"
        self.drifted = False
        self.completed = False
        self._store_changes = store.changes
        self.mission_checked_at = 0.0  # PX4: when its check of the newest mission is done

    # ------------------------------------------------------------------ helpers
    def _text(self, text: str, severity: int = MAV.MAV_SEVERITY_INFO) -> None:
        self.out.append(message("STATUSTEXT", severity=severity, text=text.encode()[:50]))

    def custom_mode(self) -> int:
        if self.flavour == "px4":
            main, sub = PX4_MODES.get(self.mode, (4, 3))
            return (main << 16) | (sub << 24)
        return (PLANE_MODES if self.cfg.plane else COPTER_MODES).get(self.mode, 0)

    def ready(self, now: float) -> bool:
        return now >= self.cfg.ready_s

    def mission_items(self) -> list:
        items = self.store.lists[MISSION]
        return items

    # ------------------------------------------------------------------ commands
    def handle_command(self, msg, partner, now: float) -> list:
        cmd = int(msg.command)
        result = self._command(cmd, [msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6,
                                     msg.param7], now)
        ack = message("COMMAND_ACK", command=cmd, result=result, target_system=partner[0],
                      target_component=partner[1])
        out, self.out = self.out, []
        # ArduPilot and PX4 both explain a refusal in a STATUSTEXT sent with it
        return out + [ack] if result != MAV.MAV_RESULT_ACCEPTED else [ack] + out

    def _command(self, cmd: int, p: list[float], now: float) -> int:
        if cmd == MAV.MAV_CMD_SET_MESSAGE_INTERVAL:
            msg_id, interval = int(p[0]), p[1]
            if interval < 0:
                self.rates.pop(msg_id, None)
            elif interval > 0:
                self.rates[msg_id] = 1e6 / interval
            return MAV.MAV_RESULT_ACCEPTED
        if cmd == MAV.MAV_CMD_REQUEST_MESSAGE:
            m = self._stream_message(int(p[0]), now)
            if m is None:
                return MAV.MAV_RESULT_UNSUPPORTED
            self.out.append(m)
            return MAV.MAV_RESULT_ACCEPTED
        if cmd == MAV.MAV_CMD_DO_SET_MODE:
            return self._set_mode(p, now)
        if cmd == MAV.MAV_CMD_COMPONENT_ARM_DISARM:
            return self._arm(p[0] > 0.5, p[1] == 21196, now)
        if cmd == MAV.MAV_CMD_MISSION_START:
            self._note_new_mission(now)
            if self.flavour == "px4" and now < self.mission_checked_at:
                return MAV.MAV_RESULT_DENIED  # PX4's navigator has not checked the new mission yet
            if not self.mission_items():
                self._text("Mission: no mission", MAV.MAV_SEVERITY_WARNING)
                return MAV.MAV_RESULT_FAILED
            if self.flavour == "ardupilot" and not self.armed:
                return MAV.MAV_RESULT_FAILED
            if self.flavour == "px4" and not self.armed:
                # PX4's Commander switches to AUTO.MISSION and arms (VEHICLE_CMD_MISSION_START):
                # a refused arming makes it TEMPORARILY_REJECTED, and the mode stays as it was.
                before = self.mode
                self._enter("MISSION", now)
                if self._arm(True, False, now) != MAV.MAV_RESULT_ACCEPTED:
                    self._enter(before, now)
                    return MAV.MAV_RESULT_TEMPORARILY_REJECTED
                return MAV.MAV_RESULT_ACCEPTED
            self._enter("AUTO" if self.flavour == "ardupilot" else "MISSION", now)
            return MAV.MAV_RESULT_ACCEPTED
        if cmd == MAV.MAV_CMD_DO_FENCE_ENABLE:
            self.fence_enabled = p[0] > 0.5
            return MAV.MAV_RESULT_ACCEPTED
        if cmd == MAV.MAV_CMD_DO_SET_MISSION_CURRENT and self.flavour == "ardupilot" and not self.mission_running:
            return MAV.MAV_RESULT_ACCEPTED  # the mission starts from its first item when armed here anyway
        if cmd == MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            self._enter("RTL", now)
            return MAV.MAV_RESULT_ACCEPTED
        if cmd == MAV.MAV_CMD_NAV_LAND:
            self._enter("LAND", now)
            return MAV.MAV_RESULT_ACCEPTED
        return MAV.MAV_RESULT_UNSUPPORTED

    def _note_new_mission(self, now: float) -> None:
        if self.store.changes != self._store_changes:
            self._store_changes = self.store.changes
            self.mission_checked_at = now + PX4_MISSION_CHECK_S

    def _set_mode(self, p: list[float], now: float) -> int:
        if self.flavour == "px4":
            main, sub = int(p[1]), int(p[2])
            name = next((n for n, (m, s) in PX4_MODES.items() if m == main and (s == sub or main != 4)), None)
        else:
            table = PLANE_MODES if self.cfg.plane else COPTER_MODES
            name = next((n for n, v in table.items() if v == int(p[1])), None)
        if name is None:
            return MAV.MAV_RESULT_UNSUPPORTED if self.flavour == "px4" else MAV.MAV_RESULT_FAILED
        if name in ("AUTO", "MISSION") and not self.mission_items():
            self._text("Mission: no mission", MAV.MAV_SEVERITY_WARNING)
            return MAV.MAV_RESULT_FAILED if self.flavour == "ardupilot" else MAV.MAV_RESULT_DENIED
        self._enter(name, now)
        return MAV.MAV_RESULT_ACCEPTED

    def _arm(self, arm: bool, force: bool, now: float) -> int:
        if not arm:
            if not self.landed and not force:
                self._text("Disarm: not landed", MAV.MAV_SEVERITY_WARNING)
                return MAV.MAV_RESULT_FAILED
            self._disarm("commanded")
            return MAV.MAV_RESULT_ACCEPTED
        if self.armed:
            return MAV.MAV_RESULT_ACCEPTED
        reason = self.cfg.faults.refuse_arm
        if reason is None and not self.ready(now):
            reason = "Need Position Estimate" if self.flavour == "ardupilot" else "No valid position estimate"
        if reason is None and self.flavour == "ardupilot" and not self.cfg.plane and self.mode in ("AUTO", "RTL", "LAND"):
            reason = "Mode not armable"
        if reason is not None:
            if self.flavour == "ardupilot":
                self._text(f"Arm: {reason}", MAV.MAV_SEVERITY_CRITICAL)
                return MAV.MAV_RESULT_FAILED
            self._text(f"Arming denied: {reason}", MAV.MAV_SEVERITY_CRITICAL)
            return MAV.MAV_RESULT_DENIED
        self.armed = True
        self.armed_at = now
        self._text("Arming motors" if self.flavour == "ardupilot" else "Armed by external command")
        if (self.cfg.plane and self.mode == "AUTO") or self.mode == "MISSION":
            self._start_mission(now)  # ArduPlane and PX4 start flying when armed in mission mode
        return MAV.MAV_RESULT_ACCEPTED

    def _disarm(self, why: str) -> None:
        self.armed = False
        self.mission_running = False
        self._text("Disarming motors" if self.flavour == "ardupilot" else f"Disarmed by {why}")

    def _enter(self, mode: str, now: float) -> None:
        self.mode = mode
        if mode in ("AUTO", "MISSION"):
            self._start_mission(now)
        elif mode == "RTL":
            self.mission_running = False
            self.rtl_phase = "return"
            self._text("Returning to launch" if self.flavour == "px4" else "RTL")
        elif mode == "LAND":
            self.mission_running = False
            self.rtl_phase = "land"

    def _start_mission(self, now: float) -> None:
        if not self.armed:
            return  # PX4 and ArduPlane start flying when armed in mission mode
        self.mission_running = True
        items = self.mission_items()
        first = 1 if self.store.flavour.home_at_seq0 else 0
        if self.current < first or self.current >= len(items):
            self.current = first
        self.reached_sent = set()
        self._text("Executing Mission" if self.flavour == "px4" else f"Mission: {self.current} ")

    # ------------------------------------------------------------------ time steps
    def update(self, now: float) -> list:
        dt = max(0.0, min(now - self.last_t, 0.2))
        self.last_t = now
        self._note_new_mission(now)
        f = self.cfg.faults
        if f.vanish_after_s is not None and self.armed_at is not None and now - self.armed_at >= f.vanish_after_s:
            self.vanished = True
            return []
        steps = max(1, int(math.ceil(dt / 0.05)))
        for _ in range(steps):
            self._step(dt / steps, now)
        self._check_fence(now)
        self._streams(now)
        out, self.out = self.out, []
        return out

    def _step(self, dt: float, now: float) -> None:
        if not self.armed or dt <= 0:
            return
        if self.mission_running:
            self._fly_mission(dt, now)
        elif self.mode == "RTL":
            self._fly_rtl(dt, now)
        elif self.mode == "LAND":
            self._descend(dt)
        elif self.cfg.plane and not self.landed:
            self._loiter(self.pos, dt)

    def _fly_mission(self, dt: float, now: float) -> None:
        items = self.mission_items()
        if self.current >= len(items):
            return
        it = items[self.current]
        c = it.command
        if c in (MAV.MAV_CMD_NAV_TAKEOFF, MAV.MAV_CMD_NAV_VTOL_TAKEOFF):
            self.landed = False
            target_alt = it.z if it.frame != MAV.MAV_FRAME_GLOBAL else it.z - self.home.alt
            if self.cfg.plane:
                self._move_plane(self.pos + 1000 * np.array([math.cos(self.heading), math.sin(self.heading)]), dt)
            self.alt = min(target_alt, self.alt + self.cfg.climb * dt)
            if self.alt >= target_alt - 0.1:
                # ArduCopter 4.6 moves on from NAV_TAKEOFF without a MISSION_ITEM_REACHED
                self._reached(now, report=self.flavour == "px4" or self.cfg.plane)
        elif c == MAV.MAV_CMD_DO_CHANGE_SPEED:
            if it.param2 > 0:
                self.speed = float(it.param2)
            self._reached(now, nav=False)
        elif c in (MAV.MAV_CMD_NAV_WAYPOINT, MAV.MAV_CMD_NAV_LOITER_TIME, MAV.MAV_CMD_NAV_SPLINE_WAYPOINT):
            target = self._xy(it)
            drift = self.cfg.faults.drift
            if drift and not self.drifted and self.current == drift[0]:
                self.drifted = True
                d = target - self.pos
                n = np.array([-d[1], d[0]]) / max(np.hypot(*d), 1e-9)
                self.pos = self.pos + drift[1] * n
            self._alt_towards(it, dt)
            if self.hold_until is not None:
                if now >= self.hold_until:
                    self.hold_until = None
                    self._reached(now)
                return
            if self.cfg.plane:
                arrived = self._move_plane(target, dt)
            else:
                stop = it.param1 > 0 or self._next_nav_is_last_or_end()
                arrived = self._move_copter(target, dt, stop)
            if arrived:
                hold = it.param1 if c == MAV.MAV_CMD_NAV_WAYPOINT and not self.cfg.plane else 0.0
                if hold > 0:
                    self.hold_until = now + hold
                else:
                    self._reached(now)
        elif c == MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            self.mode = "RTL" if self.flavour == "px4" else self.mode  # PX4 switches to AUTO.RTL
            self._fly_rtl(dt, now, in_mission=True)
        elif c in (MAV.MAV_CMD_NAV_LAND, MAV.MAV_CMD_NAV_VTOL_LAND):
            target = self._xy(it)
            if np.hypot(*(target - self.pos)) > self.cfg.accept_m and not self.cfg.plane:
                self._move_copter(target, dt, True)
            else:
                self._descend(dt)
                if self.landed:
                    # ArduPlane never verifies NAV_LAND (it stays on it, landed, until disarmed):
                    # no MISSION_ITEM_REACHED for it, as on ArduPlane 4.6 SITL
                    self._reached(now, report=not (self.cfg.plane and self.flavour == "ardupilot"))
        else:
            self._reached(now, nav=False)  # other DO commands: nothing to fly

    def _next_nav_is_last_or_end(self) -> bool:
        items = self.mission_items()
        nxt = self.current + 1
        while nxt < len(items) and items[nxt].command >= 100 and items[nxt].command != MAV.MAV_CMD_DO_LAND_START:
            nxt += 1
        return nxt >= len(items) or items[nxt].command in (MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH, MAV.MAV_CMD_NAV_LAND)

    def _reached(self, now: float, nav: bool = True, report: bool = True) -> None:
        seq = self.current
        if seq not in self.reached_sent:
            self.reached_sent.add(seq)
            if report and (nav or self.flavour == "ardupilot"):
                self.out.append(message("MISSION_ITEM_REACHED", seq=seq))
        self.current += 1
        items = self.mission_items()
        if self.current >= len(items):
            self.mission_running = False
            self.completed = True
            self._text("Mission complete" if self.flavour == "px4" else "Mission complete, hovering")
            if self.cfg.plane:
                self._enter("RTL", now)
        self.out.append(self._mission_current())

    def _fly_rtl(self, dt: float, now: float, in_mission: bool = False) -> None:
        if self.cfg.plane:
            if np.hypot(*self.pos) > self.cfg.turn_radius * 1.5:
                self._move_plane(np.zeros(2), dt)
            else:
                self._loiter(np.zeros(2), dt)
            return
        if self.rtl_phase in ("none", "return") and self.cfg.rtl_alt is not None and self.alt < self.cfg.rtl_alt:
            self.alt = min(self.cfg.rtl_alt, self.alt + self.cfg.climb * dt)
            return
        if np.hypot(*self.pos) > 0.3 and self.rtl_phase != "land":
            self.rtl_phase = "return"
            self._move_copter(np.zeros(2), dt, True)
            return
        self.rtl_phase = "land"
        self._descend(dt)
        if self.landed and in_mission and self.flavour == "ardupilot":
            self._reached(now)

    def _descend(self, dt: float) -> None:
        self.vel = np.zeros(2)
        self.alt = max(0.0, self.alt - self.cfg.descend * dt)
        if self.alt <= 0.0 and not self.landed:
            self.landed = True
            self._text("Landing detected" if self.flavour == "px4" else "Land complete")
            self._disarm("landing")
            self.mode = "LOITER" if self.flavour == "px4" else self.mode

    # ------------------------------------------------------------------ fence
    def _check_fence(self, now: float) -> None:
        if not self.fence_enabled or not self.armed or self.landed or self.fence_breached:
            return
        import shapely

        x, y = float(self.pos[0]), float(self.pos[1])
        for inclusion, shape in self._fence_shapes():
            if isinstance(shape, tuple):  # a circle: centre and radius
                inside = math.hypot(x - shape[0], y - shape[1]) < shape[2]
            else:
                inside = bool(shapely.contains_xy(shape, x, y))
            if inside != inclusion:
                self.fence_breached = 1
                self._text("Fence Breach" if self.flavour == "ardupilot" else "Geofence breach: RTL",
                           MAV.MAV_SEVERITY_CRITICAL)
                self._enter("RTL", now)
                return

    def _fence_shapes(self) -> list:
        """The stored fence as (inclusion, prepared shape in local metres): built once per upload,
        since the vehicle asks where it is against it at every step."""
        items = self.store.lists[FENCE]
        if getattr(self, "_fence_cache", (None,))[0] is not items:
            import shapely

            try:
                shapes = fence_shapes(items)
            except Exception:  # noqa: BLE001 - a malformed fence is not enforced
                shapes = []
            local = []
            for s in shapes:
                if s.kind == "polygon":
                    lat, lon = np.asarray(s.points, float).T
                    geom = shapely.Polygon(self.frame.to_local(lat, lon))
                    shapely.prepare(geom)
                else:
                    cx, cy = np.asarray(self.frame.to_local(*s.center), float).reshape(2)
                    geom = (float(cx), float(cy), s.radius)
                local.append((s.inclusion, geom))
            self._fence_cache = (items, local)
        return self._fence_cache[1]


__all__ = ["SimAutopilot"]
