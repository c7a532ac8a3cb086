"""A fleet on real autopilots: one SITL per vehicle of a scenario's fleet, each at its first
start with its own system id, and `mavplan fly` with a --connect and a --log per vehicle.

    python benchmarks/fleet_sitl.py SCENARIO --out DIR [--instance 21] [--speedup 1] [--planner visibility]
                                    [--solo] [--px4-instance 1]

ArduCopter 4.6.2 SITL (run-sitl, instances --instance and up: TCP 5760 + 10 I) for the
members whose autopilot is ardupilot; PX4 1.15 SIH (run-px4-sitl, instances --px4-instance and
up: system I + 1, udpin 14540 + I) for px4 ones, whose fleet sysid must then be I + 1. Writes
DIR/report (mavplan's fleet report), DIR/fly.json (the exit code, the wall time) and keeps each
SITL's folder (DIR/sitl-NAME, its logs). With ``--solo``, each vehicle is then flown again on
its own (a fleet of one, on a fresh SITL) into DIR/solo-NAME, for the makespan bar.

check_fleet_flight.py reads the bars from the logs, on its own.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
from plane_sitl import start_sitl  # noqa: E402

PX4_LAUNCHER = os.environ.get("MAVPLAN_PX4_SITL", "/work/shared/sitl/px4/run-px4-sitl")


def homes(doc: dict) -> dict[str, str]:
    """Each member's first start as LAT,LON,ALT (the scenario's own frame, via mavplan's loader)."""
    from mavplan.scenario.files import parse_scenario

    sc = parse_scenario(doc, label="fleet")
    out = {}
    for m in sc.fleet:
        lat, lon = sc.frame.to_geodetic(np.asarray(sc.queries[m.queries[0]].start, float))
        out[m.name] = f"{float(lat):.7f},{float(lon):.7f},{sc.origin.alt:g}"
    return out


class Px4:
    def __init__(self, workdir: Path, instance: int, speedup: float, home: str):
        workdir.mkdir(parents=True, exist_ok=True)
        self.workdir, self.instance = workdir, instance
        self.process = subprocess.Popen([PX4_LAUNCHER, str(workdir), "--instance", str(instance), "--speedup",
                                         f"{speedup:g}", "--wipe", "--home", home], stdout=subprocess.DEVNULL,
                                        stderr=subprocess.DEVNULL, start_new_session=True)
        self.url = f"udpin:127.0.0.1:{14540 + instance}"
        self.logs = workdir / "log"

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()


def start_all(doc: dict, out: Path, instance: int, px4_instance: int, speedup: float, tag: str) -> dict:
    sims = {}
    at = homes(doc)
    fleet = doc["fleet"]
    px4 = 0
    for k, m in enumerate(fleet):
        autopilot = m.get("autopilot", doc["vehicle"].get("autopilot", "ardupilot"))
        work = out / f"{tag}-{m['name']}"
        if autopilot == "px4":  # the n-th PX4 is instance --px4-instance + n: system id that + 1
            sims[m["name"]] = Px4(work, px4_instance + px4, speedup, at[m["name"]])
            px4 += 1
        else:
            sims[m["name"]] = start_sitl(work, instance + k, speedup, home=at[m["name"]] + ",0", vehicle="copter",
                                         sysid=m.get("sysid", k + 1))
    return sims


class UtcWatch:
    """What each ArduPilot SITL takes the time to be (SYSTEM_TIME's UTC, set from its simulated
    GPS) against this machine's clock, read on its second serial port (TCP 5762 + 10 I) with a
    plain pymavlink connection while the fleet flies: SITL's GPS time is not the wall clock's
    (measured: 2 to 3 s behind it, and a whole second apart between two instances started in
    different seconds), so logs aligned by GPS time alone are off by that between vehicles."""

    def __init__(self, sims: dict):
        import threading

        self.samples: dict[str, list[tuple[float, float]]] = {n: [] for n in sims}
        self.boots: dict[str, list[tuple[float, float]]] = {n: [] for n in sims if isinstance(sims[n], Px4)}
        self.stop = threading.Event()
        self.threads = [threading.Thread(target=self._watch_px4 if isinstance(s, Px4) else self._watch, args=(n, s),
                                         daemon=True) for n, s in sims.items() if hasattr(s, "instance")]
        for th in self.threads:
            th.start()

    def _watch(self, name: str, sim) -> None:
        from pymavlink import mavutil

        try:
            conn = mavutil.mavlink_connection(f"tcp:127.0.0.1:{5762 + 10 * sim.instance}", retries=60)
        except Exception:  # noqa: BLE001 - no second port: no figure
            return
        asked = 0.0
        while not self.stop.is_set():
            if time.monotonic() - asked > 5.0:  # until it streams (the link may be up before the vehicle)
                conn.mav.command_long_send(0, 0, 511, 0, 2, 500000, 0, 0, 0, 0, 0)  # SYSTEM_TIME at 2 Hz
                asked = time.monotonic()
            m = conn.recv_match(type="SYSTEM_TIME", blocking=True, timeout=0.5)
            if m is not None and m.time_unix_usec > 1e15:
                self.samples[name].append((time.time(), m.time_unix_usec / 1e6))
        conn.close()

    def _watch_px4(self, name: str, sim) -> None:
        """PX4 SIH sets no GPS time, so its ULog has only its boot clock: the time_boot_ms of
        LOCAL_POSITION_NED (streamed on its GCS link, UDP 18570 + I; PX4 stamps it with the
        sample's boot time, as its log does) against the wall clock."""
        from pymavlink import mavutil

        conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{18570 + sim.instance}", source_system=250)
        asked = 0.0
        while not self.stop.is_set():
            if time.monotonic() - asked > 2.0:  # PX4 answers whoever speaks to it first
                conn.mav.heartbeat_send(6, 8, 0, 0, 0)  # a GCS
                asked = time.monotonic()
            m = conn.recv_match(type="LOCAL_POSITION_NED", blocking=True, timeout=0.5)
            if m is not None and m.time_boot_ms > 0:
                self.boots[name].append((time.time(), m.time_boot_ms / 1e3))
        conn.close()

    def boot_clocks(self) -> dict[str, dict]:
        """Per PX4 vehicle: its boot clock on the wall clock, wall = boot_utc_s + rate x boot (PX4
        SIH's clock runs a little slow even at speedup 1): a line through the least late message
        of each of 20 spans of the flight (a message arrives late, never early)."""
        out = {}
        for n, rows in self.boots.items():
            if len(rows) < 40:
                continue
            wall, boot = np.array(rows).T
            keep = [k[np.argmin(wall[k] - boot[k])] for k in np.array_split(np.arange(len(rows)), 20)]
            rate, at_boot = np.polyfit(boot[keep], wall[keep], 1)
            late = wall - (at_boot + rate * boot)
            out[n] = {"boot_utc_s": round(float(at_boot), 4), "rate": round(float(rate), 6),
                      "late_median_s": round(float(np.median(late)), 4), "samples": len(rows)}
        return out

    def offsets(self) -> dict[str, dict]:
        """Per vehicle: its UTC minus this machine's (the median over the flight; the least is
        the least late message) and how many samples."""
        self.stop.set()
        for th in self.threads:
            th.join(timeout=3)
        out = {}
        for n, rows in self.samples.items():
            if rows:
                d = np.array([utc - wall for wall, utc in rows])
                out[n] = {"median_s": round(float(np.median(d)), 4), "max_s": round(float(d.max()), 4),
                          "samples": len(d)}
        return out


def fly(scenario: Path, sims: dict, report: Path, planner: str, timeout: float) -> dict:
    args = [sys.executable, "-m", "mavplan", "fly", str(scenario), "--planner", planner, "--report", str(report),
            "--json", "--wait", "60"]
    for name, sim in sims.items():
        args += ["--connect", f"{name}={sim.url}", "--log", f"{name}={sim.logs}"]
    watch = UtcWatch(sims)
    t0 = time.monotonic()
    try:
        r = subprocess.run(args, capture_output=True, text=True, timeout=timeout)
    finally:
        offsets = watch.offsets()
        boots = watch.boot_clocks()
    return {"exit_code": r.returncode, "wall_s": round(time.monotonic() - t0, 1), "stderr": r.stderr[-6000:],
            "utc_offsets": offsets, "boot_clocks": boots, "summary": json.loads(r.stdout.splitlines()[-1]) if r.stdout.strip() else None}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scenario", type=Path)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--instance", type=int, default=21)
    ap.add_argument("--px4-instance", type=int, default=1)
    ap.add_argument("--speedup", type=float, default=1.0)
    ap.add_argument("--planner", default="visibility")
    ap.add_argument("--solo", action="store_true", help="also fly each vehicle on its own")
    ap.add_argument("--timeout", type=float, default=1200.0)
    args = ap.parse_args()
    doc = yaml.safe_load(args.scenario.read_text())
    args.out.mkdir(parents=True, exist_ok=True)
    sims = start_all(doc, args.out, args.instance, args.px4_instance, args.speedup, "sitl")
    try:
        time.sleep(1.0)
        result = fly(args.scenario, sims, args.out / "report", args.planner, args.timeout)
    finally:
        for sim in sims.values():
            sim.stop()
    result["logs"] = {n: str(s.logs) for n, s in sims.items()}
    result["speedup"] = args.speedup
    (args.out / "fly.json").write_text(json.dumps(result, indent=1) + "\n")
    print(f"fleet: exit {result['exit_code']} in {result['wall_s']} s of wall time", flush=True)
    if args.solo:
        for m in doc["fleet"]:
            alone = copy.deepcopy(doc)
            alone["fleet"] = [m]
            path = args.out / f"solo-{m['name']}.yaml"
            path.write_text(yaml.safe_dump(alone, sort_keys=False))
            sims = start_all(alone, args.out, args.instance, args.px4_instance, args.speedup, "solo")
            try:
                time.sleep(1.0)
                r = fly(path, sims, args.out / f"solo-{m['name']}-report", args.planner, args.timeout)
            finally:
                for sim in sims.values():
                    sim.stop()
            r["logs"] = {n: str(s.logs) for n, s in sims.items()}
            (args.out / f"solo-{m['name']}.json").write_text(json.dumps(r, indent=1) + "\n")
            print(f"{m['name']} alone: exit {r['exit_code']} in {r['wall_s']} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
