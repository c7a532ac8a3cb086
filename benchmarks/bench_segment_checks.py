"""Which exact segment check to use for a batch: shapely's covers, or the sight-line grid.

    python benchmarks/bench_segment_checks.py            # about a minute
    python benchmarks/bench_segment_checks.py --json checks.json

Not a bar: it measures what ``mavplan.world.free_space.SIGHT_LINES_MIN_WORK`` is set from. Every batch
of segments that prm and voronoi check while they build and answer their queries (and smooth
the paths) on built-in and generated maps is recorded, then timed both ways (best of 3). For
each threshold on segments x boundary vertices it prints the total time the checks would take
with that rule, beside the best either way could do batch by batch. Both checks give the same
answers (tests/test_world.py); only their speed differs: a grid query costs about 0.3 ms
however few segments it has, shapely's cost grows with the segments and the map's size.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

MISSIONS = Path(__file__).resolve().parent.parent / "missions"

MAPS = [("paper.yaml",), ("city.yaml",), ("maze.yaml",), (40, 300.0, None), (150, 1000.0, None),
        (300, 2000.0, "rectangles"), (500, 2000.0, None)]
THRESHOLDS = [50_000, 150_000, 300_000, 500_000, 1_000_000]


def load(spec):
    from mavplan.scenario.generate import generate_scenario
    from mavplan.scenario.files import load_scenario
    from mavplan.world.free_space import World

    if len(spec) == 1:
        scenario = load_scenario(MISSIONS / spec[0])
        label = spec[0]
    else:
        count, size, shapes = spec
        scenario = generate_scenario(count, size, 5, 0, **({"shapes": shapes} if shapes else {}))
        label = f"{count} obstacles, {size:g} m" + (f" {shapes}" if shapes else "")
    return label, scenario, World.from_scenario(scenario).prepare()


def recorded_batches(scenario, world) -> list[tuple[np.ndarray, np.ndarray]]:
    """The (a, b) of every exact check that prm and voronoi make on this map."""
    from mavplan.planning.pipeline import run_planner
    from mavplan.world.free_space import World

    batches = []
    original = World._segments_free_checked

    def record(self, a, b):
        batches.append((a.copy(), b.copy()))
        return original(self, a, b)

    World._segments_free_checked = record
    try:
        for planner in ("prm", "voronoi"):
            run_planner(scenario, world, planner)
    finally:
        World._segments_free_checked = original
    return batches


def best_of(check, a, b, repeats: int = 3) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        check(a, b)
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", help="also write the figures to this file")
    args = parser.parse_args()
    from mavplan.world.free_space import SIGHT_LINES_MIN_WORK

    rows = []
    header = "".join(f"{t // 1000:>8}k" for t in THRESHOLDS)
    print(f"{'map':32} {'batches':>7} {'vertices':>8}{header}    best  (total ms of the exact checks)")
    for spec in MAPS:
        label, scenario, world = load(spec)
        batches = recorded_batches(scenario, world)
        timed = [(len(a), best_of(world.sight_lines.segments_free, a, b), best_of(world._segments_free_exact, a, b))
                 for a, b in batches]
        n = np.array([t[0] for t in timed], float)
        grid, exact = np.array([t[1] for t in timed]), np.array([t[2] for t in timed])
        vertices = world.boundary_vertices
        totals = {t: float(np.where(n * vertices >= t, grid, exact).sum()) for t in THRESHOLDS}
        best = float(np.minimum(grid, exact).sum())
        rows.append({"map": label, "batches": len(timed), "boundary_vertices": vertices,
                     "total_ms": {str(t): 1e3 * v for t, v in totals.items()}, "best_ms": 1e3 * best})
        print(f"{label:32} {len(timed):7d} {vertices:8d}" + "".join(f"{1e3 * totals[t]:9.1f}" for t in THRESHOLDS)
              + f"{1e3 * best:8.1f}")
    print(f"(mavplan uses {SIGHT_LINES_MIN_WORK:,}: the grid from that many segments x boundary vertices)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"threshold": SIGHT_LINES_MIN_WORK, "maps": rows}, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
