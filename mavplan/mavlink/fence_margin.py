"""ArduPilot's FENCE_MARGIN held to the margin a plan's fence keeps from its route.

FENCE_MARGIN is the distance ArduPilot keeps from a fence's edge (its parameter description:
"Distance that autopilot's should maintain from the fence to avoid a breach"; fence avoidance
and margin notifications use it), so a vehicle whose FENCE_MARGIN exceeds the gap between the
planned route and the fence acts on the fence while flying the plan. mavplan fits its fence with
a margin of up to 2 m (the firmware's default), less where the route passes closer to an
obstacle (mavplan.mission.fence_fit.auto_margin); the mission records it (Mission.fence_margin, a .plan's
``geoFence.margin_m``)."""

from __future__ import annotations

from typing import Callable

from mavplan.autopilots import autopilot
from mavplan.mavlink.params import read_param, write_param

TOLERANCE_M = 1e-3  # FENCE_MARGIN is a float32


def hold_fence_margin(link, margin: float | None, set_it: bool,
                      setter: Callable[[str, float, float, str], float] | None = None) -> str | None:
    """On an ArduPilot vehicle: read FENCE_MARGIN and, when it exceeds ``margin`` (the plan's),
    set it to ``margin`` (``set_it``, confirmed by PARAM_VALUE; ``setter(name, value, old, why)``
    instead of a plain PARAM_SET, to record the change) or say that it should be. The line to
    report, or None when there is nothing to say (another autopilot, no margin known)."""
    param = autopilot(link.vehicle.flavour).fence_margin_param
    if margin is None or param is None:
        return None
    current = read_param(link, param)
    if current is None:
        return f"could not read {param} from the vehicle: make sure it is at most {margin:g} m, the fence's margin"
    if current <= margin + TOLERANCE_M:
        return f"{param} is {current:g} m, within the fence's margin of {margin:g} m"
    if not set_it:
        return (f"warning: {param} is {current:g} m, more than the {margin:g} m the fence keeps from the route: the "
                f"vehicle may meet its fence on the planned path; set {param} to {margin:g} or less "
                "(--set-params does)")
    why = f"the fence keeps only {margin:g} m from the route"
    stored = setter(param, margin, current, why) if setter is not None else write_param(link, param, margin)
    return f"set {param} = {stored:g} (was {current:g}): the fence keeps only {margin:g} m from the route"


__all__ = ["hold_fence_margin"]
