"""Bar: broken mission files get exit 2 and one line within 2 s, with nothing listening on the port.

Each broken file is made from the paper scenario's .plan or .waypoints (written by `mavplan
export`; line 5 of the .waypoints is a NAV_WAYPOINT), then `python -m mavplan upload FILE --connect udpout:127.0.0.1:PORT` runs as a user
would, to a UDP port nothing listens on (so a file that got past the checks would wait for a
heartbeat and end with exit 4). The time is the wall time of the child, start-up included.

    python benchmarks/bench_file_checks.py
    python benchmarks/bench_file_checks.py --json -
"""

from __future__ import annotations

import argparse
import json
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Callable

ROOT = Path(__file__).resolve().parent.parent
TIME_BAR_S = 2.0


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def plan_case(change: Callable[[dict], None]) -> Callable[[str], str]:
    def make(text: str) -> str:
        doc = json.loads(text)
        change(doc)
        return json.dumps(doc, separators=(",", ":"))
    return make


def waypoints_case(line: int, column: int, value: str) -> Callable[[str], str]:
    def make(text: str) -> str:
        lines = text.splitlines()
        cells = lines[line - 1].split("\t")
        cells[column] = value
        lines[line - 1] = "\t".join(cells)
        return "\n".join(lines) + "\n"
    return make


def _item(doc: dict, i: int = 2) -> dict:
    return doc["mission"]["items"][i]


def _lean(item: dict) -> dict:
    """The item with only the keys QGC requires: 77 000 of them stay under the 16 MiB a .plan may have."""
    return {k: item[k] for k in ("type", "command", "frame", "autoContinue", "params")}


CASES = [
    ("plan", ".plan command 99999", plan_case(lambda d: _item(d).update(command=99999))),
    ("plan", ".plan 77 000 items", plan_case(lambda d: d["mission"].update(items=[_lean(_item(d))] * 77_000))),
    ("plan", ".plan latitude 123", plan_case(lambda d: _item(d)["params"].__setitem__(4, 123))),
    ("plan", ".plan longitude -400", plan_case(lambda d: _item(d)["params"].__setitem__(5, -400))),
    ("plan", ".plan frame 77", plan_case(lambda d: _item(d).update(frame=77))),
    ("plan", ".plan truncated", lambda text: text[: len(text) // 2]),
    ("waypoints", ".waypoints command 70000", waypoints_case(5, 3, "70000")),
    ("waypoints", ".waypoints latitude 95", waypoints_case(5, 8, "95")),
    ("waypoints", ".waypoints frame 99", waypoints_case(5, 2, "99")),
    ("waypoints", ".waypoints misplaced index", waypoints_case(5, 0, "7")),
    ("waypoints", ".waypoints NaN altitude", waypoints_case(5, 10, "nan")),
]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", metavar="FILE", help="write the measurements as JSON ('-': stdout)")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        base = {}
        for kind in ("plan", "waypoints"):
            path = Path(tmp) / f"paper.{kind}"
            subprocess.run([sys.executable, "-m", "mavplan", "export", str(ROOT / "missions" / "paper.yaml"), "-o",
                            str(path), "-q"], check=True, capture_output=True)
            base[kind] = path.read_text()
        for kind, name, make in CASES:
            path = Path(tmp) / f"broken.{kind}"
            path.write_text(make(base[kind]))
            start = time.perf_counter()
            r = subprocess.run([sys.executable, "-m", "mavplan", "upload", str(path), "--connect",
                                f"udpout:127.0.0.1:{free_udp_port()}"], capture_output=True, text=True, timeout=60)
            wall = time.perf_counter() - start
            lines = r.stderr.splitlines()
            ok = r.returncode == 2 and len(lines) == 1 and wall <= TIME_BAR_S
            rows.append({"case": name, "exit": r.returncode, "stderr": r.stderr.replace(str(path), "FILE").strip(),
                         "lines": len(lines), "seconds": round(wall, 3), "pass": ok})
    for row in rows:
        print(f"{'PASS' if row['pass'] else 'FAIL'}  {row['case']:<28} exit {row['exit']}  {row['seconds']:.2f} s  "
              f"{row['stderr']}")
    if args.json:
        text = json.dumps(rows, indent=1)
        sys.stdout.write(text + "\n") if args.json == "-" else Path(args.json).write_text(text)
    return 0 if all(row["pass"] for row in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
