"""Does what the vehicle holds match what was sent? Item by item, field by field.

The comparison is made against what the autopilot is documented to keep
(:mod:`mavplan.mavlink.storage`), within the precision of the encoding: latitude and
longitude to 1e-7 degrees (one unit of MISSION_ITEM_INT's degE7), params and altitude as
float32. ArduPilot's mission seq 0 is home, which the vehicle writes itself, so it is not
compared. ``current`` is not compared either: it marks the item the vehicle would fly next,
which is the vehicle's state, not the plan's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from mavplan.mavlink.storage import stored_form
from mavplan.dialect import command_name
from mavplan.mission.model import FRAME_SYNONYMS, MISSION, MissionItem, frame_name, is_global

DEG_TOL = 1.01e-7  # one degE7 unit
REL_TOL = 2e-7  # float32 has 24 bits of mantissa: 6e-8 relative; allow for one rounding each way


@dataclass(frozen=True)
class Mismatch:
    index: int
    count: int
    field: str
    sent: object
    held: object

    def describe(self, type_name: str) -> str:
        return (f"verify mismatch at {type_name} item {self.index} of {self.count}: {self.field} sent "
                f"{_show(self.sent)}, the vehicle holds {_show(self.held)}")


def _show(v: object) -> str:
    if isinstance(v, float):
        return "NaN" if math.isnan(v) else f"{v:.9g}"
    return str(v)


def _close(a: float, b: float, abs_tol: float = 0.0) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= max(abs_tol, REL_TOL * max(abs(a), abs(b)), 1e-6)


def item_differences(expected: MissionItem, got: MissionItem) -> list[tuple[str, object, object]]:
    """(field, expected, got) for every field that differs beyond the encoding's precision."""
    out: list[tuple[str, object, object]] = []
    if expected.command != got.command:
        return [("command", command_name(expected.command), command_name(got.command))]
    fe, fg = FRAME_SYNONYMS.get(expected.frame, expected.frame), FRAME_SYNONYMS.get(got.frame, got.frame)
    if fe != fg:
        out.append(("frame", frame_name(expected.frame), frame_name(got.frame)))
    if expected.autocontinue != got.autocontinue:
        out.append(("autocontinue", expected.autocontinue, got.autocontinue))
    if is_global(expected.frame) or is_global(got.frame):
        for name, a, b in (("latitude", expected.x, got.x), ("longitude", expected.y, got.y)):
            if not _close(a, b, DEG_TOL):
                out.append((name, a, b))
    else:
        for name, a, b in (("x", expected.x, got.x), ("y", expected.y, got.y)):
            if not _close(a, b, 0.5):
                out.append((name, a, b))
    for name in ("param1", "param2", "param3", "param4", "z"):
        a, b = getattr(expected, name), getattr(got, name)
        if not _close(a, b, 0.011 if name == "z" else 0.0):
            out.append(("altitude" if name == "z" else name, a, b))
    return out


def compare(sent: Sequence[MissionItem], held: Sequence[MissionItem], autopilot: str, plane: bool = False,
            mission_type: int = MISSION) -> Mismatch | None:
    """The first difference between ``sent`` and a download of it, or None when they match."""
    skip_home = autopilot == "ardupilot" and mission_type == MISSION
    if len(sent) != len(held):
        return Mismatch(len(min(sent, held, key=len)), len(sent), "item count", len(sent), len(held))
    for i, (s, h) in enumerate(zip(sent, held)):
        if i == 0 and skip_home:
            continue
        diffs = item_differences(stored_form(s, autopilot, plane), h)
        if diffs:
            name, a, b = diffs[0]
            return Mismatch(i, len(sent), name, a, b)
    return None


__all__ = ["compare", "item_differences", "Mismatch"]
