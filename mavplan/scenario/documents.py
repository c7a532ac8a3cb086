"""YAML and JSON documents read for a scenario (the scenario file, the GeoJSON files it names):
YAML 1.2's number rules, duplicate keys refused, each file within its size limit, and a
malformed file one ScenarioError naming its line and column."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import yaml

from mavplan.errors import ScenarioError, read_text_file


class _ScenarioRules:
    """Two YAML 1.2 behaviours users expect, on top of PyYAML's safe loader: ``1e3`` is a
    number (YAML 1.1 requires a dot), and a key given twice in one mapping is an error rather
    than silently keeping the last value."""

    def construct_mapping(self, node, deep=False):
        seen: dict[Any, Any] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)  # type: ignore[attr-defined]
            if isinstance(key, (str, int, float, bool)) and key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r} (first at line {seen[key].line + 1})", key_node.start_mark)
            seen.setdefault(key, key_node.start_mark)
        return super().construct_mapping(node, deep=deep)  # type: ignore[misc]


class _ScenarioLoader(_ScenarioRules, yaml.SafeLoader):
    """The pure-Python loader: its error messages are the more precise ones."""


# libyaml's parser reads a large scenario eight times as fast (7 ms against 55 ms for 150
# obstacles); it caps nesting at 1000 levels, so it cannot overflow the stack either.
_FastScenarioLoader = type("_FastScenarioLoader", (_ScenarioRules, yaml.CSafeLoader), {}) \
    if getattr(yaml, "__with_libyaml__", False) else _ScenarioLoader

for _loader in {_ScenarioLoader, _FastScenarioLoader}:
    _loader.add_implicit_resolver(
        "tag:yaml.org,2002:float",
        re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
        list("-+0123456789"))


def _load_yaml(text: str) -> Any:
    """Parse with libyaml; on an error, parse again in Python for its more precise message."""
    try:
        return yaml.load(text, Loader=_FastScenarioLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        if _FastScenarioLoader is _ScenarioLoader:
            raise
        if "maximum nesting depth" in str(getattr(exc, "problem", "") or ""):
            # the Python parser would say no better, after recursing to its limit (1.5 s for 100 000 "[")
            raise RecursionError(exc.problem) from None
    return yaml.load(text, Loader=_ScenarioLoader)  # noqa: S506 - raises the same error, worded better


def read_document(path: Path, label: str, kind: str = "scenario") -> Any:
    """Parse a YAML or JSON file (JSON is YAML, but JSON files get JSON's error messages),
    read with the size limit of its kind (errors.READ_LIMITS)."""
    text = read_text_file(path, label, ScenarioError, kind=kind)
    try:
        if path.suffix.lower() in (".json", ".geojson"):
            return json.loads(text)
        return _load_yaml(text)
    except RecursionError:
        raise ScenarioError(label, "", "lists or mappings nested too deeply to read") from None
    except json.JSONDecodeError as exc:
        raise ScenarioError(label, f"line {exc.lineno} column {exc.colno}", f"malformed JSON: {exc.msg}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1} column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ScenarioError(label, where, f"malformed YAML: {problem}") from None
