"""What ArduPlane's guidance really flies, as a model the flight plan is made with.

ArduPlane steers with L1 navigation: it aims at a point one L1 distance ahead on the line between
its previous and its next waypoint, L1 = NAVL1_DAMPING * NAVL1_PERIOD * ground speed / pi
(AP_L1_Control::update_waypoint). It banks far less than ROLL_LIMIT_DEG in its turns and turns
early, so a plan made with v^2 / (g tan(bank limit)) is not what it flies. Measured on
ArduPlane 4.6.2 SITL (benchmarks/calibrate_plane.py; the tables are in docs/flying.md), at 15,
18 and 20 m/s and NAVL1_PERIOD 15 and 10:

- waypoints flown through (sharp corners) are turned 33 to 40 m early and overshot by 9 to
  17 m on the next leg: a plane's path must be arcs;
- arcs sampled every 10 degrees whose waypoints are accepted one L1 distance early
  (NAV_WAYPOINT param2) are flown within a fifth of L1 at a radius of 1.3 L1 (less on the
  arc, the most where the plane rolls into and out of a turn, and at S-bends); with the
  autopilot's own acceptance (min(WP_RADIUS, L1) * turn / 90: a few metres per 10 degrees) the
  plane lags outside by up to half of L1;
- NAV_LOITER_UNLIM of radius R (param3) is flown at EAS2TAS^2 R (AP_L1_Control::loiter_radius)
  plus up to 0.13 L1;
- the take-off rolls 38 m and reaches 30 m 112 to 114 m from where it started, within 2.6 m
  of its launch heading, whatever the airspeed;
- after NAV_LAND it touches down 14 to 45 m past the landing point and stops 54 to 76 m past
  it, within 0.3 m of the approach line.

So a plane is planned with arcs of 1.3 L1 at the speed it will fly (commanded with
DO_CHANGE_SPEED), a tracking margin of a fifth of L1, arc waypoints accepted one L1 early, a
loiter circle of the radius it will fly, and a landing roll-out of what was measured.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from mavplan.scenario.vehicles import GRAVITY

# ArduPlane 4.6's own defaults, for a vehicle that does not answer for a parameter
ARDUPLANE_DEFAULTS = {"AIRSPEED_CRUISE": 22.0, "AIRSPEED_MIN": 9.0, "AIRSPEED_MAX": 22.0, "ROLL_LIMIT_DEG": 45.0,
                      "NAVL1_PERIOD": 17.0, "NAVL1_DAMPING": 0.75, "WP_RADIUS": 90.0, "WP_LOITER_RAD": 60.0}
L1_FACTOR = 1.0 / math.pi
# Ground speed over the commanded airspeed, without wind: EAS2TAS times what SITL's plane flies
# above the airspeed it is given (measured 1.043 to 1.052 at 15 to 20 m/s).
AIRSPEED_EXCESS = 1.05
TURN_IN_L1 = 1.3  # arc radius planned, in L1 distances
MARGIN_IN_L1 = 0.22  # tracking margin beyond the wingspan, in L1 distances (the worst measured: 0.20)
MARGIN_FLOOR_M = 1.0
LOITER_BIAS_IN_L1 = 0.13  # a loiter is flown this much outside EAS2TAS^2 R, at most
ARC_STEP_DEG = 10.0  # arcs are sampled this finely
# NAVL1_PERIOD mavplan sets when the vehicle's own gives no plan: the lowest the parameter's
# documentation suggests ("as low as 10 for some very agile aircraft"); flown in the calibration.
TIGHT_PERIOD = 10.0
TAKEOFF_REACH_M = 114.0  # from the start to 30 m above it
TAKEOFF_REACH_ALT_M = 30.0
TAKEOFF_LATERAL_M = 2.6
ROLLOUT_PER_MS = 4.0  # the landing stops this many metres past NAV_LAND per m/s of airspeed ...
ROLLOUT_MIN_M = 80.0  # ... and at least this far (76 m at 20 m/s was the farthest)


def eas2tas(amsl: float) -> float:
    """True over equivalent airspeed at ``amsl`` metres in the standard atmosphere."""
    ratio = (1.0 - 2.25577e-5 * max(amsl, 0.0)) ** 4.2559
    return 1.0 / math.sqrt(ratio)


@dataclass(frozen=True)
class PlaneGuidance:
    """ArduPlane's guidance for one flight: the parameters it flies with and what they give."""

    airspeed: float  # m/s, what the mission commands (DO_CHANGE_SPEED)
    params: dict  # the vehicle's values (read), with the firmware's defaults where it did not say
    assumed: tuple = ()  # names the vehicle did not answer for
    amsl: float = 0.0  # altitude flown, m above sea level
    changes: dict = field(default_factory=dict)  # parameters the plan needs set: name -> (value, why)
    speed_note: str | None = None  # why the airspeed differs from the one asked for

    @classmethod
    def from_params(cls, params: dict, speed: float, amsl: float) -> "PlaneGuidance":
        known = {k: float(v) for k, v in params.items()}
        merged = {**ARDUPLANE_DEFAULTS, **known}
        assumed = tuple(sorted(k for k in ARDUPLANE_DEFAULTS if k not in known))
        lo, hi = merged["AIRSPEED_MIN"], merged["AIRSPEED_MAX"]
        v = min(max(speed, lo), hi)
        note = None
        if v != speed:
            note = (f"the plane flies {v:g} m/s, not {speed:g}: ArduPlane keeps DO_CHANGE_SPEED within "
                    f"AIRSPEED_MIN {lo:g} and AIRSPEED_MAX {hi:g}")
        return cls(v, merged, assumed, amsl, speed_note=note)

    def with_period(self, period: float, why: str) -> "PlaneGuidance":
        return replace(self, params={**self.params, "NAVL1_PERIOD": period},
                       changes={**self.changes, "NAVL1_PERIOD": (period, why)})

    @property
    def period(self) -> float:
        return self.params["NAVL1_PERIOD"]

    @property
    def groundspeed(self) -> float:
        return self.airspeed * eas2tas(self.amsl) * AIRSPEED_EXCESS

    @property
    def l1(self) -> float:
        """ArduPlane's L1 distance at this speed (AP_L1_Control)."""
        return L1_FACTOR * self.params["NAVL1_DAMPING"] * self.period * self.groundspeed

    @property
    def turn_radius(self) -> float:
        """The arcs planned: 1.3 L1, and never tighter than the roll limit allows."""
        bank = math.radians(min(max(self.params["ROLL_LIMIT_DEG"], 5.0), 80.0))
        return max(TURN_IN_L1 * self.l1, self.groundspeed ** 2 / (GRAVITY * math.tan(bank)))

    @property
    def equivalent_bank_deg(self) -> float:
        """The bank at which mavplan's v^2 / (g tan bank) at the airspeed gives turn_radius
        (what the mission builder and its turn check use)."""
        return math.degrees(math.atan(self.airspeed ** 2 / (GRAVITY * self.turn_radius)))

    @property
    def accept_m(self) -> float:
        """NAV_WAYPOINT param2 of arc waypoints: one L1 distance (whole metres, at most 255:
        ArduPlane keeps it in a byte)."""
        return float(min(255, max(1, round(self.l1))))

    @property
    def margin(self) -> float:
        return max(MARGIN_IN_L1 * self.l1, MARGIN_FLOOR_M)

    def loiter_flown(self, radius: float | None = None) -> tuple[float, float]:
        """The radii a NAV_LOITER_UNLIM of ``radius`` (None or 0: WP_LOITER_RAD) is flown between."""
        r = abs(radius) if radius else abs(self.params["WP_LOITER_RAD"])
        base = eas2tas(self.amsl) ** 2 * r
        return base, base + LOITER_BIAS_IN_L1 * self.l1

    @property
    def rollout_m(self) -> float:
        """How far past NAV_LAND the plane may roll before it stops."""
        return max(ROLLOUT_MIN_M, ROLLOUT_PER_MS * self.airspeed)

    def describe(self) -> str:
        p = self.params
        text = (f"ArduPlane guidance: {self.airspeed:g} m/s (ground {self.groundspeed:.1f}), NAVL1_PERIOD {self.period:g}, "
                f"NAVL1_DAMPING {p['NAVL1_DAMPING']:g}: L1 {self.l1:.0f} m, arcs of {self.turn_radius:.0f} m, "
                f"margin {self.margin:.1f} m")
        if self.assumed:
            text += f" (the vehicle did not say {', '.join(self.assumed)}: ArduPlane's defaults assumed)"
        return text


__all__ = ["PlaneGuidance", "eas2tas", "TIGHT_PERIOD", "ARC_STEP_DEG", "TAKEOFF_REACH_M", "TAKEOFF_LATERAL_M"]
