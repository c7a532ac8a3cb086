"""Obstacles with heights (2.5-D maps): which obstacles block at a flight altitude.

An obstacle with a height blocks unless its top stays at least ``vehicle.vertical_clearance``
below the altitude flown: at cruise altitude A, an obstacle of height h blocks when
h + clearance > A. One without a height blocks at every altitude, as a no-fly zone does.
Heights and altitudes are both metres above home: mavplan assumes flat ground, the same
assumption behind a fixed flight altitude.

A World holds one such choice (the obstacles that block, and the ones flown over, kept for
the clearance checks of climbs and descents: mavplan.profile). Worlds that block the same
obstacles are the same world, so :class:`Worlds` builds each distinct one once.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Iterable

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from mavplan.scenario import Obstacle, Scenario
    from mavplan.world import World


def blocks(obstacle: "Obstacle", altitude: float, clearance: float) -> bool:
    """Whether an obstacle blocks a vehicle cruising at ``altitude`` (m above home)."""
    height = getattr(obstacle, "height", None)
    return height is None or height + clearance > altitude


def blocking_mask(scenario: "Scenario", altitude: float | None = None, extra: Iterable[int] = ()) -> np.ndarray:
    """One bool per scenario obstacle: True where it blocks at ``altitude`` (default: the
    vehicle's), or is one of ``extra`` (indices that must block whatever their height)."""
    alt = scenario.vehicle.altitude if altitude is None else altitude
    clearance = scenario.vehicle.vertical_clearance
    mask = np.fromiter((blocks(ob, alt, clearance) for ob in scenario.obstacles), bool, len(scenario.obstacles))
    extra = list(extra)
    if extra:
        mask[np.asarray(extra, int)] = True
    return mask


def has_heights(scenario: "Scenario") -> bool:
    """Whether any obstacle gives a height (otherwise every obstacle blocks at every altitude)."""
    return any(getattr(ob, "height", None) is not None for ob in scenario.obstacles)


class Worlds:
    """The worlds of one scenario, one per distinct set of blocking obstacles, built on first use."""

    def __init__(self, scenario: "Scenario", first: "World | None" = None):
        self.scenario = scenario
        self._cache: dict[bytes, "World"] = {}
        self._masks: dict[float, np.ndarray] = {}  # altitude -> blocking mask
        if first is not None:
            self._cache[np.asarray(first.blocking_mask, bool).tobytes()] = first

    def at(self, altitude: float | None = None, extra: Iterable[int] = ()) -> "World":
        """The world at ``altitude`` (default: the vehicle's), with ``extra`` obstacles blocking too."""
        from mavplan.world import World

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

    def for_query(self, query: int, extra: Iterable[int] = ()) -> "World":
        return self.at(self.scenario.cruise_altitude(query), extra)


__all__ = ["blocks", "blocking_mask", "has_heights", "Worlds"]
