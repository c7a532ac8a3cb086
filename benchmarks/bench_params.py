"""Bar: `mavplan plan --param prm.nodes=100000000` exits 2 within a second, and the message
gives the memory estimate.

Runs the command `--runs` times as a user would (wall time from fork to exit, start-up
included; peak RSS from wait4), and reports the time the refusal itself takes in-process.
Then it checks the estimates behind the refusal: for a few PRM and Voronoi settings it builds
the planner in a fresh process, measures the build's peak RSS above the process's RSS before
the build, and prints it beside `memory_estimate` (which should be at or above it, and not
far above). `--quick` skips those builds.

    python benchmarks/bench_params.py
    python benchmarks/bench_params.py --quick --json -
"""

from __future__ import annotations

import argparse
import io
import json
import os
import statistics
import subprocess
import sys
import time
from contextlib import redirect_stderr
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from bench_inputs import run_measured, run_one_command  # noqa: E402  (same directory)

TIME_BAR_S = 1.0
ARGS = ["plan", "--param", "prm.nodes=100000000", "--no-figures"]
PROBE = r"""
import json, resource, sys
from mavplan.scenario.generate import generate_scenario
from mavplan.planning.pipeline import build_rng
from mavplan.planners import get_planner
from mavplan.scenario.files import load_scenario
from mavplan.world.free_space import World
planner, params, gen = sys.argv[1], json.loads(sys.argv[2]), int(sys.argv[3])
s = generate_scenario(gen, 2000.0) if gen else load_scenario()
w = World.from_scenario(s).prepare()
cls = get_planner(planner)
p = cls.from_dict(w, params)
est = cls.memory_estimate(p.params, w).bytes
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
p.build(build_rng(0, planner))
after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
print(json.dumps({"estimate": est, "measured": after - before}))
"""
SETTINGS = [("prm", {"nodes": 100_000}, 0), ("prm", {"nodes": 100_000}, 500),
            ("prm", {"nodes": 50_000, "neighbors": 40}, 500), ("prm", {"nodes": 50_000, "expand": 2}, 500),
            ("voronoi", {"points": 200_000}, 0), ("voronoi", {"points": 200_000}, 500)]


def in_process(out: str) -> tuple[float, str]:
    from mavplan.cli import main

    sink = io.StringIO()
    start = time.perf_counter()
    with redirect_stderr(sink):
        code = main([*ARGS, "--out", out])
    elapsed = time.perf_counter() - start
    assert code == 2, sink.getvalue()
    return elapsed, sink.getvalue().strip()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3, help="runs of the command; the median is reported (default 3)")
    ap.add_argument("--quick", action="store_true", help="skip the builds that check the estimates")
    ap.add_argument("--json", default=None, metavar="FILE", help="also write the figures as JSON ('-': stdout)")
    args = ap.parse_args()

    out = "/tmp/mavplan-bench-params-out"
    runs = [run_measured([*ARGS, "--out", out]) for _ in range(args.runs)]
    wall = statistics.median(r[1] for r in runs)
    codes = sorted({r[0] for r in runs})
    message = runs[0][3]
    inproc = statistics.median(in_process(out)[0] for _ in range(args.runs))
    ok = codes == [2] and wall < TIME_BAR_S and "needs about" in message and "GB of memory" in message
    ok &= not Path(out).exists()
    print(f"mavplan {' '.join(ARGS)}")
    print(f"  exit {','.join(map(str, codes))}, wall {wall:.3f} s (median of {args.runs}), peak RSS "
          f"{max(r[2] for r in runs):.0f} MB, refusal in-process {1e3 * inproc:.1f} ms (load_world included)")
    print(f"  {message}")
    startup = statistics.median(run_measured(["--version"])[1] for _ in range(args.runs))
    one = statistics.median(run_one_command([*ARGS, "--out", out])[1] for _ in range(args.runs))
    print(f"  for context: the same with only mavplan.commands.plan imported takes {one:.3f} s (median)")
    print(f"  for context: `mavplan --version` (start-up and imports only) takes {startup:.3f} s (median)")
    print(f"bar: exit 2 in < {TIME_BAR_S:g} s with the memory estimate in the message: {'PASS' if ok else 'FAIL'}"
          f"   (load average {os.getloadavg()[0]:.2f}, {os.cpu_count()} cores)")

    rows = []
    if not args.quick:
        print("\nestimates against measured build peaks (fresh process each):")
        print(f"  {'planner':<8} {'parameters':<34} {'map':<16} {'estimate':>10} {'measured':>10} {'ratio':>6}")
        for planner, params, gen in SETTINGS:
            proc = subprocess.run([sys.executable, "-c", PROBE, planner, json.dumps(params), str(gen)],
                                  capture_output=True, text=True, timeout=600)
            if proc.returncode != 0:
                print(f"  {planner} {params}: failed: {proc.stderr.strip().splitlines()[-1:]}")
                ok = False
                continue
            r = json.loads(proc.stdout)
            ratio = r["estimate"] / max(r["measured"], 1)
            rows.append({"planner": planner, "params": params, "obstacles": gen, **r, "ratio": ratio})
            where = f"{gen} obstacles, 2 km" if gen else "paper"
            print(f"  {planner:<8} {json.dumps(params):<34} {where:<16} {r['estimate'] / 2**20:>7.0f} MB "
                  f"{r['measured'] / 2**20:>7.0f} MB {ratio:>6.2f}")
        low = [r for r in rows if r["ratio"] < 0.9]
        print(f"estimates at least 90 % of the measured peak: {'yes' if not low else 'no'}; "
              f"ratios {min(r['ratio'] for r in rows):.2f}..{max(r['ratio'] for r in rows):.2f}" if rows else "")
    if args.json:
        doc = {"wall_s_median": wall, "version_s_median": startup, "one_command_s_median": one, "exit_codes": codes, "in_process_s_median": inproc, "message": message,
               "pass": ok, "estimates": rows, "loadavg_1min": os.getloadavg()[0]}
        text = json.dumps(doc, indent=1)
        print(text) if args.json == "-" else Path(args.json).write_text(text + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
