"""Bar: a 300-building map on PX4 (limit 64) and on ArduPilot (limit 255) exits 0 with a fence
within the limit; every fence polygon contains its raw obstacle, every obstacle within 50 m of
the path is fenced, and no fence edge comes within 2 m of the path or of the return leg,
checked independently from the .plan file.

Each map is `mavplan.scenario.generate` with 300 rotated rectangles (building footprints) on 2 km x 2 km,
one query, seeds `--seeds`; it is planned with `python -m mavplan plan --planner prm` as a user
would, and the .plan it writes is checked by tests/independent_fence.py (its own JSON reading,
its own projection, plain shapely). The table gives, per map and autopilot, the exit code, the
fence items against the limit, the obstacles fenced (all, and within 50 m of the route), the
smallest distance from the route to a fence edge, and the wall time of the command.

    python benchmarks/bench_fence.py
    python benchmarks/bench_fence.py --seeds 0,1,2,3,4 --json -
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from independent_fence import fence_clearance, fence_problems, fenced_obstacles_within, read_plan_fence  # noqa: E402

from mavplan.scenario.generate import generate_document  # noqa: E402
from mavplan.scenario.files import load_scenario  # noqa: E402

LIMITS = {"px4": 64, "ardupilot": 255}
BUILDINGS = 300
SIZE_M = 2000.0
MARGIN_M = 2.0
NEAR_M = 50.0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0,1,2", help="map seeds, comma separated (default 0,1,2)")
    ap.add_argument("--json", default=None, metavar="FILE", help="also write the results as JSON ('-': stdout)")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory(prefix="mavplan-bench-fence-") as tmp:
        for seed in [int(s) for s in args.seeds.split(",")]:
            for autopilot, limit in LIMITS.items():
                doc = generate_document(BUILDINGS, SIZE_M, n_queries=1, seed=seed, shapes="rectangles")
                doc["vehicle"]["autopilot"] = autopilot
                scen = Path(tmp) / f"city-{seed}-{autopilot}.yaml"
                scen.write_text(yaml.safe_dump(doc))
                out = Path(tmp) / f"out-{seed}-{autopilot}"
                start = time.perf_counter()
                proc = subprocess.run([sys.executable, "-m", "mavplan", "plan", str(scen), "--planner", "prm",
                                       "--out", str(out), "--no-figures", "--formats", "plan"],
                                      capture_output=True, text=True, timeout=600)
                wall = time.perf_counter() - start
                row = {"seed": seed, "autopilot": autopilot, "limit": limit, "exit": proc.returncode, "wall_s": wall}
                plan = out / "prm_q0.plan"
                if proc.returncode == 0 and plan.is_file():
                    scenario = load_scenario(scen)
                    f = read_plan_fence(plan, scenario)
                    near_fenced, near = fenced_obstacles_within(plan, scenario, NEAR_M)
                    all_fenced, total = fenced_obstacles_within(plan, scenario, 1e9)
                    problems = fence_problems(plan, scenario, limit, margin=MARGIN_M, near=NEAR_M)
                    row.update(items=f.items, fenced=all_fenced, obstacles=total, near=near, near_fenced=near_fenced,
                               clearance_m=fence_clearance(plan, scenario), problems=problems,
                               summary=next((line.strip() for line in proc.stderr.splitlines() if "fence:" in line),
                                            ""))
                    row["pass"] = not problems and f.items <= limit and near_fenced == near
                else:
                    row.update(problems=[proc.stderr.strip().splitlines()[-1:]], **{"pass": False})
                rows.append(row)
    print(f"{'seed':>4} {'autopilot':<10} {'exit':>4} {'items':>10} {'fenced':>8} {'within 50 m':>12} "
          f"{'min gap':>8} {'wall':>7}  bar")
    for r in rows:
        if "items" in r:
            print(f"{r['seed']:>4} {r['autopilot']:<10} {r['exit']:>4} {r['items']:>4} / {r['limit']:<3} "
                  f"{r['fenced']:>4}/{r['obstacles']:<3} {r['near_fenced']:>6}/{r['near']:<5} {r['clearance_m']:>6.2f} m "
                  f"{r['wall_s']:>5.1f} s  {'PASS' if r['pass'] else 'FAIL'}")
        else:
            print(f"{r['seed']:>4} {r['autopilot']:<10} {r['exit']:>4}  FAIL {r['problems']}")
        for p in r.get("problems", [])[:5]:
            print(f"       problem: {p}")
    ok = all(r["pass"] for r in rows)
    print(f"bar: {BUILDINGS} buildings, PX4 and ArduPilot, exit 0, fence within the limit, obstacles within "
          f"{NEAR_M:g} m fenced, no edge within {MARGIN_M:g} m of the route (independent check of the .plan): "
          f"{'PASS' if ok else 'FAIL'}   (load average {os.getloadavg()[0]:.2f})")
    if args.json:
        text = json.dumps(rows, indent=1, default=str)
        print(text) if args.json == "-" else Path(args.json).write_text(text + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
