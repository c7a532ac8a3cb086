"""Bar: with the disk full part-way through `plan`, the previous output set is intact, byte for byte.

The full disk is simulated with RLIMIT_FSIZE in the child process (a small tmpfs needs root):
a write that would make any file larger than the limit fails with EFBIG, as a full disk fails
one with ENOSPC (CPython ignores SIGXFSZ, so the write returns the error instead of killing
the process). The script first runs `plan --planner all` once into a scratch directory to
learn the sizes of the files the new run writes; then, for every limit just below each of
those sizes (so that the write of each file in turn is the first to fail) and a few more,
it restores the previous output set (an earlier `plan` with another seed and query), runs
the new `plan` under the limit and compares the directory with the previous set, byte for
byte. Each run must exit 2 with a one-line message, leave no staging directory and change
nothing; a limit above every size must let the run succeed and replace the set.

    python benchmarks/bench_outputs.py
    python benchmarks/bench_outputs.py --json -
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

PREVIOUS = ["plan", "--planner", "all", "--query", "0", "--seed", "0"]
NEW = ["plan", "--planner", "all", "--seed", "7"]
STAGING_PREFIX = ".mavplan-staging-"


def snapshot(directory: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(directory.iterdir()) if p.is_file()}


def run_plan(args: list[str], out: Path, fsize: int | None = None) -> subprocess.CompletedProcess:
    def limit() -> None:
        if fsize is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))

    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1", "MPLCONFIGDIR": str(out.parent / "mplconfig")}
    return subprocess.run([sys.executable, "-m", "mavplan", *args, "--out", str(out)], capture_output=True,
                          text=True, preexec_fn=limit, env=env, timeout=600)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", default=None, metavar="FILE", help="also write the results as JSON ('-': stdout)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="mavplan-bench-outputs-") as tmp:
        tmp_path = Path(tmp)
        (tmp_path / "mplconfig").mkdir()
        previous_dir = tmp_path / "previous"
        assert run_plan(PREVIOUS, previous_dir).returncode == 0
        previous = snapshot(previous_dir)
        scratch = tmp_path / "scratch"
        proc = run_plan(NEW, scratch)
        assert proc.returncode == 0, proc.stderr
        sizes = sorted({len(b) for b in snapshot(scratch).values()})
        limits = sorted({0, 1, 100, *[s - 1 for s in sizes if s > 0], sizes[-1] * 2})
        rows = []
        ok_all = True
        for fsize in limits:
            out = tmp_path / "out"
            shutil.rmtree(out, ignore_errors=True)
            shutil.copytree(previous_dir, out)
            proc = run_plan(NEW, out, fsize)
            after = snapshot(out)
            leftovers = [p.name for p in out.iterdir() if p.name.startswith(STAGING_PREFIX)]
            err_lines = proc.stderr.strip().splitlines()
            if fsize >= sizes[-1]:
                # result.json (timings) and the figures may differ from the scratch run; the mission
                # files are deterministic
                new = snapshot(scratch)
                missions = [n for n in new if not n.endswith((".json", ".png"))]
                ok = proc.returncode == 0 and set(after) == set(new) and not leftovers \
                    and all(after[n] == new[n] for n in missions)
                outcome = "run succeeded, set replaced" if ok else "FAILED to replace the set"
            else:
                one_line = len(err_lines) >= 1 and err_lines[-1].startswith("mavplan: error: ") \
                    and not any("Traceback" in line for line in err_lines)
                ok = proc.returncode == 2 and one_line and after == previous and not leftovers
                outcome = "previous set intact" if after == previous else "PREVIOUS SET CHANGED"
            ok_all &= ok
            failing = [n for n, b in snapshot(scratch).items() if len(b) > fsize]
            rows.append({"fsize_limit": fsize, "exit": proc.returncode, "files_too_big": len(failing),
                         "outcome": outcome, "staging_left": leftovers, "message": err_lines[-1] if err_lines else "",
                         "pass": ok})
        print(f"previous set: {len(previous)} files ({sum(map(len, previous.values())):,} bytes); the new run writes "
              f"{len(sizes)} distinct sizes, {min(sizes):,}..{max(sizes):,} bytes")
        print(f"{'RLIMIT_FSIZE':>13} {'exit':>4} {'files over':>10}  outcome")
        for r in rows:
            print(f"{r['fsize_limit']:>13,} {r['exit']:>4} {r['files_too_big']:>10}  {r['outcome']}"
                  f"{'' if r['pass'] else '  <- FAIL'}")
        print(f"example message: {next((r['message'] for r in rows if r['exit'] == 2), '')}")
        print(f"bar: with the disk full part-way, the previous set stays byte for byte: {'PASS' if ok_all else 'FAIL'} "
              f"({sum(r['pass'] for r in rows)}/{len(rows)} runs)")
    if args.json:
        text = json.dumps({"runs": rows, "pass": ok_all}, indent=1)
        print(text) if args.json == "-" else Path(args.json).write_text(text + "\n")
    return 0 if ok_all else 1


if __name__ == "__main__":
    sys.exit(main())
