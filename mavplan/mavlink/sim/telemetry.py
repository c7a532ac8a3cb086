"""What the simulated vehicle says of itself: HEARTBEAT with its mode and armed state, and the
streams a ground station asks for (GLOBAL_POSITION_INT, SYS_STATUS, GPS_RAW_INT, EKF_STATUS_REPORT,
MISSION_CURRENT, EXTENDED_SYS_STATE, HOME_POSITION, FENCE_STATUS) at their rates."""

from __future__ import annotations

import math

from mavplan.dialect import MAV, message


class VehicleTelemetry:
    """Builds the vehicle's messages from its state (kept by SimAutopilot)."""

    def heartbeat(self):
        base = MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (MAV.MAV_MODE_FLAG_SAFETY_ARMED if self.armed else 0)
        mav_type = MAV.MAV_TYPE_FIXED_WING if self.cfg.plane else MAV.MAV_TYPE_QUADROTOR
        autopilot = MAV.MAV_AUTOPILOT_PX4 if self.flavour == "px4" else MAV.MAV_AUTOPILOT_ARDUPILOTMEGA
        state = MAV.MAV_STATE_ACTIVE if self.armed else MAV.MAV_STATE_STANDBY
        return MAV.MAVLink_heartbeat_message(mav_type, autopilot, base, self.custom_mode(), state, 3)

    def _mission_current(self):
        n = len(self.mission_items())
        state = 5 if self.completed else 3 if self.mission_running else 2 if n else 1
        return message("MISSION_CURRENT", seq=min(self.current, max(n - 1, 0)), total=n, mission_state=state)

    def _streams(self, now: float) -> None:
        for msg_id, hz in self.rates.items():
            if hz <= 0:
                continue
            due = self.next_send.get(msg_id, 0.0)
            if now >= due:
                self.next_send[msg_id] = now + 1.0 / hz
                m = self._stream_message(msg_id, now)
                if m is not None:
                    self.out.append(m)

    def _stream_message(self, msg_id: int, now: float):
        ms = int(now * 1000)
        if msg_id == MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
            lat, lon = self.frame.to_geodetic(self.pos)
            return message("GLOBAL_POSITION_INT", time_boot_ms=ms, lat=int(round(float(lat) * 1e7)),
                           lon=int(round(float(lon) * 1e7)), alt=int((self.home.alt + self.alt) * 1000),
                           relative_alt=int(self.alt * 1000), vx=int(self.vel[1] * 100), vy=int(self.vel[0] * 100),
                           vz=0, hdg=int(math.degrees(math.pi / 2 - self.heading) % 360 * 100))
        if msg_id == MAV.MAVLINK_MSG_ID_SYS_STATUS:
            ok = self.ready(now)  # a refused arm passes the pre-arm checks and fails at arming
            bits = MAV.MAV_SYS_STATUS_PREARM_CHECK
            present = bits if self.flavour == "ardupilot" else 0  # PX4 sets only the health bit
            return message("SYS_STATUS", onboard_control_sensors_present=present,
                           onboard_control_sensors_enabled=present, onboard_control_sensors_health=bits if ok else 0,
                           load=100, voltage_battery=12600, current_battery=-1, battery_remaining=100)
        if msg_id == MAV.MAVLINK_MSG_ID_GPS_RAW_INT:
            lat, lon = self.frame.to_geodetic(self.pos)
            fix = 3 if now >= min(1.0, self.cfg.ready_s) else 1
            return message("GPS_RAW_INT", time_usec=int(now * 1e6), fix_type=fix, lat=int(float(lat) * 1e7),
                           lon=int(float(lon) * 1e7), alt=int((self.home.alt + self.alt) * 1000), eph=100, epv=100,
                           vel=0, cog=0, satellites_visible=10 if fix >= 3 else 3)
        if msg_id == MAV.MAVLINK_MSG_ID_EKF_STATUS_REPORT:
            flags = 0x33F if self.ready(now) else 0xA7
            return message("EKF_STATUS_REPORT", flags=flags)
        if msg_id == MAV.MAVLINK_MSG_ID_MISSION_CURRENT:
            return self._mission_current()
        if msg_id == MAV.MAVLINK_MSG_ID_EXTENDED_SYS_STATE:
            landed = MAV.MAV_LANDED_STATE_ON_GROUND if self.landed else MAV.MAV_LANDED_STATE_IN_AIR
            return message("EXTENDED_SYS_STATE", vtol_state=0, landed_state=landed)
        if msg_id == MAV.MAVLINK_MSG_ID_HOME_POSITION:
            return message("HOME_POSITION", latitude=int(self.home.lat * 1e7), longitude=int(self.home.lon * 1e7),
                           altitude=int(self.home.alt * 1000), q=[1.0, 0.0, 0.0, 0.0])
        if msg_id == MAV.MAVLINK_MSG_ID_FENCE_STATUS:
            return message("FENCE_STATUS", breach_status=self.fence_breached, breach_count=self.fence_breached)
        return None


__all__ = ["VehicleTelemetry"]
