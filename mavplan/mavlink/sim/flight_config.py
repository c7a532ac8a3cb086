"""What the simulated vehicle's flight is like (``mavplan sim --fly``): speeds, limits, faults.

Apart from :mod:`.flight` so that a vehicle that does not fly (and the command line that
builds its configuration) never loads the flight model's numpy and pyproj.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

G = 9.81


@dataclass
class FlightFaults:
    refuse_arm: str | None = None  # arming is refused with this reason
    vanish_after_s: float | None = None  # the link goes silent this long (sim s) after arming
    drift: tuple[int, float] | None = None  # at mission item SEQ, blown METRES to the left of the course


@dataclass
class FlightConfig:
    plane: bool = False
    speed: float = 5.0  # m/s until DO_CHANGE_SPEED
    accel: float = 2.0  # m/s^2 (copter)
    climb: float = 2.5  # m/s
    descend: float = 1.0  # m/s
    cruise: float = 18.0  # m/s (plane)
    bank_deg: float = 45.0  # plane bank limit: turn radius v^2 / (g tan(bank))
    accept_m: float = 0.5  # copter waypoint acceptance radius
    ready_s: float = 4.0  # GPS fix and pre-arm checks pass this long after boot
    rtl_alt: float | None = None  # RTL altitude above home (None: keep the current one)
    heading_deg: float = 90.0  # the compass bearing it faces on the ground before take-off
    faults: FlightFaults = field(default_factory=FlightFaults)

    @property
    def turn_radius(self) -> float:
        return self.cruise ** 2 / (G * math.tan(math.radians(self.bank_deg)))


__all__ = ["FlightConfig", "FlightFaults", "G"]
