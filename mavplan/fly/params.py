"""Vehicle parameters for a flight: read by name before planning, changed only where the plan
needs it (each change confirmed by the PARAM_VALUE the vehicle answers with), and put back on
request after the flight.

A plane's mission is planned for the guidance the autopilot will fly it with (ArduPlane's
airspeeds, roll limit, L1 period and damping, waypoint and loiter radii, TECS limits), so
those are read first: PARAM_REQUEST_READ by name, answered by PARAM_VALUE. A vehicle that does
not answer for a name (``mavplan sim`` knows only what it was told) leaves it out, and the
plan then uses the firmware's default and says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Iterable

from mavplan.mavlink.params import read_params as read_link_params
from mavplan.mavlink.results import MavlinkError

# What ArduPlane's guidance flies a mission with (ArduPlane 4.6 names).
ARDUPLANE_GUIDANCE = ("AIRSPEED_CRUISE", "AIRSPEED_MIN", "AIRSPEED_MAX", "ROLL_LIMIT_DEG", "NAVL1_PERIOD",
                      "NAVL1_DAMPING", "WP_RADIUS", "WP_LOITER_RAD", "TECS_CLMB_MAX", "TECS_SINK_MAX",
                      "TECS_SINK_MIN", "PTCH_LIM_MAX_DEG", "PTCH_LIM_MIN_DEG", "LAND_FLARE_SEC",
                      "LAND_FLARE_ALT", "FENCE_ENABLE", "FENCE_TYPE", "FENCE_ACTION", "RTL_AUTOLAND")


def read_params(cmd, names: Iterable[str], timeout: float = 1.0, retries: int = 3) -> dict[str, float]:
    """mavplan.mavlink.params.read_params on the commander's link."""
    return read_link_params(cmd.link, names, timeout, retries)


@dataclass
class Change:
    name: str
    old: float | None  # None: the vehicle did not say
    new: float
    why: str
    confirmed: float | None = None  # the value PARAM_VALUE reported after the set


@dataclass
class ParamChanges:
    """The parameters a flight changed, with what they were: for the report and for
    ``--restore-params``."""

    changes: list[Change] = field(default_factory=list)
    restored: list[dict] = field(default_factory=list)

    def set(self, cmd, name: str, value: float, why: str, known: dict[str, float] | None = None) -> Change | None:
        """Set ``name`` to ``value`` unless it already holds it (returns None then); confirmed
        by PARAM_VALUE (a vehicle that keeps another value raises). ``known``: the values read
        already (a name missing there was asked for, and is not asked again)."""
        old = known.get(name) if known is not None else read_params(cmd, [name]).get(name)
        if old is not None and math.isclose(old, value, rel_tol=1e-6, abs_tol=1e-6):
            return None
        change = Change(name, old, float(value), why)
        change.confirmed = cmd.set_param(name, float(value))
        if not any(c.name == name for c in self.changes):  # the first old value is what to restore
            self.changes.append(change)
        else:
            next(c for c in self.changes if c.name == name).new = float(value)
        return change

    def restore(self, cmd) -> list[dict]:
        """Every changed parameter back to what it was (those whose old value is known), last
        changed first; what each was set back to, or why it was not."""
        out = []
        for c in reversed(self.changes):
            if c.old is None:
                out.append({"name": c.name, "restored": False, "why": "its value before the flight was not known"})
                continue
            try:
                value = cmd.set_param(c.name, c.old)
                out.append({"name": c.name, "restored": True, "value": value})
            except MavlinkError as exc:
                out.append({"name": c.name, "restored": False, "why": str(exc)})
        self.restored = out
        return out

    def as_list(self) -> list[dict]:
        return [{"name": c.name, "old": c.old, "new": c.new, "confirmed": c.confirmed, "why": c.why}
                for c in self.changes]


__all__ = ["read_params", "ParamChanges", "Change", "ARDUPLANE_GUIDANCE"]
