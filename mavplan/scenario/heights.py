"""Obstacles with heights (2.5-D maps): which obstacles block at a flight altitude.

An obstacle with a height blocks unless its top stays at least ``vehicle.vertical_clearance``
below the altitude flown: at cruise altitude A, an obstacle of height h blocks when
h + clearance > A. One without a height blocks at every altitude, as a no-fly zone does.
Heights and altitudes are both metres above home: mavplan assumes flat ground, the same
assumption behind a fixed flight altitude.

A World holds one such choice (the obstacles that block, and the ones flown over, kept for
the clearance checks of climbs and descents); mavplan.world.worlds builds each distinct one once.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Iterable

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from mavplan.scenario.model import Obstacle, Scenario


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


__all__ = ["blocks", "blocking_mask", "has_heights"]
