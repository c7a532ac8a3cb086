"""The worlds of one scenario, one per distinct set of obstacles that block (2.5-D maps:
mavplan.scenario.heights): queries at altitudes where the same obstacles block share one."""

from __future__ import annotations

from typing import Iterable

import numpy as np

from mavplan.scenario.heights import blocking_mask
from mavplan.scenario.model import Scenario
from mavplan.world.free_space import World


class Worlds:
    """The worlds of one scenario, one per distinct set of blocking obstacles, built on first use."""

    def __init__(self, scenario: Scenario, first: World | None = None):
        self.scenario = scenario
        self._cache: dict[bytes, World] = {}
        self._masks: dict[float, np.ndarray] = {}  # altitude -> blocking mask
        if first is not None:
            self._cache[np.asarray(first.blocking_mask, bool).tobytes()] = first

    def at(self, altitude: float | None = None, extra: Iterable[int] = ()) -> World:
        """The world at ``altitude`` (default: the vehicle's), with ``extra`` obstacles blocking too."""
        alt = self.scenario.vehicle.altitude if altitude is None else float(altitude)
        if alt not in self._masks:
            self._masks[alt] = blocking_mask(self.scenario, alt)
        mask = self._masks[alt]
        extra = list(extra)
        if extra:
            mask = mask.copy()
            mask[np.asarray(extra, int)] = True
        key = mask.tobytes()
        if key not in self._cache:
            self._cache[key] = World.from_scenario(self.scenario, mask=mask)
        return self._cache[key]

    def for_query(self, query: int, extra: Iterable[int] = ()) -> World:
        return self.at(self.scenario.cruise_altitude(query), extra)


__all__ = ["Worlds"]
