"""What each kind of vehicle needs from a mission: the rules for multicopters, planes and VTOLs
in one place, shared by `mavplan plan` (mavplan.mission.model) and `mavplan fly` (mavplan.fly).

- **multicopter**: takes off and lands vertically, hovers, stops at corners if asked.
- **plane**: cannot hover or turn on the spot. It turns no tighter than r = v^2 / (g tan(bank))
  (the coordinated-turn radius at airspeed v and bank limit ``max_bank_deg``), so its path is
  planned with arcs of that radius; it takes off climbing straight ahead (NAV_TAKEOFF with a
  minimum pitch) and ends with a landing sequence (DO_LAND_START, an approach down the end of
  the planned path at a glide slope the autopilots accept, NAV_LAND) or by circling the goal.
- **vtol**: takes off and lands vertically (NAV_VTOL_TAKEOFF, NAV_VTOL_LAND) and cruises as a
  plane in between, with the plane's turn radius.

Importing it costs nothing: the MAV_TYPE numbers are spelled out (the tests check them against
pymavlink's).
"""

from __future__ import annotations

import math

VEHICLE_TYPES = ("multicopter", "plane", "vtol")
DEFAULT_VEHICLE_TYPE = "multicopter"
DEFAULT_MAX_BANK_DEG = 45.0
MAX_BANK_RANGE_DEG = (5.0, 80.0)  # beyond 80 degrees no airframe holds its height in a turn
DEFAULT_VERTICAL_CLEARANCE_M = 10.0
GRAVITY = 9.80665  # m/s^2, standard gravity

# HEARTBEAT / .plan vehicleType (MAV_TYPE in common.xml): QGroundControl's
# QGCMAVLink::vehicleClass() reads 2 as a multi-rotor, 1 as fixed wing and 19-25 as VTOL;
# 22 (VTOL_FIXEDROTOR: separate hover and cruise rotors, a "quadplane") is what PX4's standard
# VTOL and ArduPlane's QuadPlane report.
MAV_TYPE_QUADROTOR = 2
MAV_TYPE_FIXED_WING = 1
MAV_TYPE_VTOL_FIXEDROTOR = 22
MAV_TYPES = {"multicopter": MAV_TYPE_QUADROTOR, "plane": MAV_TYPE_FIXED_WING, "vtol": MAV_TYPE_VTOL_FIXEDROTOR}

# --- tracking margins
# How far beyond the wingspan `mavplan fly` plans, for the vehicle's tracking error, per
# (autopilot, airframe), from the flights measured on SITL (docs/flying.md): ArduCopter strays
# at most 0.43 m from legs it flies between stops (0.04 m beside obstacles); PX4 SIH lags its own
# setpoints sideways by up to 1 m at corner stops, whatever its speed (2 or 3 m/s) or speedup,
# and its estimate errs by up to 0.6 m more from SIH's true position; ArduPlane cuts its planned
# arcs by up to 1.2 m.
TRACKING_MARGINS_M = {("ardupilot", "copter"): 0.25, ("px4", "copter"): 1.5, ("generic", "copter"): 1.5,
                      ("ardupilot", "plane"): 5.0, ("px4", "plane"): 5.0, ("generic", "plane"): 5.0}


def tracking_margin(autopilot: str, vehicle_type: str) -> float:
    """The tracking margin for an autopilot ("ardupilot", "px4", "generic") and a vehicle type
    (a VTOL cruises as a plane)."""
    frame = "copter" if vehicle_type == "multicopter" or vehicle_type == "copter" else "plane"
    return TRACKING_MARGINS_M.get((autopilot, frame), TRACKING_MARGINS_M[("generic", frame)])


# --- plane take-off
# NAV_TAKEOFF param1 is the minimum pitch, whole degrees for ArduPlane (Plane::do_takeoff keeps
# (int16_t)cmd.p1 * 100 centidegrees and uses 4 degrees for 0); PX4 takes its own
# FW_TKO_PITCH_MIN (10 degrees by default) instead.
PLANE_TAKEOFF_PITCH_DEG = 15.0
# The take-off goes this high above home at most, then the plane climbs on towards the cruise
# altitude en route. PX4's FeasibilityChecker::checkTakeoff refuses a take-off altitude less
# than 1 m above the acceptance radius (NAV_ACC_RAD, 10 m by default for fixed wing).
PLANE_TAKEOFF_ALT_M = 30.0
PLANE_MIN_TAKEOFF_ALT_M = 12.0
# The climb the clearance checks assume: the plane is at least s * tan(10 degrees) above home
# s metres after the start (PX4's FW_TKO_PITCH_MIN default; the take-off pitch asked for is
# higher, and airframes climb faster than this at cruise).
PLANE_CLIMB_DEG = 10.0

# --- plane landing
# The approach descends along the end of the planned path at this glide slope. PX4's
# FeasibilityChecker::checkFixedWindLandApproach refuses a mission whose last waypoint before
# NAV_LAND lies steeper above the touchdown than FW_LND_ANG (+0.1 degrees; default 5 degrees,
# fw_path_navigation_params.c); ArduPlane flies whatever slope it is given.
LANDING_SLOPE_DEG = 4.5
# Approach legs are split so that the altitude steps between waypoints stay small: the
# clearance checks assume the plane may already be at the next waypoint's altitude.
APPROACH_LEG_M = 25.0

# --- plane ending
LOITER_RADIUS_FACTOR = 1.5  # a plane that ends circling the goal does so at 1.5 turn radii


# HEARTBEAT types, by what flies them (common.xml MAV_TYPE)
_HEARTBEAT_TYPES = {1: "plane", 16: "plane", 17: "plane",  # fixed wing, flapping wing, kite
                    2: "multicopter", 3: "multicopter", 4: "multicopter", 13: "multicopter", 14: "multicopter",
                    15: "multicopter", 29: "multicopter", 35: "multicopter",  # quad, coaxial, heli, hexa, octo, tri, ...
                    **{t: "vtol" for t in range(19, 26)}}


def heartbeat_type(mav_type: int) -> str | None:
    """What a vehicle's HEARTBEAT type says it is: multicopter, plane, vtol, or None (other)."""
    return _HEARTBEAT_TYPES.get(int(mav_type))


def turn_radius(speed: float, bank_deg: float = DEFAULT_MAX_BANK_DEG) -> float:
    """The tightest turn (m) at ``speed`` (m/s) with bank limit ``bank_deg``: v^2 / (g tan(bank))."""
    return speed ** 2 / (GRAVITY * math.tan(math.radians(bank_deg)))


def flyable_radius(path):
    """The largest turn radius with which a vehicle can fly the polyline corner to corner, and
    the corner where it is tightest (an (x, y) array; None without corners): each corner turning by theta needs r tan(theta / 2) of
    both its legs for a tangent arc, and two corners share the leg between them, so leg i allows
    r <= length_i / (tan(theta_i / 2) + tan(theta_i+1 / 2)). Points in a straight line do not
    count as corners."""
    import numpy as np

    p = np.asarray(path, float).reshape(-1, 2)
    v = np.diff(p, axis=0)
    keep = np.hypot(*v.T) > 1e-9
    p = p[np.r_[True, keep]]
    if len(p) < 3:
        return math.inf, None
    v = np.diff(p, axis=0)
    h = np.arctan2(v[:, 1], v[:, 0])
    turn = np.abs((np.diff(h) + np.pi) % (2 * np.pi) - np.pi)
    corner = turn > 1e-9
    p = np.vstack([p[0], p[1:-1][corner], p[-1]])
    if len(p) < 3:
        return math.inf, None
    v = np.diff(p, axis=0)
    h = np.arctan2(v[:, 1], v[:, 0])
    t = np.tan(np.abs((np.diff(h) + np.pi) % (2 * np.pi) - np.pi) / 2)
    need = np.r_[0.0, t] + np.r_[t, 0.0]
    with np.errstate(divide="ignore"):
        allowed = np.hypot(*v.T) / need
    k = int(np.argmin(allowed))
    corner_at = p[k + 1] if k + 1 < len(p) - 1 else p[k]  # a corner at one end of the limiting leg
    return float(allowed[k]), corner_at


def flies_as_plane(vehicle_type: str) -> bool:
    """Whether the vehicle cruises on a wing: it needs turn arcs and cannot stop at a corner."""
    return vehicle_type in ("plane", "vtol")


def takeoff_altitude(cruise: float, straight: float = math.inf) -> float:
    """How high a plane's NAV_TAKEOFF climbs before it may turn onto the route: PLANE_TAKEOFF_ALT_M
    (or the cruise altitude, if lower), less where the first ``straight`` metres of the route
    are all it has to climb out along; never below PLANE_MIN_TAKEOFF_ALT_M (nor the cruise
    altitude). The climb goes on after the take-off: only where the plane may turn changes."""
    top = min(cruise, PLANE_TAKEOFF_ALT_M)
    fits = straight * math.tan(math.radians(PLANE_CLIMB_DEG))
    return max(min(top, fits), min(cruise, PLANE_MIN_TAKEOFF_ALT_M))


def climb_out_distance(altitude: float) -> float:
    """Ground distance (m) a plane covers climbing straight ahead to ``altitude`` m above home."""
    return altitude / math.tan(math.radians(PLANE_CLIMB_DEG))


def approach_distance(cruise: float) -> float:
    """Ground distance (m) of the glide from the cruise altitude to touchdown."""
    return cruise / math.tan(math.radians(LANDING_SLOPE_DEG))


__all__ = ["VEHICLE_TYPES", "DEFAULT_VEHICLE_TYPE", "MAV_TYPES", "turn_radius", "flies_as_plane",
           "takeoff_altitude", "climb_out_distance", "approach_distance"]
