"""The parameters the simulated vehicle answers for (PARAM_REQUEST_READ by name): what it was
set to, else, as a plane, the guidance values of ArduPlane 4.6.2 SITL's own parameter file
(read from it by mavplan.fly.params), so that a flight on `mavplan sim --frame plane` is planned
as one on that SITL is. Unknown names get no answer, as on ArduPilot."""

from __future__ import annotations

from mavplan.mavlink.dialect import MAV, message

ARDUPLANE_SITL = {"AIRSPEED_CRUISE": 22.0, "AIRSPEED_MIN": 10.0, "AIRSPEED_MAX": 30.0, "ROLL_LIMIT_DEG": 65.0,
                  "NAVL1_PERIOD": 15.0, "NAVL1_DAMPING": 0.75, "WP_RADIUS": 50.0, "WP_LOITER_RAD": 80.0,
                  "TECS_CLMB_MAX": 5.0, "TECS_SINK_MAX": 5.0, "TECS_SINK_MIN": 2.0, "PTCH_LIM_MAX_DEG": 25.0,
                  "PTCH_LIM_MIN_DEG": -20.0, "LAND_FLARE_SEC": 3.0, "LAND_FLARE_ALT": 3.0, "FENCE_ENABLE": 0.0,
                  "FENCE_TYPE": 4.0, "FENCE_ACTION": 1.0, "RTL_AUTOLAND": 0.0}


def param_values(params: dict[str, float], plane: bool, msg) -> list:
    """PARAM_VALUE for a PARAM_REQUEST_READ by name, or nothing where the name is unknown."""
    raw = msg.param_id
    name = (raw if isinstance(raw, str) else raw.decode("ascii", "replace")).rstrip("\x00")
    known = {**(ARDUPLANE_SITL if plane else {}), **params}
    if name not in known:
        return []
    return [message("PARAM_VALUE", param_id=name.encode()[:16], param_value=float(known[name]),
                    param_type=MAV.MAV_PARAM_TYPE_REAL32, param_count=len(known),
                    param_index=list(known).index(name))]
