"""Bar: `mavplan check` on /dev/zero, /dev/urandom, a FIFO and a 100 MB file exits 2 within a
second each, with peak memory under 200 MB.

Each case runs `python -m mavplan check FILE` as a user would, `--runs` times; the figures are
the median wall time (from fork to exit, so interpreter start-up and imports are included)
and the peak resident memory of the child (ru_maxrss from wait4). A watchdog kills a child
that has not exited after 20 s, which counts as a failure. For context it also times the
same checks in-process (the time from `main()` to the error, without start-up) and the
start-up of `mavplan check` on the paper scenario.

    python benchmarks/bench_inputs.py
    python benchmarks/bench_inputs.py --runs 5 --json -
"""

from __future__ import annotations

import argparse
import io
import json
import os
import statistics
import sys
import tempfile
import time
from contextlib import redirect_stderr
from pathlib import Path

TIME_BAR_S = 1.0
MEMORY_BAR_MB = 200.0
WATCHDOG_S = 20.0


def run_measured(args: list[str]) -> tuple[int, float, float, str]:
    """Exit code, wall seconds, peak RSS (MB) of exactly this child (os.wait4) and its stderr."""
    start = time.perf_counter()
    with tempfile.TemporaryFile() as err:
        pid = os.fork()
        if pid == 0:  # child: exec mavplan with stderr into the file
            os.dup2(err.fileno(), 2)
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, 1)
            os.execv(sys.executable, [sys.executable, "-m", "mavplan", *args])
        deadline = start + WATCHDOG_S
        while True:
            done, status, usage = os.wait4(pid, os.WNOHANG)
            if done:
                break
            if time.perf_counter() > deadline:
                os.kill(pid, 9)
                _, status, usage = os.wait4(pid, 0)
                return -9, WATCHDOG_S, usage.ru_maxrss / 1024, "killed by the watchdog"
            time.sleep(0.002)
        wall = time.perf_counter() - start
        err.seek(0)
        text = err.read().decode(errors="replace").strip()
    code = os.waitstatus_to_exitcode(status)
    return code, wall, usage.ru_maxrss / 1024, text


# What a CLI that imports only the chosen command's module would start: the same main() error
# handling, one sub-command registered. For context only; the bar is the real command above.
ONE_COMMAND = r"""
import argparse, sys
from importlib import import_module
from mavplan import cli
name = sys.argv[1]
parser = cli.Parser(prog="mavplan")
sub = parser.add_subparsers(dest="command", parser_class=cli.Parser)
import_module(f"mavplan.commands.{name}").register(sub)
cli.build_parser = lambda: parser
sys.exit(cli.main(sys.argv[1:]))
"""


def run_one_command(args: list[str]) -> tuple[int, float]:
    import subprocess

    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", ONE_COMMAND, *args], capture_output=True, timeout=WATCHDOG_S)
    return proc.returncode, time.perf_counter() - start


def in_process(path: str) -> float:
    """Seconds from main() to the error, start-up excluded."""
    from mavplan.cli import main

    sink = io.StringIO()
    start = time.perf_counter()
    with redirect_stderr(sink):
        code = main(["check", path])
    elapsed = time.perf_counter() - start
    assert code == 2, sink.getvalue()
    return elapsed


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3, help="runs per case; the median is reported (default 3)")
    ap.add_argument("--json", default=None, metavar="FILE", help="also write the figures as JSON ('-': stdout)")
    args = ap.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        fifo = Path(tmp) / "scenario.yaml"
        os.mkfifo(fifo)
        big = Path(tmp) / "big.yaml"
        with open(big, "wb") as f:
            f.write(b"name: x\n" * (100 * 1024 * 1024 // 8))  # 100 MB of real bytes, not sparse
        cases = {"/dev/zero": "/dev/zero", "/dev/urandom": "/dev/urandom", "FIFO": str(fifo),
                 "100 MB file": str(big)}
        rows = []
        ok_all = True
        for label, path in cases.items():
            runs = [run_measured(["check", path]) for _ in range(args.runs)]
            codes = {r[0] for r in runs}
            wall = statistics.median(r[1] for r in runs)
            rss = max(r[2] for r in runs)
            inproc = statistics.median(in_process(path) for _ in range(args.runs))
            lazy = [run_one_command(["check", path]) for _ in range(args.runs)]
            ok = codes == {2} and wall < TIME_BAR_S and rss < MEMORY_BAR_MB
            ok_all &= ok
            rows.append({"case": label, "exit_codes": sorted(codes), "wall_s_median": wall, "peak_rss_mb": rss,
                         "in_process_s_median": inproc, "one_command_s_median": statistics.median(t for _, t in lazy),
                         "one_command_exit_codes": sorted({c for c, _ in lazy}), "message": runs[0][3], "pass": ok})
        startup = statistics.median(run_measured(["check"])[1] for _ in range(args.runs))
        version = statistics.median(run_measured(["--version"])[1] for _ in range(args.runs))

    print(f"{'case':<14} {'exit':>5} {'wall (median)':>14} {'peak RSS':>10} {'in-process':>11} {'one command':>12}  bar")
    for r in rows:
        print(f"{r['case']:<14} {','.join(map(str, r['exit_codes'])):>5} {r['wall_s_median']:>12.3f} s "
              f"{r['peak_rss_mb']:>7.1f} MB {1e3 * r['in_process_s_median']:>8.2f} ms {r['one_command_s_median']:>10.3f} s"
              f"  {'PASS' if r['pass'] else 'FAIL'}")
        print(f"{'':<14} {r['message']}")
    print("in-process: from main() to the error; one command: the same with only mavplan.commands.check imported "
          "(what a CLI that imports the chosen command alone would start), for context")
    print(f"for context: `mavplan check` of the paper scenario takes {startup:.3f} s (median), "
          f"and `mavplan --version` (start-up and imports only) {version:.3f} s")
    print(f"bar: exit 2 in < {TIME_BAR_S:g} s with peak RSS < {MEMORY_BAR_MB:g} MB for every case: "
          f"{'PASS' if ok_all else 'FAIL'}   (load average {os.getloadavg()[0]:.2f}, {os.cpu_count()} cores)")
    if args.json:
        doc = {"cases": rows, "check_paper_s_median": startup, "version_s_median": version, "loadavg_1min": os.getloadavg()[0]}
        text = json.dumps(doc, indent=1)
        if args.json == "-":
            print(text)
        else:
            Path(args.json).write_text(text + "\n")
    return 0 if ok_all else 1


if __name__ == "__main__":
    sys.exit(main())
