"""What several commands share: loading a scenario with its world (warnings on stderr),
choosing queries, printing to stderr, safe file names.

Importing this module is light (see mavplan.cli): the heavy modules are imported by the
functions that need them.
"""

from __future__ import annotations

import sys
from typing import Any

from mavplan.errors import MavplanError

SAFE_NAME_FALLBACK = "scenario"


def safe_name(name: str) -> str:
    """A scenario name as one file-name component: letters, digits, '-', '_' and '.' kept,
    anything else (path separators included) replaced by '_', no leading dots; "scenario"
    if nothing is left. "../../x" -> "_.._x", "/tmp/x" -> "_tmp_x"."""
    text = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in name).lstrip(".")
    return text or SAFE_NAME_FALLBACK


def info(message: str) -> None:
    print(message, file=sys.stderr)


def warn(message: str) -> None:
    """A warning: one line on stderr; the command goes on."""
    print(f"mavplan: warning: {message}", file=sys.stderr)


def load_world(path):
    """mavplan.planning.inputs.load_world, its warnings on stderr."""
    from mavplan.planning.inputs import load_world as load

    return load(path, warn)


def choose_queries(text: str, count: int) -> list[int]:
    from mavplan.planning.inputs import choose_indices

    if count == 0:
        raise MavplanError("the scenario has no queries (it has surveys: plan them with mavplan survey)")
    return choose_indices(text, count, "--query", "query", "queries")


def parse_overrides(items: list[str]) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for item in items:
        key, sep, value = item.partition("=")
        planner, dot, name = key.partition(".")
        if not sep or not dot or not planner or not name:
            raise MavplanError(f"--param {item!r}: expected PLANNER.KEY=VALUE, e.g. prm.nodes=3000")
        out.setdefault(planner, {})[name] = value
    return out
