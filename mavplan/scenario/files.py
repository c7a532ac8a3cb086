"""Scenario files: the built-in scenarios, and a YAML or JSON file (or a document built in
code) read into a validated Scenario (mavplan.scenario.parser)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Any

from mavplan.scenario.documents import read_document
from mavplan.scenario.model import DEFAULT_SCENARIO, Scenario
from mavplan.scenario.parser import Parser


def builtin_scenario_path(name: str = DEFAULT_SCENARIO) -> Path:
    """Path of a scenario shipped inside the package (works after a plain pip install)."""
    return Path(str(resources.files("mavplan.missions").joinpath(name)))


def load_scenario(path: str | Path | None = None) -> Scenario:
    """Load and validate a scenario; ``None`` means the built-in paper scenario."""
    if path is None:
        real = builtin_scenario_path()
        label = f"<builtin>/{DEFAULT_SCENARIO}"
    else:
        real = Path(path)
        label = str(path)
    doc = read_document(real, label)
    return Parser(label, real.parent).scenario(doc, default_name=real.stem)


def parse_scenario(doc: Any, label: str = "<generated>", base_dir: Path | None = None,
                   default_name: str = "generated") -> Scenario:
    """Validate an already-parsed scenario document (e.g. one built in code)."""
    return Parser(label, base_dir or Path.cwd()).scenario(doc, default_name=default_name)
