"""The simulated vehicle's parameters: read and set by name, as the parameter protocol does.

Only the parameters a ground station here reads or sets are known: for ArduPilot and PX4 the
ones mavplan sets, with each firmware's default, and as an ArduPlane the guidance values of
ArduPlane 4.6.2 SITL's own parameter file (read from it by mavplan.fly.params), so that a flight
on `mavplan sim --frame plane` is planned as one on that SITL is. A name the vehicle does not
have gets no answer, as on ArduPilot and PX4 (a PARAM_REQUEST_READ or PARAM_SET for an unknown
name is dropped). No parameter changes how the simulated vehicle flies.
"""

from __future__ import annotations

from mavplan.dialect import MAV, message

REAL32, INT8, INT32 = MAV.MAV_PARAM_TYPE_REAL32, MAV.MAV_PARAM_TYPE_INT8, MAV.MAV_PARAM_TYPE_INT32

# name -> (default, type), from each firmware's parameter definitions
DEFAULTS: dict[str, dict[str, tuple[float, int]]] = {
    "ardupilot": {
        "FENCE_ENABLE": (0.0, INT8),  # AC_Fence.cpp: AC_FENCE_ENABLE_DEFAULT 0 (copter)
        "FENCE_MARGIN": (2.0, REAL32),  # AC_Fence.h: AC_FENCE_MARGIN_DEFAULT 2.0f
        "FENCE_ACTION": (1.0, INT8),  # AC_Fence.cpp: AC_FENCE_ACTION_RTL_AND_LAND
        "RTL_AUTOLAND": (0.0, INT8),  # ArduPlane Parameters.cpp
    },
    "px4": {
        "RTL_TYPE": (0.0, INT32),  # rtl_params.c: RTL_TYPE default 0
        "GF_ACTION": (2.0, INT32),  # geofence_params.c: GF_ACTION default 2 (Hold)
    },
}
# ArduPlane 4.6.2 SITL (Tools/autotest/models/plane.parm and the firmware's defaults)
ARDUPLANE_SITL = {"AIRSPEED_CRUISE": 22.0, "AIRSPEED_MIN": 10.0, "AIRSPEED_MAX": 30.0, "ROLL_LIMIT_DEG": 65.0,
                  "NAVL1_PERIOD": 15.0, "NAVL1_DAMPING": 0.75, "WP_RADIUS": 50.0, "WP_LOITER_RAD": 80.0,
                  "TECS_CLMB_MAX": 5.0, "TECS_SINK_MAX": 5.0, "TECS_SINK_MIN": 2.0, "PTCH_LIM_MAX_DEG": 25.0,
                  "PTCH_LIM_MIN_DEG": -20.0, "LAND_FLARE_SEC": 3.0, "LAND_FLARE_ALT": 3.0, "FENCE_ENABLE": 0.0,
                  "FENCE_TYPE": 4.0, "FENCE_ACTION": 1.0, "RTL_AUTOLAND": 0.0}


class SimParams:
    """The parameters of one simulated vehicle of ``flavour`` ("ardupilot" | "px4"), a plane or not."""

    def __init__(self, flavour: str, plane: bool = False):
        self.values = {name: value for name, (value, _) in DEFAULTS[flavour].items()}
        self.types = {name: kind for name, (_, kind) in DEFAULTS[flavour].items()}
        if plane and flavour == "ardupilot":
            for name, value in ARDUPLANE_SITL.items():
                self.values[name] = value
                self.types.setdefault(name, REAL32)

    def _value_message(self, name: str):
        names = list(self.values)
        return message("PARAM_VALUE", param_id=name.encode()[:16], param_value=float(self.values[name]),
                       param_type=self.types[name], param_count=len(names), param_index=names.index(name))

    @staticmethod
    def _name(msg) -> str:
        pid = msg.param_id
        return (pid.decode(errors="replace") if isinstance(pid, bytes) else pid).rstrip("\x00")

    def handle_read(self, msg) -> list:
        name = self._name(msg)
        if name not in self.values:
            return []
        return [self._value_message(name)]

    def handle_set(self, msg) -> list:
        name = self._name(msg)
        if name not in self.values:
            return []
        self.values[name] = float(msg.param_value)
        return [self._value_message(name)]


__all__ = ["SimParams", "DEFAULTS", "ARDUPLANE_SITL"]
