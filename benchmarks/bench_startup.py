"""How soon `mavplan upload FILE.plan` speaks: launch to first packet, and to MISSION_COUNT.

  python benchmarks/bench_startup.py              # about 20 s
  python benchmarks/bench_startup.py --runs 20 --json startup.json

A UDP socket in this process plays the vehicle: it notes when the first datagram arrives (the
ground station's HEARTBEAT, sent as soon as the link is open), answers with a PX4 HEARTBEAT
(so that no AUTOPILOT_VERSION is asked for), and notes when MISSION_COUNT arrives; the process
is then stopped. Times run from just before the process is launched, so Python's own start-up
is in them; `python -c pass` and MAVSDK's client (its first packet) are measured in the same
rounds, in turn. Bar: median time to the first packet at most 0.2 s. Also printed: the
modules `-X importtime` finds slowest for the same command.
"""

from __future__ import annotations

import argparse
import json
import select
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PEERS = ROOT / "tests" / "peers"
BAR_S = 0.2


def plan_file(folder: Path) -> Path:
    sys.path.insert(0, str(ROOT / "tests"))
    from mavlink_helpers import paper_mission

    from mavplan.formats.render import render

    path = folder / "paper.plan"
    path.write_text(render("plan", paper_mission("px4")))
    return path


def px4_heartbeat() -> bytes:
    from mavplan.dialect import MAV

    mav = MAV.MAVLink(None, 1, 1)
    return MAV.MAVLink_heartbeat_message(MAV.MAV_TYPE_QUADROTOR, MAV.MAV_AUTOPILOT_PX4, 0, 0, 3, 3).pack(mav)


def msg_id(frame: bytes) -> int:
    if frame[:1] == b"\xfd" and len(frame) >= 10:
        return frame[7] | frame[8] << 8 | frame[9] << 16
    return frame[5] if frame[:1] == b"\xfe" and len(frame) >= 6 else -1


def one_run(argv: list[str], until_count: bool, timeout: float = 10.0) -> tuple[float, float | None]:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    port = sock.getsockname()[1]
    argv = [a.replace("PORT", str(port)) for a in argv]
    hb = px4_heartbeat()
    first = count = None
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        end = t0 + timeout
        while time.perf_counter() < end:
            ready, _, _ = select.select([sock], [], [], 0.05)
            if not ready:
                continue
            data, peer = sock.recvfrom(65536)
            now = time.perf_counter()
            if first is None:
                first = now - t0
                sock.sendto(hb, peer)
                if not until_count:
                    break
            if msg_id(data) == 44:  # MISSION_COUNT
                count = now - t0
                break
            if msg_id(data) == 0:
                sock.sendto(hb, peer)
    finally:
        proc.kill()
        proc.wait()
        sock.close()
    if first is None:
        raise SystemExit(f"no packet from {' '.join(argv)} within {timeout} s")
    return first, count


def importtime(argv: list[str], top: int = 8) -> list[tuple[str, float]]:
    """The slowest top-level imports of the command (cumulative seconds)."""
    argv = [a.replace("PORT", "9") for a in argv] + ["--wait", "0.3"]
    r = subprocess.run([sys.executable, "-X", "importtime", *argv[1:]], capture_output=True, text=True, timeout=30)
    rows = []
    for line in r.stderr.splitlines():
        parts = line[len("import time:"):].split("|") if line.startswith("import time:") else []
        if len(parts) == 3 and parts[1].strip().isdigit() and not parts[2].startswith("  "):
            rows.append((parts[2].strip(), int(parts[1]) / 1e6))
    return sorted(rows, key=lambda r: -r[1])[:top]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    folder = Path(tempfile.mkdtemp(prefix="bench-startup-"))
    plan = plan_file(folder)
    commands = {
        "python -c pass": [sys.executable, "-c", "import socket; s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM);"
                           " s.sendto(b'x', ('127.0.0.1', PORT))"],
        "mavplan upload FILE.plan": [sys.executable, "-m", "mavplan", "upload", str(plan), "--connect",
                                     "udpout:127.0.0.1:PORT", "--no-verify"],
        "MAVSDK mission_raw client": [sys.executable, str(PEERS / "mavsdk_gcs.py"), "udpout://127.0.0.1:PORT"],
    }
    first: dict[str, list[float]] = {k: [] for k in commands}
    to_count: list[float] = []
    for i in range(args.runs + 1):  # the first round warms the file caches
        for key, argv in commands.items():
            f, c = one_run(argv, until_count=key.startswith("mavplan"))
            if i:
                first[key].append(f)
                if c is not None:
                    to_count.append(c)
    report = {k: {"median_s": statistics.median(v), "min_s": min(v), "max_s": max(v),
                  "runs_s": [round(x, 3) for x in sorted(v)]} for k, v in first.items()}
    report["mavplan MISSION_COUNT"] = {"median_s": statistics.median(to_count), "min_s": min(to_count),
                                       "max_s": max(to_count), "runs_s": [round(x, 3) for x in sorted(to_count)]}
    report["importtime_s"] = importtime(commands["mavplan upload FILE.plan"])
    ok = report["mavplan upload FILE.plan"]["median_s"] <= BAR_S
    report["bar"] = {"first_packet_median_s <=": BAR_S, "pass": ok}
    text = json.dumps(report, indent=1)
    if args.json:
        Path(args.json).write_text(text)
    print(text)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
