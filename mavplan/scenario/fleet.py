"""Several vehicles in one scenario: the ``fleet:`` list (who flies which queries, with what
vehicle) and the ``separation:`` they must keep from each other.

A fleet member inherits the scenario's ``vehicle`` and may override its wingspan, speed,
altitude, type and autopilot; ``sysid`` is the MAVLink system id it must answer with. Two
vehicles are separated when they are at least ``horizontal_m`` apart horizontally, or, where
``vertical_m`` is given, at least that far apart vertically.
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from mavplan.scenario.fields import join, short

if TYPE_CHECKING:  # pragma: no cover
    from mavplan.scenario.model import Vehicle

MEMBER_KEYS = {"name", "queries", "wingspan", "speed", "altitude", "type", "autopilot", "sysid"}
OVERRIDE_KEYS = ("wingspan", "speed", "altitude", "type", "autopilot")
SEPARATION_KEYS = {"horizontal_m", "vertical_m"}
DEFAULT_HORIZONTAL_M = 5.0
MAX_SEPARATION_M = 10_000.0
MAX_FLEET = 250  # MAVLink system ids 1-255 (255 is the ground station's by custom)
# A name is used in file names (<name>_prm.plan) and on the command line (--connect NAME=URL).
NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,39}")


@dataclass(frozen=True)
class Separation:
    horizontal_m: float = DEFAULT_HORIZONTAL_M
    vertical_m: float | None = None  # None: only the horizontal distance separates

    def describe(self) -> str:
        vertical = f" or {self.vertical_m:g} m vertically" if self.vertical_m is not None else ""
        return f"{self.horizontal_m:g} m horizontally{vertical}"


@dataclass(frozen=True)
class FleetVehicle:
    """One vehicle of a fleet: its name, the queries it flies in order, and its vehicle."""

    name: str
    queries: tuple[int, ...]
    vehicle: "Vehicle"
    sysid: int | None = None  # the MAVLink system id it must answer with (None: any distinct one)
    source: str = ""  # its field, fleet[i], for messages


def parse_fleet(parser, value: Any, vehicle: "Vehicle", n_queries: int) -> tuple[FleetVehicle, ...]:
    """The ``fleet:`` list, each member checked as the scenario's vehicle is; a name, a query
    or a system id that two members share is refused."""
    if not isinstance(value, list) or not value:
        parser.fail("fleet", f"expected a non-empty list of {{name, queries}}, got {short(value)}")
    if len(value) > MAX_FLEET:
        parser.fail("fleet", f"{len(value)} vehicles, more than the {MAX_FLEET} MAVLink system ids allow")
    out: list[FleetVehicle] = []
    names: dict[str, str] = {}
    flown: dict[int, str] = {}
    sysids: dict[int, str] = {}
    for i, item in enumerate(value):
        fld = f"fleet[{i}]"
        m = parser.mapping(item, fld)
        parser.keys(m, fld, MEMBER_KEYS, ("name", "queries"))
        name = m["name"]
        if not isinstance(name, str) or not NAME_PATTERN.fullmatch(name):
            parser.fail(join(fld, "name"), "expected a name of letters, digits, '_', '.' or '-' (at most 40, "
                                           f"starting with a letter or digit: it names files), got {short(name)}")
        if name in names:
            parser.fail(join(fld, "name"), f"{name!r} is the name of {names[name]} too: every vehicle needs its own")
        names[name] = fld
        queries = _queries(parser, m["queries"], join(fld, "queries"), n_queries, flown, f"{fld} ({name})")
        overrides = {k: m[k] for k in OVERRIDE_KEYS if k in m}
        own = parser.vehicle(overrides, fld, inherit=vehicle) if overrides else vehicle
        if own.is_plane:
            where = join(fld, "type") if "type" in m else "vehicle.type"
            parser.fail(where, f"a fleet is planned for multicopters only (a {own.type} cannot hover to let "
                               "another vehicle pass); fly it on its own")
        sysid = None
        if "sysid" in m:
            sysid = int(parser.number(m["sysid"], join(fld, "sysid"), lo=1, hi=255, why=" (a MAVLink system id)"))
            if sysid != m["sysid"]:
                parser.fail(join(fld, "sysid"), f"expected a whole number, got {short(m['sysid'])}")
            if sysid in sysids:
                parser.fail(join(fld, "sysid"), f"system id {sysid} is {sysids[sysid]}'s too: every vehicle needs "
                                                "its own")
            sysids[sysid] = f"{fld} ({name})"
        out.append(FleetVehicle(name, queries, own, sysid, fld))
    return tuple(out)


def _queries(parser, value: Any, fld: str, n_queries: int, flown: dict[int, str], who: str) -> tuple[int, ...]:
    if not isinstance(value, list) or not value:
        parser.fail(fld, f"expected a non-empty list of query indices, got {short(value)}")
    out = []
    for k, q in enumerate(value):
        where = f"{fld}[{k}]"
        if isinstance(q, bool) or not isinstance(q, int):
            parser.fail(where, f"expected a query index (a whole number), got {short(q)}")
        if not 0 <= q < n_queries:
            parser.fail(where, f"there is no query {q} (the scenario has {n_queries}, numbered from 0)")
        if q in flown:
            other = "this vehicle" if flown[q] == who else flown[q]
            parser.fail(where, f"query {q} is flown by {other} already: each query is flown once, by one vehicle")
        flown[q] = who
        out.append(q)
    return tuple(out)


def parse_separation(parser, value: Any) -> Separation:
    m = parser.mapping(value, "separation")
    parser.keys(m, "separation", SEPARATION_KEYS)
    horizontal = parser.number(m["horizontal_m"], "separation.horizontal_m", positive=True, hi=MAX_SEPARATION_M,
                               why=" m") if "horizontal_m" in m else DEFAULT_HORIZONTAL_M
    vertical = parser.number(m["vertical_m"], "separation.vertical_m", positive=True, hi=MAX_SEPARATION_M,
                             why=" m") if "vertical_m" in m else None
    return Separation(horizontal, vertical)


def member_scenario(scenario, member: FleetVehicle):
    """The scenario as one fleet member flies it: its own vehicle, the same queries."""
    return dataclasses.replace(scenario, vehicle=member.vehicle)


__all__ = ["FleetVehicle", "Separation", "parse_fleet", "parse_separation", "member_scenario",
           "DEFAULT_HORIZONTAL_M"]
