"""The MAVLink transfer bars, measured over loopback UDP (see benchmarks/README.md).

  python benchmarks/bench_mavlink.py                 # every section, about 6 minutes
  python benchmarks/bench_mavlink.py --only mavsdk,sim
  python benchmarks/bench_mavlink.py --tries 10 --json out.json

Sections:
- mavsdk: MAVSDK's mission server as the vehicle; mavplan uploads 100 and 1000 items, median of 5,
  MISSION_COUNT to the final ACK. Bars: 10 ms and 100 ms.
- sim: `mavplan sim --autopilot px4` in its own process; MAVSDK's client and mavplan's upload
  the same 1000 items to it in turn, 5 pairs. Bar: the sim's CPU to serve 1000 items (from
  /proc, median) under 50 ms. mavplan's median against MAVSDK's is printed; it was a bar (at
  most 1.25 x) until it was retired: on loopback it measures Python's CPU per message, not the
  link (benchmarks/bench_radio.py measures over a radio).
- spin (not run by default, and not a bar): mavplan's upload to the sim with and without
  reading awake during a transfer (mavplan.mavlink.link.SPIN_S), 8 pairs in alternation.
- delay (not run by default, and not a bar): a minimal ground station that answers each of the
  sim's requests D microseconds after decoding it (D = 0 to 80): the round trip and the sim's
  CPU per item against how long the client takes to answer.
- loss: --tries uploads (default 50) of 100 items each to the sim with 20 % loss each way, 5 %
  duplicates and 5 % reordering, every upload verified by mavplan's own download and the
  result checked against what the sim really stores (it runs in this process for that).
  Bars: 100 % verified success, no false success. Then as many downloads, checked the same way.
  PX4-flavoured at speedup 1 (PX4's real timers), ArduPilot-flavoured at speedup 10
  (ArduPilot re-requests after 1 s of simulation time; a run at speedup 1 takes 20 minutes),
  by the mission protocol and, for ArduPilot, by FTP too (--method ftp).
Exit status 1 if a bar fails. Run it on an otherwise idle machine: both ends of every
transfer share its cores.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from mavlink_helpers import free_udp_port, running_sim, vehicle_link  # noqa: E402

from mavplan.frame import GeoPoint  # noqa: E402
from mavplan.mavlink import operations as ops  # noqa: E402
from mavplan.dialect import MAV  # noqa: E402
from mavplan.mavlink.link import connect  # noqa: E402
from mavplan.mavlink.sim import LinkFaults, SimConfig  # noqa: E402
from mavplan.mavlink.transfer import Upload  # noqa: E402
from mavplan.mavlink.verify import compare  # noqa: E402
from mavplan.mission.model import MISSION, Mission, MissionItem  # noqa: E402

PEERS = ROOT / "tests" / "peers"
PAUSE_S = 0.4  # between transfers: back-to-back transfers measure the other end's leftover work


def mission(n: int, autopilot: str = "px4") -> Mission:
    items = [MissionItem(0, MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, MAV.MAV_CMD_NAV_WAYPOINT, x=-35.3630 + i * 1e-6,
                         y=149.1652, z=20.0) for i in range(n)]
    return Mission.assemble(autopilot, GeoPoint(-35.3632, 149.1652, 584.0), items)


def rows(items) -> list:
    return [[it.seq, it.frame, it.command, it.current, it.autocontinue, it.param1, it.param2, it.param3, it.param4,
             it.x_int, it.y_int, it.z, it.mission_type] for it in items]


def cpu_seconds(pid: int) -> float:
    """CPU time of a process and its threads, in nanoseconds' precision (/proc/PID/task/*/schedstat)."""
    total = 0
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            total += int((task / "schedstat").read_text().split()[0])
        except (OSError, ValueError):
            pass
    return total / 1e9


def peer(script: str, *args) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, str(PEERS / script), *map(str, args)], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    hello = json.loads(proc.stdout.readline() or "{}")
    if not hello.get("ready"):
        proc.kill()
        raise SystemExit(f"{script} did not start: {hello}")
    return proc


def ms(values) -> list[float]:
    return [round(1e3 * v, 1) for v in values]


def bench_mavsdk_vehicle(runs: int) -> dict:
    port = free_udp_port()
    proc = peer("mavsdk_vehicle.py", port)
    out = {}
    try:
        link = connect(f"udpout:127.0.0.1:{port}")
        vehicle = link.wait_vehicle(10)
        for n in (100, 1000):
            items = mission(n).mission
            times = []
            for _ in range(runs):
                time.sleep(PAUSE_S)
                r = link.run(Upload(items, MISSION, vehicle.target))
                proc.stdout.readline()
                assert r.ok, r.error
                times.append(r.elapsed_s)
            out[n] = {"median_s": statistics.median(times), "runs_ms": ms(sorted(times))}
        link.close()
    finally:
        proc.kill()
    return out


def bench_sim(runs: int, n: int = 1000) -> dict:
    port = free_udp_port()
    sim = subprocess.Popen([sys.executable, "-m", "mavplan", "sim", "--listen", f"udpin:127.0.0.1:{port}",
                            "--autopilot", "px4"], stderr=subprocess.DEVNULL)
    time.sleep(1.0)
    items = mission(n).mission
    client = peer("mavsdk_gcs.py", f"udpout://127.0.0.1:{port}")
    ours, theirs, cpu_ours, cpu_theirs = [], [], [], []
    try:
        link = connect(f"udpout:127.0.0.1:{port}")
        vehicle = link.wait_vehicle(10)
        for _ in range(runs):
            time.sleep(PAUSE_S)
            c = cpu_seconds(sim.pid)
            client.stdin.write(json.dumps({"op": "upload", "type": "mission", "items": rows(items)}) + "\n")
            client.stdin.flush()
            answer = json.loads(client.stdout.readline())
            cpu_theirs.append(cpu_seconds(sim.pid) - c)
            assert answer["result"] == "SUCCESS", answer
            theirs.append(answer["s"])
            time.sleep(PAUSE_S)
            c = cpu_seconds(sim.pid)
            r = link.run(Upload(items, MISSION, vehicle.target))
            cpu_ours.append(cpu_seconds(sim.pid) - c)
            assert r.ok, r.error
            ours.append(r.elapsed_s)
        link.close()
    finally:
        client.kill()
        sim.terminate()
        sim.wait(timeout=10)
    return {"mavsdk_median_s": statistics.median(theirs), "mavplan_median_s": statistics.median(ours),
            "ratio": statistics.median(ours) / statistics.median(theirs),
            "sim_cpu_median_s": statistics.median(cpu_theirs + cpu_ours),
            "mavsdk_runs_ms": ms(theirs), "mavplan_runs_ms": ms(ours),
            "sim_cpu_ms": ms(cpu_theirs + cpu_ours)}


def bench_spin(pairs: int, n: int = 1000) -> dict:
    """Not a bar: mavplan's 1000-item upload to the sim with and without reading awake during
    the transfer (mavplan.mavlink.link.SPIN_S), in alternation, with the sim's CPU for each."""
    import mavplan.mavlink.link as link_module

    spin = link_module.SPIN_S or 0.002
    port = free_udp_port()
    sim = subprocess.Popen([sys.executable, "-m", "mavplan", "sim", "--listen", f"udpin:127.0.0.1:{port}",
                            "--autopilot", "px4"], stderr=subprocess.DEVNULL)
    time.sleep(1.0)
    items = mission(n).mission
    times: dict[float, list] = {0.0: [], spin: []}
    cpu: dict[float, list] = {0.0: [], spin: []}
    try:
        link = connect(f"udpout:127.0.0.1:{port}")
        vehicle = link.wait_vehicle(10)
        link.run(Upload(items, MISSION, vehicle.target))  # the first upload warms both ends
        for _ in range(pairs):
            for s in (0.0, spin):
                link_module.SPIN_S = s
                time.sleep(PAUSE_S)
                c = cpu_seconds(sim.pid)
                r = link.run(Upload(items, MISSION, vehicle.target))
                cpu[s].append(cpu_seconds(sim.pid) - c)
                assert r.ok, r.error
                times[s].append(r.elapsed_s)
        link.close()
    finally:
        link_module.SPIN_S = spin
        sim.terminate()
        sim.wait(timeout=10)
    return {"spin_s": spin, "asleep_median_s": statistics.median(times[0.0]),
            "awake_median_s": statistics.median(times[spin]), "asleep_sim_cpu_median_s": statistics.median(cpu[0.0]),
            "awake_sim_cpu_median_s": statistics.median(cpu[spin]), "asleep_runs_ms": ms(times[0.0]),
            "awake_runs_ms": ms(times[spin])}


class _Frames:
    """pymavlink's MAVLink.send writes the frame here instead of to a socket."""

    def __init__(self) -> None:
        self.frame = b""

    def write(self, buf) -> None:
        self.frame = bytes(buf)


def bench_delay(runs: int, n: int = 1000, delays_us: tuple[float, ...] = (0, 5, 10, 20, 40, 80)) -> dict:
    """Not a bar: why the sim's two bars depend on the client. A minimal ground station (a plain
    UDP socket, pymavlink's decode, every item packed by pymavlink before MISSION_COUNT, reading
    without sleeping) uploads n items to the sim, answering each request D microseconds after
    decoding it (busy-waiting). Per D: the round trip per item and the sim's CPU per item."""
    import socket

    from mavplan.mavlink.link import decode_datagram

    port = free_udp_port()
    sim = subprocess.Popen([sys.executable, "-m", "mavplan", "sim", "--listen", f"udpin:127.0.0.1:{port}",
                            "--autopilot", "px4"], stderr=subprocess.DEVNULL)
    time.sleep(1.0)
    out = _Frames()
    mav = MAV.MAVLink(out, srcSystem=255, srcComponent=190)

    def frame(msg) -> bytes:
        mav.send(msg)
        return out.frame

    items = [frame(it.to_mavlink(1, 1, MAV)) for it in mission(n).mission]
    count = frame(MAV.MAVLink_mission_count_message(1, 1, n, MISSION))
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setblocking(False)
    dest = ("127.0.0.1", port)

    def drain() -> None:
        while True:
            try:
                sock.recv(65536)
            except BlockingIOError:
                return

    clock = time.perf_counter
    report: dict = {}
    try:
        sock.sendto(frame(MAV.MAVLink_heartbeat_message(MAV.MAV_TYPE_GCS, MAV.MAV_AUTOPILOT_INVALID, 0, 0, 4, 3)),
                    dest)
        for delay in delays_us:
            per_item, cpu_per_item = [], []
            for _ in range(runs):
                time.sleep(PAUSE_S)
                drain()
                c, t = cpu_seconds(sim.pid), clock()
                sock.sendto(count, dest)
                done = False
                while not done and clock() - t < 10.0:
                    try:
                        data = sock.recv(65536)
                    except BlockingIOError:
                        continue
                    for m in decode_datagram(mav, data):
                        kind = m.get_type()
                        if kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
                            until = clock() + delay * 1e-6
                            while clock() < until:
                                pass
                            sock.sendto(items[m.seq], dest)
                        elif kind == "MISSION_ACK":
                            done = m.type == MAV.MAV_MISSION_ACCEPTED
                            if not done:
                                raise SystemExit(f"the sim refused the upload: MISSION_ACK {m.type}")
                if not done:
                    raise SystemExit("the sim did not accept the upload within 10 s")
                per_item.append((clock() - t) / n)
                cpu_per_item.append((cpu_seconds(sim.pid) - c) / n)
            report[f"{delay:g}"] = {"round_trip_us": round(1e6 * statistics.median(per_item), 1),
                                    "sim_cpu_us": round(1e6 * statistics.median(cpu_per_item), 1)}
            print(f"  answer {delay:g} us after decoding: {report[f'{delay:g}']['round_trip_us']} us an item, "
                  f"the sim's CPU {report[f'{delay:g}']['sim_cpu_us']} us an item", file=sys.stderr)
    finally:
        sock.close()
        sim.terminate()
        sim.wait(timeout=10)
    return report


def bench_loss(tries: int, autopilot: str, speedup: float, n: int = 100, method: str = "mission") -> dict:
    m = mission(n, autopilot)
    faults = LinkFaults(drop=0.2, duplicate=0.05, reorder=0.05)
    up_ok = up_false = down_ok = down_false = 0
    up_times, down_times, errors = [], [], []
    for seed in range(tries):
        cfg = SimConfig(autopilot=autopilot, boot_not_ready_s=0, speedup=speedup, seed=seed, link=faults)
        with running_sim(cfg) as (sim, url), vehicle_link(url, wait=20) as link:
            t = time.perf_counter()
            r = ops.upload(link, m, [MISSION], method=method)[0]
            up_times.append(time.perf_counter() - t)
            truth = compare(m.mission, sim.store.items(MISSION), autopilot) is None
            up_ok += r.ok
            up_false += r.ok and not truth
            if not r.ok:
                errors.append(r.error)
            t = time.perf_counter()
            held, downs = ops.download(link, [MISSION], method=method)
            down_times.append(time.perf_counter() - t)
            if downs[0].ok:
                down_ok += 1
                down_false += compare(sim.store.items(MISSION), held.mission, autopilot) is not None
        print(f"  {autopilot} {method} try {seed + 1}/{tries}: upload {'ok' if r.ok else 'FAILED'} "
              f"{up_times[-1]:.2f} s, download {'ok' if downs[0].ok else 'FAILED'} {down_times[-1]:.2f} s",
              file=sys.stderr)
    return {"autopilot": autopilot, "method": method, "speedup": speedup, "tries": tries, "upload_verified": up_ok,
            "upload_false_success": up_false, "upload_median_s": statistics.median(up_times),
            "download_ok": down_ok, "download_false_success": down_false,
            "download_median_s": statistics.median(down_times), "errors": errors[:5]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", default="mavsdk,sim,loss")
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--tries", type=int, default=50)
    ap.add_argument("--json", default=None, metavar="FILE")
    args = ap.parse_args()
    only = set(args.only.split(","))
    report: dict = {}
    bars: list[tuple[str, float, str, bool]] = []
    if "mavsdk" in only:
        r = report["mavsdk_vehicle"] = bench_mavsdk_vehicle(args.runs)
        bars.append(("upload 100 items to MAVSDK's server, median", r[100]["median_s"] * 1e3, "<= 10 ms",
                     r[100]["median_s"] <= 0.010))
        bars.append(("upload 1000 items to MAVSDK's server, median", r[1000]["median_s"] * 1e3, "<= 100 ms",
                     r[1000]["median_s"] <= 0.100))
    if "sim" in only:
        r = report["sim"] = bench_sim(args.runs)
        # Not a bar any more: on loopback it measures Python's CPU per message, not a link
        # (the radio's bars are benchmarks/bench_radio.py's).
        print(f"1000 items to mavplan sim: mavplan / MAVSDK's client {r['ratio']:.3g}", file=sys.stderr)
        bars.append(("mavplan sim CPU to serve 1000 items, median", r["sim_cpu_median_s"] * 1e3, "< 50 ms",
                     r["sim_cpu_median_s"] < 0.050))
    if "spin" in only:
        report["spin"] = bench_spin(max(args.runs, 8))
    if "delay" in only:
        report["delay"] = bench_delay(args.runs)
    if "loss" in only:
        report["loss"] = []
        for autopilot, speedup, method in (("px4", 1.0, "mission"), ("ardupilot", 10.0, "mission"),
                                           ("ardupilot", 10.0, "ftp")):
            r = bench_loss(args.tries, autopilot, speedup, method=method)
            report["loss"].append(r)
            autopilot = f"{autopilot} ({method})"
            bars.append((f"{autopilot} sim, 20 % loss: verified uploads of {r['tries']}", r["upload_verified"],
                         f"= {r['tries']}", r["upload_verified"] == r["tries"]))
            bars.append((f"{autopilot} sim, 20 % loss: downloads of {r['tries']} right", r["download_ok"],
                         f"= {r['tries']}", r["download_ok"] - r["download_false_success"] == r["tries"]))
            bars.append((f"{autopilot} sim, 20 % loss: false successes", r["upload_false_success"] +
                         r["download_false_success"], "= 0", r["upload_false_success"] + r["download_false_success"]
                         == 0))
    print(json.dumps(report, indent=1))
    for name, value, limit, ok in bars:
        print(f"{'PASS' if ok else 'FAIL'}  {name}: {value:.4g} ({limit})")
    if args.json:
        Path(args.json).write_text(json.dumps({"report": report, "bars": bars}, indent=1))
    return 0 if all(ok for *_, ok in bars) else 1


if __name__ == "__main__":
    sys.exit(main())
