"""Transfers over an emulated telemetry radio: mavplan's two methods, MAVSDK's client, the floor.

  python benchmarks/bench_radio.py                          # every section (about 90 minutes)
  python benchmarks/bench_radio.py --only table --vehicles sim --runs 3
  python benchmarks/bench_radio.py --only bars,px4 --json radio.json

Every client runs in its own process behind `python -m mavplan.mavlink.radio_relay` (57600
baud, 10 bits a byte, a serialiser per direction, 65 ms one way, seeded whole-frame loss each
way), against `mavplan sim` or real SITL (speedup 1: the autopilots' own timers). Times count
from the client's process start to its end (mavplan: to the end of the verified upload;
MAVSDK: to the end of its upload call); ``upload_s`` is the transfer alone. After every run
the vehicle's list is read back on a second port without the radio (SITL's SERIAL1, tcp
5762 + 10 I; the sim's own port from another system id) and compared with what was sent,
so a reported success that is not one shows as a false success. The floor is the mission
protocol's: (2N + 2) one-way trips plus the bytes (mavplan.mavlink.radio.mission_floor_s).

Sections:
- table: N = 100 items, losses 0, 5 and 20 %: mavplan --method ftp (auto), --method mission,
  MAVSDK's mission_raw, on the sim and (MAVPLAN_SITL set) ArduCopter SITL.
- bars: ArduCopter SITL, N = 300 (+ home): no loss, a verified mavplan upload against
  MAVSDK's upload alone (bar: at most 1/5); 10 % loss each way, 10 verified uploads (bar:
  10/10, each at most 0.4 x the floor, 42.5 s); the 301-item mission-protocol upload at 10 %
  with seed 3 and more seeds.
- px4: PX4 SIH SITL (MAVPLAN_PX4_SITL), N = 300 by the mission protocol, no loss (bar:
  upload_s within 1.1 x the floor).
Exit status 1 if a bar fails.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from mavlink_helpers import free_udp_port  # noqa: E402

from mavplan.formats.render import render  # noqa: E402
from mavplan.frame import GeoPoint  # noqa: E402
from mavplan.mavlink import operations as ops  # noqa: E402
from mavplan.dialect import MAV  # noqa: E402
from mavplan.mavlink.link import connect  # noqa: E402
from mavplan.mavlink.radio import RadioLink, mission_floor_s  # noqa: E402
from mavplan.mavlink.transfer import Download  # noqa: E402
from mavplan.mavlink.verify import compare  # noqa: E402
from mavplan.mission.model import MISSION, Mission, MissionItem  # noqa: E402

PEERS = ROOT / "tests" / "peers"
HOME = GeoPoint(-35.363262, 149.165237, 584.0)  # ArduPilot SITL's default (CMAC)
SIK = dict(latency_ms=65.0, baud=57600)
CLIENTS = ("ftp", "mission", "mavsdk")


def mission(n: int, autopilot: str) -> Mission:
    items = [MissionItem(0, MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV.MAV_CMD_NAV_WAYPOINT, x=-35.3630 + (i % 25) * 2e-5,
                         y=149.1652 + (i // 25) * 2e-5, z=20.0 + i % 7) for i in range(n)]
    return Mission.assemble(autopilot, HOME, items)


class Vehicle:
    """Where the relay's vehicle side connects, where to read back from, and what it is."""

    def __init__(self, kind: str, instance: int = 45, px4_instance: int = 8):
        self.kind, self.proc, self.workdir = kind, None, None
        if kind == "sim":
            port = free_udp_port()
            self.proc = subprocess.Popen([sys.executable, "-m", "mavplan", "sim", "--listen",
                                          f"udpin:127.0.0.1:{port}", "--autopilot", "ardupilot"],
                                         stderr=subprocess.DEVNULL)
            self.url = self.readback_url = f"udpout:127.0.0.1:{port}"
            self.autopilot = "ardupilot"
            time.sleep(3.0)  # past the sim's boot-time NO_SPACE
        elif kind == "sitl":
            import tempfile

            self.workdir = tempfile.mkdtemp(prefix="bench-radio-sitl-")
            self.proc = subprocess.Popen([os.environ["MAVPLAN_SITL"], "copter", self.workdir, "--instance",
                                          str(instance), "--speedup", "1", "--wipe"], stdout=subprocess.DEVNULL,
                                         stderr=subprocess.DEVNULL, start_new_session=True)
            self.url = f"tcp:127.0.0.1:{5760 + 10 * instance}"
            self.readback_url = f"tcp:127.0.0.1:{5762 + 10 * instance}"
            self.autopilot = "ardupilot"
            self._settle()
        else:
            import tempfile

            from sitl_support import px4_launcher

            self.workdir = tempfile.mkdtemp(prefix="bench-radio-px4-")
            self.proc = subprocess.Popen([str(px4_launcher()), self.workdir, "--instance", str(px4_instance),
                                          "--speedup", "1", "--wipe", "--no-ulog"], stdout=subprocess.DEVNULL,
                                         stderr=subprocess.DEVNULL, start_new_session=True)
            self.url = f"udpin:127.0.0.1:{14540 + px4_instance}"
            self.readback_url = None
            self.autopilot = "px4"
            # PX4 SIH turns ATTITUDE (100 Hz), ATTITUDE_QUATERNION and GLOBAL_POSITION_INT (50 Hz)
            # on again about 35-40 s after start, as it comes up (measured): quiet it after that
            time.sleep(45.0)

    def _quiet_px4(self, listen_s: float = 3.0) -> None:
        """PX4 SITL's API link streams telemetry at up to 4 MB/s (onboard mode, -r 4000000), far
        beyond a 57600-baud radio: turn every stream but HEARTBEAT off (SET_MESSAGE_INTERVAL -1),
        through a relay without a radio, as a ground station on a slow link has the rates set low."""
        proc, url = relay(self, RadioLink(), 0)
        link = connect(url, timeout=10)
        try:
            vehicle = link.wait_vehicle(30)
            for _ in range(3):
                seen, end = set(), time.monotonic() + listen_s
                while time.monotonic() < end:
                    seen |= {m.get_msgId() for m in link.receive(0.1) if m.get_srcSystem() == vehicle.system}
                seen.discard(MAV.MAVLINK_MSG_ID_HEARTBEAT)
                if not seen:
                    break
                for msg_id in sorted(seen):
                    link.send(MAV.MAVLink_command_long_message(vehicle.system, vehicle.component,
                                                               MAV.MAV_CMD_SET_MESSAGE_INTERVAL, 0, msg_id, -1,
                                                               0, 0, 0, 0, 0))
                    time.sleep(0.02)
            print(f"  px4: streams left after quieting: {sorted(seen)}", file=sys.stderr)
        finally:
            link.close()
            proc.terminate()
            proc.communicate(timeout=10)

    def _settle(self) -> None:
        """Connect once directly (SITL starts on its first client) and wait out its boot-time NO_SPACE."""
        time.sleep(1.0)
        link = connect(self.url, timeout=20)
        try:
            link.wait_vehicle(30)
            r = ops.upload(link, mission(1, "ardupilot"), [MISSION], method="mission")
            assert r[0].ok, r[0].error
        finally:
            link.close()
        time.sleep(1.0)

    def clear(self) -> None:
        if self.kind == "px4":
            self._quiet_px4(2.0)  # streams off before each run (PX4 turns some on again as it goes)
        if self.readback_url is None:
            return
        link = connect(self.readback_url, source_system=254, timeout=10)
        try:
            link.wait_vehicle(10)
            ops.clear(link, [MISSION])
        finally:
            link.close()

    def holds(self, sent: Mission) -> bool | None:
        """Whether the vehicle holds ``sent``'s mission, read by the mission protocol on the second port."""
        if self.readback_url is None:
            return None
        link = connect(self.readback_url, source_system=254, timeout=10)
        try:
            link.wait_vehicle(10)
            down = link.run(Download(MISSION, link.vehicle.target))
            return down.ok and compare(sent.items(MISSION), down.received, self.autopilot) is None
        finally:
            link.close()

    def stop(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()


def relay(vehicle: Vehicle, link: RadioLink, seed: int) -> tuple[subprocess.Popen, str]:
    port = free_udp_port()
    proc = subprocess.Popen([sys.executable, "-m", "mavplan.mavlink.radio_relay", "--ground",
                             f"udpin:127.0.0.1:{port}", "--vehicle", vehicle.url, "--latency", str(link.latency_ms),
                             "--baud", str(link.baud), "--loss", str(link.loss), "--buffer", str(link.buffer_bytes),
                             "--seed", str(seed)], stderr=subprocess.PIPE, text=True)
    proc.stderr.readline()  # "radio_relay: ... <-> ...": listening
    return proc, f"udpout:127.0.0.1:{port}"


def run_client(client: str, url: str, sent: Mission, file: Path, timeout: float) -> dict:
    t0 = time.monotonic()
    if client == "mavsdk":
        proc = subprocess.Popen([sys.executable, str(PEERS / "mavsdk_gcs.py"), url.replace("udpout:", "udpout://")],
                                stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        try:
            hello = json.loads(proc.stdout.readline() or "{}")
            if not hello.get("ready"):
                return {"ok": False, "total_s": time.monotonic() - t0, "error": "MAVSDK found no autopilot"}
            rows = [[it.seq, it.frame, it.command, it.current, it.autocontinue, it.param1, it.param2, it.param3,
                     it.param4, it.x_int, it.y_int, it.z, it.mission_type] for it in sent.items(MISSION)]
            proc.stdin.write(json.dumps({"op": "upload", "type": "mission", "items": rows}) + "\n")
            proc.stdin.flush()
            answer = json.loads(proc.stdout.readline() or "{}")
            total = time.monotonic() - t0
            return {"ok": answer.get("result") == "SUCCESS", "total_s": total, "upload_s": answer.get("s"),
                    "error": None if answer.get("result") == "SUCCESS" else answer.get("result")}
        finally:
            proc.kill()
            proc.wait()
    method = "auto" if client == "ftp" else "mission"
    try:
        r = subprocess.run([sys.executable, "-m", "mavplan", "upload", str(file), "--connect", url, "--type",
                            "mission", "--method", method, "--json"], capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"ok": False, "total_s": time.monotonic() - t0, "error": "timed out"}
    total = time.monotonic() - t0
    line = json.loads(r.stdout.splitlines()[0]) if r.stdout.strip() else {}
    return {"ok": r.returncode == 0, "total_s": total, "upload_s": line.get("upload_s"),
            "verify_s": line.get("verify_s"), "retries": line.get("retries"), "method": line.get("method"),
            "error": line.get("error") or (r.stderr.strip().splitlines() or [""])[-1][:300]}


def runs(vehicle: Vehicle, client: str, n: int, loss: float, count: int, seed0: int = 0, workdir: Path = Path("."),
         buffer_bytes: int = 0) -> list[dict]:
    sent = mission(n, vehicle.autopilot)
    file = workdir / f"m{n}_{vehicle.autopilot}.waypoints" if vehicle.autopilot == "ardupilot" else \
        workdir / f"m{n}_{vehicle.autopilot}.plan"
    file.write_text(render("waypoints" if vehicle.autopilot == "ardupilot" else "plan", sent))
    out = []
    for k in range(count):
        vehicle.clear()
        proc, url = relay(vehicle, RadioLink(loss=loss, buffer_bytes=buffer_bytes, **SIK), seed0 + k)
        try:
            time.sleep(0.3)
            r = run_client(client, url, sent, file, timeout=900)
        finally:
            proc.terminate()
            stats = proc.communicate(timeout=10)[1].strip().splitlines()
        r["relay"] = json.loads(stats[-1]) if stats and stats[-1].startswith("{") else None
        r["seed"] = seed0 + k
        r["holds"] = vehicle.holds(sent)
        r["false_success"] = bool(r["ok"] and r["holds"] is False)
        print(f"  {vehicle.kind} {client} n={n} loss={loss:g} seed={seed0 + k}: ok={r['ok']} "
              f"total={r['total_s']:.2f}s upload={r.get('upload_s')} holds={r['holds']} "
              f"{'' if r['ok'] else r.get('error') or ''}",
              file=sys.stderr, flush=True)
        out.append(r)
        time.sleep(1.5)  # SITL drops an FTP session 3 s after its last message; a new link starts clean
    return out


def summary(rs: list[dict], floor: float) -> dict:
    ok = [r for r in rs if r["ok"]]
    totals = sorted(r["total_s"] for r in ok)
    uploads = sorted(r["upload_s"] for r in ok if r.get("upload_s") is not None)
    return {"runs": len(rs), "ok": len(ok), "false_successes": sum(r["false_success"] for r in rs),
            "total_median_s": statistics.median(totals) if totals else None,
            "total_min_s": totals[0] if totals else None, "total_max_s": totals[-1] if totals else None,
            "upload_median_s": statistics.median(uploads) if uploads else None,
            "floor_s": floor, "total_over_floor": statistics.median(totals) / floor if totals else None,
            "totals_s": [round(t, 2) for t in totals], "errors": [r["error"] for r in rs if not r["ok"]]}


def table(vehicles: list[Vehicle], count: int, workdir: Path, n: int = 100) -> dict:
    out = {}
    floor = mission_floor_s(n, RadioLink(**SIK))
    for v in vehicles:
        for loss in (0.0, 0.05, 0.2):
            for client in CLIENTS:
                out[f"{v.kind}/{int(loss * 100)}%/{client}"] = summary(runs(v, client, n, loss, count, 100, workdir),
                                                                      floor)
    return out


def bars(v: Vehicle, workdir: Path, tries: int = 10, mavsdk_runs: int = 3, seeds: int = 5) -> dict:
    floor = mission_floor_s(300, RadioLink(**SIK))
    out = {"floor_300_s": floor}
    ours = summary(runs(v, "ftp", 300, 0.0, 5, 0, workdir), floor)
    theirs = summary(runs(v, "mavsdk", 300, 0.0, mavsdk_runs, 0, workdir), floor)
    out["no_loss"] = {"mavplan_verified": ours, "mavsdk_upload": theirs,
                      "ratio": ours["total_median_s"] / theirs["total_median_s"]
                      if ours["total_median_s"] and theirs["total_median_s"] else None}
    lossy = runs(v, "ftp", 300, 0.10, tries, 1000, workdir)
    out["loss_10"] = summary(lossy, floor)
    out["loss_10"]["worst_over_floor"] = max(r["total_s"] for r in lossy) / floor
    out["loss_10"]["held_exactly"] = sum(bool(r["holds"]) for r in lossy)
    out["mission_method_10"] = summary(runs(v, "mission", 300, 0.10, seeds, 3, workdir), floor)
    return out


def px4(v: Vehicle, workdir: Path, count: int = 3) -> dict:
    floor = mission_floor_s(300, RadioLink(**SIK))
    rs = runs(v, "mission", 300, 0.0, count, 0, workdir)
    s = summary(rs, floor)
    s["upload_over_floor"] = s["upload_median_s"] / floor if s["upload_median_s"] else None
    return s


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", default="table,bars,px4")
    ap.add_argument("--vehicles", default="sim,sitl", help="for the table: sim, sitl or both")
    ap.add_argument("--runs", type=int, default=3, help="runs per table cell")
    ap.add_argument("--tries", type=int, default=10, help="10 %% loss tries for the bar")
    ap.add_argument("--instance", type=int, default=45, help="ArduPilot SITL instance (ports 5760 + 10 I)")
    ap.add_argument("--px4-instance", type=int, default=8)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    only = set(args.only.split(","))
    workdir = Path(os.environ.get("TMPDIR", "/tmp")) / "bench-radio"
    workdir.mkdir(exist_ok=True)
    report: dict = {"link": SIK, "load": os.getloadavg()}
    failed = []
    sitl = None
    try:
        if "table" in only:
            vehicles = []
            for kind in args.vehicles.split(","):
                if kind == "sitl" and not os.environ.get("MAVPLAN_SITL"):
                    print("table: MAVPLAN_SITL is not set: no ArduCopter SITL", file=sys.stderr)
                    continue
                vehicles.append(sitl := Vehicle("sitl", args.instance) if kind == "sitl" else Vehicle("sim"))
            report["table"] = table(vehicles, args.runs, workdir)
            for v in vehicles:
                if v is not sitl:
                    v.stop()
        if "bars" in only and os.environ.get("MAVPLAN_SITL"):
            sitl = sitl or Vehicle("sitl", args.instance)
            b = report["bars"] = bars(sitl, workdir, args.tries)
            if not (b["no_loss"]["ratio"] is not None and b["no_loss"]["ratio"] <= 0.2):
                failed.append("no loss: verified upload <= 1/5 of MAVSDK's upload")
            l10 = b["loss_10"]
            if not (l10["ok"] == l10["runs"] == l10["held_exactly"] and l10["worst_over_floor"] <= 0.4):
                failed.append("10 % loss: 10/10 verified, each <= 0.4 x floor, vehicle holds the items")
            if any(s.get("false_successes") for s in (b["no_loss"]["mavplan_verified"], l10, b["mission_method_10"])):
                failed.append("a false success")
        if sitl is not None:
            sitl.stop()
        if "px4" in only and os.environ.get("MAVPLAN_PX4_SITL"):
            v = Vehicle("px4", px4_instance=args.px4_instance)
            try:
                p = report["px4"] = px4(v, workdir)
            finally:
                v.stop()
            if not (p["upload_over_floor"] is not None and p["upload_over_floor"] <= 1.1):
                failed.append("PX4 SIH: within 1.1 x the floor")
    finally:
        if sitl is not None:
            sitl.stop()
    report["failed"] = failed
    text = json.dumps(report, indent=1, default=str)
    if args.json:
        Path(args.json).write_text(text)
    print(text)
    for f in failed:
        print(f"FAIL: {f}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
