"""MAVSDK's mission client (MissionRaw) as a ground station, for tests and benchmarks.

Run as a script: ``python mavsdk_gcs.py URL`` (a MAVSDK connection URL such as
``udpout://127.0.0.1:14550``). It waits for an autopilot, prints ``{"ready": true, ...}``,
then answers JSON requests on stdin, one per line:

- ``{"op": "upload", "type": "mission"|"fence"|"rally", "items": [[seq, frame, command,
  current, autocontinue, p1, p2, p3, p4, x, y, z, mission_type], ...]}`` ->
  ``{"result": "SUCCESS", "s": seconds}``: ``s`` times MAVSDK's blocking upload call alone
  (MISSION_COUNT to the final ACK; the items are converted beforehand);
- ``{"op": "download", "type": ...}`` -> ``{"result": ..., "s": ..., "items": [...]}``.
"""

import json
import sys
import time

from mavsdk import ComponentType, Configuration, Mavsdk
from mavsdk.plugins.mission_raw import MissionItem, MissionRaw, MissionRawResult
from mavsdk.plugins.mission_raw.mission_raw import MissionItemCStruct

FIELDS = ("seq", "frame", "command", "current", "autocontinue", "param1", "param2", "param3", "param4",
          "x", "y", "z", "mission_type")
UPLOAD = {"mission": "mavsdk_mission_raw_upload_mission", "fence": "mavsdk_mission_raw_upload_geofence",
          "rally": "mavsdk_mission_raw_upload_rally_points"}
DOWNLOAD = {"mission": "download_mission", "fence": "download_geofence", "rally": "download_rallypoints"}


def main() -> None:
    mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    mavsdk.add_any_connection(sys.argv[1])
    system = mavsdk.first_autopilot(10.0)
    if system is None:
        print(json.dumps({"ready": False, "error": "no autopilot within 10 s"}), flush=True)
        return
    raw = MissionRaw(system)
    print(json.dumps({"ready": True, "system": system.get_system_id()}), flush=True)
    for line in sys.stdin:
        req = json.loads(line)
        if req["op"] == "upload":
            items = [MissionItem(**dict(zip(FIELDS, row))) for row in req["items"]]
            array = (MissionItemCStruct * len(items))(*(it.to_c_struct() for it in items))
            call = getattr(raw._lib, UPLOAD[req["type"]])
            t = time.perf_counter()
            code = call(raw._require_handle(), array, len(items))
            s = time.perf_counter() - t
            print(json.dumps({"result": MissionRawResult(code).name, "s": s}), flush=True)
        elif req["op"] == "download":
            t = time.perf_counter()
            try:
                items = getattr(raw, DOWNLOAD[req["type"]])()
                result = "SUCCESS"
            except Exception as exc:  # MissionRawError
                items, result = [], getattr(getattr(exc, "result", None), "name", str(exc))
            s = time.perf_counter() - t
            rows = [[getattr(it, f) for f in FIELDS] for it in items]
            print(json.dumps({"result": result, "s": s, "items": rows}), flush=True)
        elif req["op"] == "quit":
            break


if __name__ == "__main__":
    main()
