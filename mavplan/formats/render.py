"""One mission file's text, in any format: the writers' common entry point."""

from __future__ import annotations

from typing import TYPE_CHECKING

from mavplan.formats.base import check_format

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np

    from mavplan.mission.model import Mission
    from mavplan.scenario.model import Scenario


def render(fmt: str, mission: "Mission", scenario: "Scenario | None" = None,
           path_xy: np.ndarray | None = None) -> str:
    """The text of one file. The scenario and path only add map layers (GeoJSON, KML)."""
    check_format(fmt)
    if fmt == "plan":
        from mavplan.formats.qgc_plan import dumps_plan

        return dumps_plan(mission)
    if fmt == "waypoints":
        from mavplan.formats.waypoints import dumps_waypoints

        return dumps_waypoints(mission)
    if fmt in ("fence", "rally"):
        from mavplan.formats.waypoints import dumps_fence, dumps_rally

        return dumps_fence(mission) if fmt == "fence" else dumps_rally(mission)
    if fmt == "geojson":
        from mavplan.formats.geojson import dumps_geojson

        return dumps_geojson(mission, scenario, path_xy)
    from mavplan.formats.kml import dumps_kml

    return dumps_kml(mission, scenario, path_xy)


__all__ = ["render"]
