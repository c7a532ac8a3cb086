"""MAVSDK's mission server acting as a vehicle (system 1, component 1), for tests and benchmarks.

Run as a script: ``python mavsdk_vehicle.py PORT``. It listens on udpin://127.0.0.1:PORT and
prints JSON lines on stdout: ``{"ready": true}`` once up, then one line per mission it
receives, ``{"incoming": RESULT, "items": [[seq, frame, command, current, autocontinue,
p1, p2, p3, p4, x, y, z, mission_type], ...]}``, and ``{"clear": TYPE}`` per clear.
MAVSDK can hang (a zero-count upload freezes it), so callers run it in a subprocess with a
hard timeout and kill it when done.
"""

import json
import sys
import threading
import time

from mavsdk import ComponentType, Configuration, Mavsdk
from mavsdk.plugins.mission_raw_server import MissionRawServer

FIELDS = ("seq", "frame", "command", "current", "autocontinue", "param1", "param2", "param3", "param4",
          "x", "y", "z", "mission_type")
lock = threading.Lock()


def emit(obj) -> None:
    with lock:
        sys.stdout.write(json.dumps(obj) + "\n")
        sys.stdout.flush()


def main() -> None:
    port = int(sys.argv[1])
    mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.AUTOPILOT))
    mavsdk.add_any_connection(f"udpin://127.0.0.1:{port}")
    server = MissionRawServer(mavsdk.server_component())

    def incoming(result, plan, _ud):
        items = [[getattr(it, f) for f in FIELDS] for it in plan.mission_items]
        emit({"incoming": result.name, "t": time.monotonic(), "items": items})

    def cleared(kind, _ud):
        emit({"clear": int(kind) if not isinstance(kind, int) else kind})

    server.subscribe_incoming_mission(incoming)
    server.subscribe_clear_all(cleared)
    emit({"ready": True})
    for line in sys.stdin:  # runs until the parent closes stdin or kills us
        if line.strip() == "quit":
            break


if __name__ == "__main__":
    main()
