"""Rally points as MAVLink rally items."""

from __future__ import annotations

from typing import TYPE_CHECKING

from mavplan.dialect import MAV
from mavplan.mission.model import RALLY, MissionItem

if TYPE_CHECKING:  # pragma: no cover - typing only
    from mavplan.scenario.model import Scenario


def rally_item(lat: float, lon: float, alt: float) -> MissionItem:
    """A rally point; altitude above home (frame GLOBAL_RELATIVE_ALT, as QGC and MAVSDK send it)."""
    return MissionItem(seq=0, frame=MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT, command=MAV.MAV_CMD_NAV_RALLY_POINT,
                       autocontinue=0, x=lat, y=lon, z=alt, mission_type=RALLY)


def build_rally(scenario: Scenario) -> list[MissionItem]:
    """Rally points at the vehicle altitude above home (frame GLOBAL_RELATIVE_ALT, as QGC/MAVSDK)."""
    import numpy as np

    if not scenario.rally:
        return []
    lat, lon = scenario.frame.to_geodetic(np.asarray(scenario.rally, float).reshape(-1, 2))
    return [rally_item(float(a), float(b), float(scenario.vehicle.altitude))
            for a, b in zip(np.atleast_1d(lat), np.atleast_1d(lon))]


__all__ = ["rally_item", "build_rally"]
