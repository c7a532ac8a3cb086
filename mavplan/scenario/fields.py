"""What the scenario readers share: field paths, values quoted in messages, and the budget
of points a scenario may hold."""

from __future__ import annotations

from typing import Any

from mavplan.errors import ScenarioError
from mavplan.humanize import number, short_repr
from mavplan.scenario.model import MAX_POINTS


class PointBudget:
    """Counts the coordinates a scenario (and the GeoJSON files it names) holds, and fails at
    the first one past MAX_POINTS, before it costs anything."""

    def __init__(self, label: str):
        self.label = label
        self.used = 0

    def take(self, fld: str, label: str | None = None) -> None:
        self.used += 1
        if self.used > MAX_POINTS:
            raise ScenarioError(label or self.label, fld, f"more than {MAX_POINTS:,} points in the scenario "
                                                          "(area, obstacles, GeoJSON files, queries and rally "
                                                          "points together): simplify the obstacles")


def join(base: str, key: str) -> str:
    return f"{base}.{key}" if base else key


def type_name(value: Any) -> str:
    return {dict: "a mapping", list: "a list", str: "a string", type(None): "nothing"}.get(
        type(value), type(value).__name__)


def short(value: Any) -> str:
    """A value as a message quotes it: at most 40 characters, and never a full repr (a YAML
    document of nested aliases would be exponentially long)."""
    return number(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else short_repr(value)
