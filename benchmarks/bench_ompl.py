"""Bar: in one run on the paper scenario, mavplan's `prm` is at least 50 x faster than `ompl:PRM`
grown to 1500 milestones with mavplan's validity checker, and its smoothed paths are no longer
than OMPL's simplified ones (median over queries and seeds).

Both planners run in one bench (same world, queries and seeds). OMPL's PRM is measured twice:
with mavplan's exact motion validator (`motion: exact`, each motion one segment test) and with
OMPL's own discrete motion checking over mavplan's state validity checker (`motion: discrete`,
which may cut corners: collisions are counted). Speed-up is the ratio of median roadmap build
times (and of median build + query + smoothing times per run).

For context the script also times OMPL's PRM with the kind of checker the bar was set from: an
unprepared shapely Point-in-polygon test per state and OMPL's discrete motion checks. This only
explains the bar's premise; the bar itself is judged with mavplan's checker.

    python benchmarks/bench_ompl.py [--runs 10] [--milestones 1500] [--no-context]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import shapely

from mavplan.bench import ScenarioSource, ompl_comparison, run_bench
from mavplan.bench.ompl import space_information
from mavplan.scenario.files import load_scenario
from mavplan.world.free_space import World

SPEED_BAR = 50.0


def measure(motion: str, runs: int, milestones: int) -> dict:
    overrides = {"ompl:PRM": {"milestones": milestones, "motion": motion}}
    b = run_bench(ScenarioSource(), ["prm", "ompl:PRM"], runs=runs, overrides=overrides, memory=False,
                  progress=False)
    [row] = ompl_comparison(b.records)
    return row


def scalar_checker_build(milestones: int, repeat: int = 3) -> float:
    """Median seconds for OMPL's PRM to grow ``milestones`` states when each state is tested by
    one unprepared shapely ``contains(Point)`` call and motions by OMPL's discrete checks."""
    from ompl import base as ob
    from ompl import geometric as og

    world = World.from_scenario(load_scenario(None))
    free = shapely.from_wkb(shapely.to_wkb(world.free))  # an unprepared copy
    times = []
    for _ in range(repeat):
        _space, _bounds, si = space_information(ob, world)
        si.setStateValidityChecker(lambda s: free.contains(shapely.Point(s[0], s[1])))
        si.setStateValidityCheckingResolution(0.01)
        si.setup()
        planner = og.PRM(si)
        planner.setProblemDefinition(ob.ProblemDefinition(si))
        planner.setup()
        t0 = time.perf_counter()
        planner.growRoadmapPtc(ob.PlannerTerminationCondition(lambda: planner.milestoneCount() >= milestones))
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=10)
    p.add_argument("--milestones", type=int, default=1500)
    p.add_argument("--no-context", action="store_true", help="skip the scalar-checker context measurement")
    args = p.parse_args()
    try:
        import ompl.geometric  # noqa: F401
    except ImportError:
        print("ompl is not installed (pip install -e '.[ompl]'): nothing to measure")
        return 2
    ok = True
    prm_build = None
    for motion in ("exact", "discrete"):
        c = measure(motion, args.runs, args.milestones)
        speed = c["build_s_speedup"]
        shorter = c["reference_not_longer"]
        print(f"ompl:PRM ({motion} motion checks, {args.milestones} milestones), {c['runs']} runs:")
        print(f"  roadmap build median: mavplan prm {c['reference_build_s_median'] * 1e3:.1f} ms, "
              f"ompl:PRM {c['build_s_median'] * 1e3:.1f} ms -> prm {speed:.1f} x faster (bar >= {SPEED_BAR:g})")
        print(f"  build+query+smooth median: prm {c['reference_total_s_median'] * 1e3:.1f} ms, "
              f"ompl:PRM {c['total_s_median'] * 1e3:.1f} ms -> {c['total_s_speedup']:.1f} x")
        print(f"  median length: prm smoothed {c['reference_smoothed_length_median']:.3f} m "
              f"(/opt {c['reference_smoothed_ratio_median']:.5f}), OMPL simplified {c['smoothed_length_median']:.3f} m "
              f"(/opt {c['smoothed_ratio_median']:.5f}) -> prm not longer: {'yes' if shorter else 'no'}")
        print(f"  OMPL paths found {c['found']}/{c['runs']}; simplified paths in collision with the world: "
              f"{c['collisions']} (raw {c['raw_collisions']}), deepest {c['max_intrusion_m'] * 1e3:.2f} mm")
        passed = speed is not None and speed >= SPEED_BAR and shorter
        print(f"  bar: {'PASS' if passed else 'FAIL'}")
        ok &= passed if motion == "exact" else True
        prm_build = prm_build or c["reference_build_s_median"]
    if not args.no_context and prm_build:
        slow = scalar_checker_build(args.milestones)
        print(f"context: ompl:PRM with an unprepared scalar shapely check per state and discrete motion checks "
              f"grows {args.milestones} milestones in {slow * 1e3:.0f} ms -> prm {slow / prm_build:.1f} x faster")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
