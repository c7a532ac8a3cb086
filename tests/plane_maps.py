"""Plane fields of the tests' own (written to a temporary folder by the tests that fly them)."""

from __future__ import annotations

from pathlib import Path

# The straight line from the start is blocked by a block in the middle, with boxes above and
# below it that leave little room: the plane turns close round the block's corner (at its
# wingspan and margin). The goal has room to circle or to land straight on.
SLALOM = """\
name: plane-slalom
origin: {lat: -35.363262, lon: 149.165237, alt: 584.0}
area: [[0, 0], [760, 0], [760, 450], [0, 450]]
vehicle: {type: plane, wingspan: 2.0, altitude: 40.0, speed: 18.0, autopilot: ardupilot}
obstacles:
  - polygon: [[370, 180], [400, 180], [400, 270], [370, 270]]
  - polygon: [[280, 350], [320, 350], [320, 430], [280, 430]]
  - polygon: [[280, 20], [320, 20], [320, 90], [280, 90]]
  - circle: {center: [470, 380], radius: 18}
  - circle: {center: [680, 60], radius: 15}
queries:
  - {start: [70, 225], goal: [530, 215]}
"""

# A long narrow strip: no loiter circle fits anywhere, a landing straight on does.
STRIP = """\
name: plane-strip
origin: {lat: -35.363262, lon: 149.165237, alt: 584.0}
area: [[0, 0], [1100, 0], [1100, 110], [0, 110]]
vehicle: {type: plane, wingspan: 2.0, altitude: 30.0, speed: 15.0, autopilot: ardupilot}
obstacles:
  - circle: {center: [500, 100], radius: 8}
queries:
  - {start: [40, 55], goal: [700, 55]}
"""

# ArduPlane 4.6.2 SITL's guidance parameters (its params/plane.parm), as fly reads them
SITL_PLANE = {"AIRSPEED_CRUISE": 22.0, "AIRSPEED_MIN": 10.0, "AIRSPEED_MAX": 30.0, "ROLL_LIMIT_DEG": 65.0,
              "NAVL1_PERIOD": 15.0, "NAVL1_DAMPING": 0.75, "WP_RADIUS": 50.0, "WP_LOITER_RAD": 80.0}


def write(folder: Path, text: str, name: str) -> Path:
    path = Path(folder) / f"{name}.yaml"
    path.write_text(text)
    return path
