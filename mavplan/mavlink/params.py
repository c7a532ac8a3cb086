"""Reading and setting one vehicle parameter over a link, each confirmed by PARAM_VALUE.

The parameter protocol as ground stations speak it: PARAM_REQUEST_READ by name is answered
with PARAM_VALUE; PARAM_SET is answered with PARAM_VALUE holding what the vehicle now stores,
which may differ from what was asked (a value out of range, a read-only parameter). Requests
are sent again after ``timeout`` (the protocol has no acknowledgement of its own).
"""

from __future__ import annotations

import time
from typing import Callable, Iterable

from mavplan.dialect import MAV, message
from mavplan.mavlink.results import Failure, MavlinkError

# A value the vehicle stored is "the value asked for" within this (PARAM_VALUE carries a float32).
SAME_VALUE = 1e-6


def _param_id(name: str) -> bytes:
    return name.encode()[:16]


def _name(msg) -> str:
    raw = msg.param_id
    return (raw if isinstance(raw, str) else raw.decode("ascii", "replace")).rstrip("\x00")


def _await_value(link, name: str, send: Callable[[], None], timeout: float, retries: int) -> float | None:
    """Send, and wait for the PARAM_VALUE of ``name``; None when none came after every try."""
    got: list[float] = []

    def watch(msg, now):
        if msg.get_type() == "PARAM_VALUE" and _name(msg) == name:
            got.append(float(msg.param_value))

    link.observers.append(watch)
    try:
        for _ in range(retries + 1):
            send()
            end = time.monotonic() + timeout
            while time.monotonic() < end and not got:
                link.receive(0.05)
            if got:
                return got[-1]
    finally:
        link.observers.remove(watch)
    return None


def read_params(link, names: Iterable[str], timeout: float = 1.0, retries: int = 3) -> dict[str, float]:
    """The vehicle's value of each of ``names`` that it answers for (PARAM_REQUEST_READ by name,
    all of them at once; a name still missing after ``retries`` rounds of ``timeout`` wall
    seconds is left out: no such parameter on this firmware, or no parameter protocol at all)."""
    wanted = list(dict.fromkeys(names))
    got: dict[str, float] = {}
    system, component = link.vehicle.target

    def watch(msg, now):
        if msg.get_type() == "PARAM_VALUE" and _name(msg) in wanted:
            got[_name(msg)] = float(msg.param_value)

    link.observers.append(watch)
    try:
        for _ in range(retries + 1):
            missing = [n for n in wanted if n not in got]
            if not missing:
                break
            for n in missing:
                link.send(message("PARAM_REQUEST_READ", target_system=system, target_component=component,
                                  param_id=_param_id(n), param_index=-1))
            end = time.monotonic() + timeout
            while time.monotonic() < end and any(n not in got for n in missing):
                link.receive(0.05)
    finally:
        link.observers.remove(watch)
    return got


def read_param(link, name: str, timeout: float = 1.0, retries: int = 3) -> float | None:
    """The vehicle's value of ``name``, or None when it does not answer for it."""
    return read_params(link, [name], timeout, retries).get(name)


def write_param(link, name: str, value: float, param_type: int = MAV.MAV_PARAM_TYPE_REAL32,
                timeout: float = 1.0, retries: int = 3) -> float:
    """PARAM_SET, confirmed by the PARAM_VALUE the vehicle answers with; raises when it keeps
    another value or does not answer."""
    system, component = link.vehicle.target
    stored = _await_value(link, name, lambda: link.send(message(
        "PARAM_SET", target_system=system, target_component=component, param_id=_param_id(name),
        param_value=float(value), param_type=param_type)), timeout, retries)
    if stored is None:
        raise MavlinkError(f"no PARAM_VALUE for {name} after {retries + 1} tries", Failure.TIMEOUT)
    if abs(stored - value) > SAME_VALUE * max(1.0, abs(value)):
        raise MavlinkError(f"the vehicle kept {name} = {stored:g} instead of {value:g}", Failure.REFUSED)
    return stored


__all__ = ["read_params", "read_param", "write_param"]
