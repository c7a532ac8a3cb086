"""How long the everyday test subset takes: `pytest -m "not sitl"`, run as the README gives it.

    python benchmarks/bench_fast_tests.py               # three cold runs, about 8 min
    python benchmarks/bench_fast_tests.py --runs 5 --warm --json fast.json

Bar: every run under 180 s of wall time on 2 cores (issue: "runs everything except real-autopilot
flights in under 3 minutes on 2 cores"). A cold run (the default) first removes what earlier runs
left in the checkout (bytecode under mavplan/ and tests/, .pytest_cache, .hypothesis), as in a
fresh clone; --warm keeps them, as in everyday work. Each run is reported with its CPU time (the
test processes and every process they started) and a CPU calibration taken just before it (a
fixed pure-Python loop): on a shared machine the same run varies by 10-20 %, and the
calibration says whether the machine was slow at the time. Exit status 1 if a run misses the bar
or fails.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
COMMAND = [sys.executable, "-m", "pytest", "-m", "not sitl", "-q"]
BAR_S = 180.0


def calibrate() -> float:
    """CPU seconds of a fixed pure-Python loop (about 0.7 s on an idle machine of this kind)."""
    t0 = time.process_time()
    sum(i * i for i in range(10_000_000))
    return time.process_time() - t0


def clear_caches() -> None:
    for top in ("mavplan", "tests"):
        for cache in (REPO / top).rglob("__pycache__"):
            shutil.rmtree(cache, ignore_errors=True)
    for name in (".pytest_cache", ".hypothesis"):
        shutil.rmtree(REPO / name, ignore_errors=True)


def one_run(cold: bool) -> dict:
    if cold:
        clear_caches()
    calibration = calibrate()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(COMMAND, cwd=REPO, capture_output=True, text=True,
                          env={k: v for k, v in os.environ.items() if k != "MAVPLAN_DEBUG"})
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    summary = proc.stdout.strip().splitlines()[-1] if proc.stdout.strip() else proc.stderr.strip()[-200:]
    return {"wall_s": round(wall, 1), "cpu_s": round(cpu, 1), "calibration_s": round(calibration, 3),
            "exit": proc.returncode, "summary": summary, "cold": cold}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--warm", action="store_true", help="keep bytecode and caches between runs")
    ap.add_argument("--json", default=None, metavar="FILE")
    args = ap.parse_args()
    runs = []
    for k in range(args.runs):
        r = one_run(cold=not args.warm)
        runs.append(r)
        print(f"run {k + 1}: {r['wall_s']:6.1f} s wall, {r['cpu_s']:6.1f} s CPU, calibration {r['calibration_s']:.3f} s, "
              f"exit {r['exit']}: {r['summary']}", flush=True)
    walls = [r["wall_s"] for r in runs]
    ok = all(r["exit"] == 0 for r in runs) and max(walls) < BAR_S
    print(f"wall: median {statistics.median(walls):.1f} s, {min(walls):.1f}-{max(walls):.1f} s over {len(walls)} "
          f"{'warm' if args.warm else 'cold'} runs on {os.cpu_count()} cores (bar: each under {BAR_S:.0f} s): "
          f"{'met' if ok else 'MISSED'}")
    if args.json:
        Path(args.json).write_text(json.dumps({"bar_s": BAR_S, "cores": os.cpu_count(), "runs": runs}, indent=1) + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
