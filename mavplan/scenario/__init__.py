"""The scenario stage: scenario files (YAML/JSON and the GeoJSON files they name) read into a
validated :class:`Scenario` in local metres, the rules of each vehicle type, each query's
mission settings, obstacle heights, and generated maps.

``from mavplan.scenario import load_scenario`` is the entry point; the names below are loaded
on first use, so that importing a light module of this package (mavplan.scenario.vehicles)
does not load yaml, numpy or shapely.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

_PUBLIC = {
    "load_scenario": "mavplan.scenario.files", "parse_scenario": "mavplan.scenario.files",
    "builtin_scenario_path": "mavplan.scenario.files", "Scenario": "mavplan.scenario.model",
    "Vehicle": "mavplan.scenario.model", "Query": "mavplan.scenario.model",
    "CircleObstacle": "mavplan.scenario.model", "PolygonObstacle": "mavplan.scenario.model",
    "MissionSettings": "mavplan.scenario.model", "scenario_warnings": "mavplan.scenario.model",
}


def __getattr__(name: str) -> Any:
    if name in _PUBLIC:
        return getattr(import_module(_PUBLIC[name]), name)
    raise AttributeError(f"module 'mavplan.scenario' has no attribute {name!r}")


__all__ = sorted(_PUBLIC)
