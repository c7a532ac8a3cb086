"""MAVSDK's .plan and .waypoints importers (MissionRaw), for tests and benchmarks.

Run as a script: ``python mavsdk_import.py``. A MAVSDK ground station in its own process (the
C library can hang; a process can be killed). Two fake vehicles announce themselves with one
heartbeat each - sysid 1 as PX4, sysid 2 as ArduPilot - because the importer needs a connected
system and adds the home item only when that system is an ArduPilot one. It prints
``{"ready": ["ardupilot", "px4"]}``, then answers JSON requests on stdin, one per line:
``{"path": FILE, "autopilot": "px4"|"ardupilot", "kind": "plan"|"waypoints"}`` ->
``{"mission_items": [[seq, frame, command, current, autocontinue, p1, p2, p3, p4, x, y, z,
mission_type], ...], "geofence_items": [...], "rally_items": [...]}`` or ``{"error": TEXT}``.
"""

import json, socket, sys, time
from mavsdk import Mavsdk, Configuration, ComponentType
from mavsdk.plugins.mission_raw import MissionRaw
from pymavlink import mavutil

def free_port():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(("127.0.0.1", 0))
    p = s.getsockname()[1]; s.close(); return p

port = free_port()
mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
mavsdk.add_any_connection(f"udpin://127.0.0.1:{port}")
ids = {"px4": (1, mavutil.mavlink.MAV_AUTOPILOT_PX4), "ardupilot": (2, mavutil.mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA)}
deadline = time.time() + 10
while mavsdk.system_count() < 2 and time.time() < deadline:
    for sysid, ap in ids.values():
        c = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=sysid, source_component=1)
        c.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_QUADROTOR, ap, 0, 0, 0)
        c.close()
    time.sleep(0.2)
plugins = {}
for system in mavsdk.get_systems():
    for name, (sysid, _) in ids.items():
        if system.get_system_id() == sysid:
            plugins[name] = MissionRaw(system)
print(json.dumps({"ready": sorted(plugins)}), flush=True)
fields = ("seq", "frame", "command", "current", "autocontinue", "param1", "param2", "param3", "param4",
          "x", "y", "z", "mission_type")
for line in sys.stdin:
    req = json.loads(line)
    try:
        plugin = plugins[req["autopilot"]]
        if req.get("kind") == "waypoints":
            data = plugin.import_mission_planner_mission(req["path"])
        else:
            data = plugin.import_qgroundcontrol_mission(req["path"])
        out = {k: [[getattr(it, f) for f in fields] for it in getattr(data, k)]
               for k in ("mission_items", "geofence_items", "rally_items")}
    except Exception as exc:
        out = {"error": f"{type(exc).__name__}: {exc}"}
    print(json.dumps(out), flush=True)
