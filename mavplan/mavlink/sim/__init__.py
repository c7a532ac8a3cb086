"""`mavplan sim`: a simulated vehicle that speaks MAVLink like PX4 or ArduPilot, faults included.

It is a test double, not a flight simulator: the endpoint (:mod:`.endpoint`) carries
messages and faults (:mod:`.faults`); the mission protocol and storage are
:mod:`mavplan.mavlink.server`'s.
"""

from mavplan.mavlink.sim.endpoint import DEFAULT_HOME, SimConfig, SimVehicle
from mavplan.mavlink.sim.faults import LinkFaults

__all__ = ["SimVehicle", "SimConfig", "LinkFaults", "DEFAULT_HOME"]
