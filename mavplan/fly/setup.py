"""Getting an ArduPlane ready for the flight planned for it, and putting it back afterwards.

- Before planning: the guidance parameters are read (mavplan.fly.params) and the heading it
  stands at (GLOBAL_POSITION_INT.hdg: ArduPilot's yaw, on the ground too): the plan is made
  for them (mavplan.fly.plane_flight).
- After planning: the parameters the plan needs are set, each confirmed by PARAM_VALUE
  (RTL_AUTOLAND 2, so that it arms a mission with a landing sequence and its RTL lands there;
  NAVL1_PERIOD where the plan was made for a tighter one; FENCE_TYPE with the polygon fence and
  FENCE_ACTION RTL where they lack them).
- After the upload: the fence is enabled (MAV_CMD_DO_FENCE_ENABLE, else FENCE_ENABLE 1) with
  FENCE_ACTION RTL, and its state read back for the report (FENCE_STATUS streams while it is).
- With ``--restore-params``, every parameter changed goes back to what it was after the flight.
"""

from __future__ import annotations

from mavplan.fly.params import ARDUPLANE_GUIDANCE, ParamChanges, read_params
from mavplan.dialect import MAV
from mavplan.mavlink.results import MavlinkError

FENCE_POLYGON = 4  # FENCE_TYPE bit: the polygon fences (inclusion and exclusion)
FENCE_ACTION_RTL = 1  # ArduPlane FENCE_ACTION: RTL (to the landing sequence with RTL_AUTOLAND 2)


def read_guidance(cmd, say) -> dict[str, float]:
    params = read_params(cmd, ARDUPLANE_GUIDANCE)
    missing = [n for n in ARDUPLANE_GUIDANCE if n not in params]
    if missing:
        say(f"the vehicle did not say {', '.join(missing)}")
    return params


def wanted_changes(plan, params: dict[str, float]) -> list[tuple[str, float, str]]:
    """(name, value, why) for every parameter the plan needs that the vehicle does not hold."""
    out = [("RTL_AUTOLAND", 2.0, "ArduPlane arms a mission with a landing sequence only so, and its RTL then lands there")]
    g = getattr(plan, "guidance", None)
    if g is not None:
        for name, (value, why) in g.changes.items():
            out.append((name, float(value), why))
    if plan.mission.fence:
        kind = int(params.get("FENCE_TYPE", 0))
        if not kind & FENCE_POLYGON:
            out.append(("FENCE_TYPE", float(kind | FENCE_POLYGON), "the uploaded fence is polygons and circles"))
        if int(params.get("FENCE_ACTION", -1)) != FENCE_ACTION_RTL:
            out.append(("FENCE_ACTION", float(FENCE_ACTION_RTL), "a breach returns the plane (RTL)"))
    return [(n, v, w) for n, v, w in out if params.get(n) is None or abs(params[n] - v) > 1e-6]


def apply_changes(cmd, plan, params: dict[str, float], changes: ParamChanges, say) -> None:
    for name, value, why in wanted_changes(plan, params):
        change = changes.set(cmd, name, value, why, params)
        if change is not None:
            old = "unknown" if change.old is None else f"{change.old:g}"
            say(f"set {name} = {value:g} (was {old}; confirmed {change.confirmed:g}): {why}")
            params[name] = value


def enable_fence(cmd, plan, params: dict[str, float], changes: ParamChanges, say) -> dict:
    """Enable the uploaded fence; what the vehicle holds then, for the report. ArduPilot streams
    FENCE_STATUS only while its fence is enabled (MAV_CMD_DO_FENCE_ENABLE enables it without
    changing FENCE_ENABLE, measured on ArduPlane 4.6.2 SITL): that it comes is the proof."""
    state = {"uploaded_items": len(plan.mission.fence), "enabled": False, "how": None,
             "action": params.get("FENCE_ACTION"), "type": params.get("FENCE_TYPE")}
    if not plan.mission.fence:
        state["how"] = "no fence uploaded"
        return state
    t = cmd.telemetry
    t.fence_seen = False
    try:
        cmd.command(MAV.MAV_CMD_DO_FENCE_ENABLE, 1.0, timeout=1.0, retries=3)
        state["how"] = "MAV_CMD_DO_FENCE_ENABLE"
    except MavlinkError as exc:
        say(f"MAV_CMD_DO_FENCE_ENABLE: {exc}; setting FENCE_ENABLE instead")
    if not _status_comes(cmd):
        changes.set(cmd, "FENCE_ENABLE", 1.0, "the uploaded fence, enabled", params)
        state["how"] = "FENCE_ENABLE 1"
    state["enabled"] = _status_comes(cmd)
    got = read_params(cmd, ["FENCE_ENABLE", "FENCE_ACTION", "FENCE_TYPE"])
    state.update(action=got.get("FENCE_ACTION"), type=got.get("FENCE_TYPE"), fence_enable_param=got.get("FENCE_ENABLE"))
    say(f"fence {'enabled' if state['enabled'] else 'NOT enabled'} ({state['how']}; FENCE_STATUS "
        f"{'streamed' if state['enabled'] else 'not streamed'}), FENCE_ACTION {got.get('FENCE_ACTION')}, "
        f"FENCE_TYPE {got.get('FENCE_TYPE')}")
    return state


def _status_comes(cmd, wall_s: float = 2.0) -> bool:
    import time

    end = time.monotonic() + wall_s
    while time.monotonic() < end and not cmd.telemetry.fence_seen:
        cmd.pump(0.05)
    return cmd.telemetry.fence_seen


__all__ = ["read_guidance", "wanted_changes", "apply_changes", "enable_fence"]
