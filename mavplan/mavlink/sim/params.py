"""The simulated vehicle's parameters: read and set by name, as the parameter protocol does.

Only the parameters a ground station here reads or sets are known, each with the firmware's
default; a name the vehicle does not have gets no answer, as on ArduPilot and PX4 (a
PARAM_REQUEST_READ or PARAM_SET for an unknown name is dropped). No parameter changes how the
simulated vehicle flies.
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


class SimParams:
    """The parameters of one simulated vehicle of ``flavour`` ("ardupilot" | "px4")."""

    def __init__(self, flavour: str):
        self.values = {name: value for name, (value, _) in DEFAULTS[flavour].items()}
        self.types = {name: kind for name, (_, kind) in DEFAULTS[flavour].items()}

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


__all__ = ["SimParams", "DEFAULTS"]
