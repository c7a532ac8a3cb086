"""How fast a multicopter flies a mission, per autopilot: the speed profile the fleet's
timelines are predicted with, the time buffer round them, and how far a vehicle runs on after
it is told to stop.

The numbers are fitted from ArduCopter 4.6.2 SITL flights (benchmarks/fleet_calibrate.py,
benchmarks/data/fleet_calibration.json; docs/fleet.md has the tables). A mission that stops
at every corner is flown stop to stop: from rest, up to the commanded speed, and down to rest
again, so its timing is that of each straight run between stops, which depends on the run's
length and speed and little else.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Kinematics:
    """A multicopter's flight, as predicted; speeds in m/s, accelerations in m/s^2, times in s.
    The defaults are ArduCopter 4.6.2's, fitted on SITL."""

    # Speeding up from rest to v and slowing down to rest again costs accel_lag + v / accel seconds
    # beyond the time at v (a jerk-limited S-curve costs more than v / accel): the profile between
    # stops is a trapezoid at the acceleration that gives that (effective_accel).
    accel: float = 1.78
    accel_lag: float = 0.22
    # From the start until it sets off from above home: takeoff_overhead + altitude / climb. (A
    # timing figure: ArduCopter lifts 4 s after it is started, climbs at about 2 m/s, and settles
    # and turns to its first leg for 4 to 6 s at the top, less the higher it climbed.)
    climb: float = 5.63
    takeoff_overhead: float = 13.66
    takeoff_settle: float = 0.0  # at the top of the climb before it sets off
    stop_dwell: float = 2.02  # at rest at a stop beyond its hold (reaching it, turning, starting again)
    descent_high: float = 1.5  # landing descent above land_alt_low (WPNAV_SPEED_DN)
    descent_low: float = 0.5  # landing descent below it (LAND_SPEED)
    land_alt_low: float = 10.0  # m (LAND_ALT_LOW)
    land_overhead: float = 3.0  # touchdown to disarmed
    rtl_speed: float = 10.0  # RTL flies at WPNAV_SPEED (RTL_SPEED 0), as does a mission before DO_CHANGE_SPEED
    rtl_alt: float = 15.0  # m: RTL climbs to at least this (RTL_ALT), but near home less:
    rtl_cone: float = 3.0  # RTL_CONE_SLOPE: to no more than this times the distance home,
    rtl_alt_min: float = 2.0  # RTL_ALT_MIN: and no less than this
    rtl_loiter: float = 5.0  # s over home before it descends (RTL_LOIT_TIME)
    # Stopping: after a stop is commanded (MAV_CMD_DO_PAUSE_CONTINUE, or a hold mode) the vehicle
    # runs on by ``stop_latency`` x speed + speed^2 / (2 ``stop_decel``) (ArduCopter's jerk-limited
    # braking: 6.9 m from 5 m/s, 15.7 m from 8 m/s on SITL); told to stop just as it sets off from
    # rest towards a leg flown at v, by ``start_lin`` x v + ``start_quad`` x v^2 (it follows its
    # trajectory as that slows down: 1.2, 1.9 and 3.8 m for legs at 3, 5 and 8 m/s).
    stop_latency: float = 0.44
    stop_decel: float = 2.56
    start_lin: float = 0.285
    start_quad: float = 0.0232
    # Timing error of the prediction on the horizontal path: a vehicle is where the timeline puts
    # it within buffer0 + buffer_rate x (time since the fleet started), either way. Measured: 0.6 s
    # at most over three flights of 57 to 155 s; the buffer allows for more.
    buffer0: float = 1.5
    buffer_rate: float = 0.02
    # How far the flown track strays from the route (stopping at corners): the stretches are
    # widened by it (0.67 m at most on ArduCopter in the calibration; 1.5 m on PX4 SIH).
    track_error: float = 0.75

    def effective_accel(self, speed: float) -> float:
        return speed / (self.accel_lag + speed / self.accel) if speed > 0 else self.accel

    def rtl_altitude(self, z: float, distance: float) -> float:
        """What ArduCopter's RTL returns at from ``z`` m up, ``distance`` m from home
        (ModeRTL::compute_return_target: RTL_ALT, within the cone; never lower than it is)."""
        return max(z, min(self.rtl_alt, max(self.rtl_cone * distance, self.rtl_alt_min)))

    def stopping_distance(self, speed: float) -> float:
        """How far the vehicle runs on at ``speed`` after a stop is commanded."""
        return self.stop_latency * speed + speed * speed / (2.0 * self.stop_decel)

    def setting_off_distance(self, speed: float) -> float:
        """How far it runs on when told to stop as it sets off towards a leg flown at ``speed``."""
        return self.start_lin * speed + self.start_quad * speed * speed

    def buffer(self, t):
        """Seconds either way that the vehicle may be off its timeline at time ``t`` (or times)."""
        return self.buffer0 + self.buffer_rate * np.maximum(t, 0.0)

    def takeoff_time(self, altitude: float) -> float:
        return altitude / self.climb + self.takeoff_overhead

    def landing_time(self, altitude: float) -> float:
        high = max(altitude - self.land_alt_low, 0.0)
        return high / self.descent_high + min(altitude, self.land_alt_low) / self.descent_low + self.land_overhead


ARDUCOPTER = Kinematics()
# PX4 1.15 (MPC_ACC_HOR 3, MPC_Z_V_AUTO_UP 3, MPC_LAND_SPEED 0.7): from its defaults, not
# calibrated; mavplan flies PX4 multicopters at 3 m/s at most (mavplan.fly.plan). Wider buffers.
PX4_COPTER = Kinematics(accel=2.0, accel_lag=1.0, climb=3.0, takeoff_overhead=4.0, stop_dwell=1.0, descent_high=1.0,
                        descent_low=0.7, land_alt_low=10.0, land_overhead=3.0, rtl_speed=5.0, rtl_alt=60.0,
                        rtl_loiter=0.0, stop_latency=0.8, stop_decel=1.5, start_lin=0.6, start_quad=0.05, buffer0=2.0,
                        buffer_rate=0.05, track_error=1.5)
KINEMATICS = {"ardupilot": ARDUCOPTER, "px4": PX4_COPTER}


def kinematics_for(autopilot: str) -> Kinematics:
    return KINEMATICS.get(autopilot, ARDUCOPTER)


def segment_time(length: float, speed: float, accel: float) -> float:
    """Rest to rest over ``length`` with a speed limit and a trapezoidal profile."""
    if length <= 0:
        return 0.0
    reach = speed * speed / accel  # metres to speed up and slow down again
    if length >= reach:
        return length / speed + speed / accel
    return 2.0 * math.sqrt(length / accel)


__all__ = ["Kinematics", "ARDUCOPTER", "PX4_COPTER", "KINEMATICS", "kinematics_for", "segment_time"]
