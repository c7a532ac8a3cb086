"""The survey bar on a real autopilot: the survey of a field flown by `mavplan fly --survey` on
ArduCopter 4.6.2 SITL (speedup 20), and the dataflash log read here on its own: DFReader for POS
(airborne) and MISE (when each DO_SET_CAM_TRIGG_DIST ran), pyproj's own
frame, shapely on the scenario file's raw obstacles (tests/survey_check.py).

- the log's track keeps the wingspan from every raw obstacle (the bar);
- the ground within half a spacing of the track while the camera was on (sampled every 0.5 m),
  beside what `mavplan fly` reported.

    python benchmarks/check_survey_flight.py                         # the L-shaped field, SITL instance 10
    python benchmarks/check_survey_flight.py FIELD.yaml --instance 12 --json out.json --keep DIR
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml
from pyproj import Proj

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from survey_check import Field, camera_track, local_xy, print_bars, raster_coverage, read_dataflash  # noqa: E402

FIELD = ROOT / "benchmarks" / "data" / "survey_maps" / "l-field.yaml"
LAUNCHER = os.environ.get("MAVPLAN_SITL", str(ROOT.parent.parent / "shared" / "sitl" / "run-sitl"))
SPEEDUP = 20


def home_of(field: Path, survey: int) -> str:
    doc = yaml.safe_load(field.read_text())
    o = doc["origin"]
    x, y = doc["surveys"][survey]["start"]
    lon, lat = Proj(proj="aeqd", lat_0=o["lat"], lon_0=o["lon"], ellps="WGS84")(x, y, inverse=True)
    return f"{lat:.7f},{lon:.7f},{o.get('alt', 0.0):g},0"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("field", nargs="?", default=str(FIELD))
    ap.add_argument("--survey", type=int, default=0)
    ap.add_argument("--instance", type=int, default=10)
    ap.add_argument("--keep", default=None, help="keep the SITL folder and fly's report in DIR")
    ap.add_argument("--json", default=None, help="write the figures as JSON to FILE ('-': stdout)")
    args = ap.parse_args()
    field = Path(args.field).resolve()
    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="survey-sitl-"))
    work.mkdir(parents=True, exist_ok=True)
    sitl = subprocess.Popen([LAUNCHER, "copter", str(work / "sitl"), "--speedup", str(SPEEDUP), "--instance",
                             str(args.instance), "--home", home_of(field, args.survey), "--wipe"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        time.sleep(1.0)
        t_wall = time.perf_counter()
        fly = subprocess.run([sys.executable, "-m", "mavplan", "fly", str(field), "--survey", str(args.survey),
                              "--connect", f"tcp:127.0.0.1:{5760 + 10 * args.instance}", "--report",
                              str(work / "report"), "--log", str(work / "sitl" / "logs"), "--json", "--wait", "60"],
                             capture_output=True, text=True, timeout=3600)
        wall = time.perf_counter() - t_wall
        if fly.returncode not in (0, 8):
            print(fly.stderr[-3000:], file=sys.stderr)
            return 1
        # read while the autopilot runs: stopped, it may not have written its last blocks
        log = max((work / "sitl" / "logs").glob("*.BIN"), key=lambda p: p.stat().st_mtime)
        pos, cam = read_dataflash(log)  # the whole log: the one flight of a SITL started for it
    finally:
        sitl.send_signal(signal.SIGTERM)
        try:
            sitl.wait(timeout=10)
        except subprocess.TimeoutExpired:
            sitl.kill()
    report = json.loads(fly.stdout)
    spec = Field.read(field, args.survey)
    xy = local_xy(spec.origin, pos[:, 1], pos[:, 2])
    clearance = spec.clearance(xy)
    legs, lanes = camera_track(xy, pos[:, 0], cam)
    coverage, samples = raster_coverage(spec.target(), legs, spec.spacing / 2, step=0.5)
    t0, t1 = float(pos[0, 0]), float(pos[-1, 0])
    doc = {"field": str(field.relative_to(ROOT) if field.is_relative_to(ROOT) else field), "survey": args.survey,
           "speedup": SPEEDUP, "log": log.name, "flight_s": round(t1 - t0, 1), "wall_s": round(wall, 1),
           "samples": int(len(pos)), "min_clearance_m": round(clearance, 4), "wingspan_m": spec.wingspan,
           "camera_lanes": lanes, "coverage_from_log": round(coverage, 5), "coverage_samples": samples,
           "fly": {"ok": report["ok"], "closest_approach_m": report["closest_approach_m"],
                   "max_cross_track_m": report["max_cross_track_m"], "margin_m": report["tracking_margin_m"],
                   "coverage": report["survey"]["coverage"], "planned_coverage": report["survey"]["planned_coverage"],
                   "camera_on_from": report["survey"]["camera_on_from"],
                   "simulator_closest_m": (report.get("simulator_truth") or {}).get("closest_approach_m")}}
    doc["bars"] = {"the log's track keeps the wingspan from every raw obstacle": bool(clearance >= spec.wingspan)}
    print(f"{doc['field']} survey {args.survey} on ArduCopter SITL (speedup {SPEEDUP}): {doc['flight_s']:.0f} s of "
          f"flight ({doc['wall_s']:.0f} s wall), {doc['samples']} POS samples, {doc['camera_lanes']} camera-on lanes")
    print(f"  least clearance of the log's track from a raw obstacle: {clearance:.3f} m (wingspan {spec.wingspan:g} m); "
          f"fly said {report['closest_approach_m']:.3f} m, the simulator's truth "
          f"{doc['fly']['simulator_closest_m']} m")
    print(f"  ground seen (within half a spacing of the track while the camera was on): {100 * coverage:.2f} % "
          f"(fly said {100 * report['survey']['coverage']:.2f} %, planned {100 * report['survey']['planned_coverage']:.2f} %)")
    if not args.keep:
        shutil.rmtree(work, ignore_errors=True)
    return print_bars(doc, args.json)


if __name__ == "__main__":
    sys.exit(main())
