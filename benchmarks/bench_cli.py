"""How fast the command line starts and draws.

    python benchmarks/bench_cli.py             # about 30 s
    python benchmarks/bench_cli.py --runs 9 --json cli.json

Bars (each a median of --runs fresh processes, taken alternately with `python -c pass` in the
same run, so that both see the same load):
* `mavplan --version` and `mavplan --help`: at most 0.25 s more than `python -c pass`;
* `mavplan check` on the paper scenario: at most 0.6 s in all;
* the scenario figure of the generated 500-obstacle, 2 km map: at most 0.3 s (in this process,
  after one warm-up; the planner figure with its roadmap is printed beside it);
* `mavplan plan` on the generated 150-obstacle, 1 km map (seed 0, prm, figures on,
  `--fence none`: its 549 fence items exceed ArduPilot's 255): at most 1 s in all. The same
  run with `--no-figures`, taken in turn with it, is printed beside it (not a bar).
Exit status 1 if a bar fails.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

MAVPLAN = [sys.executable, "-m", "mavplan"]
BARS = {"startup_over_python_s": 0.25, "check_s": 0.6, "figure_s": 0.3, "plan_s": 1.0}


def timed(cmd: list[str], cwd: str | None = None) -> float:
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd)
    elapsed = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({proc.returncode}): {proc.stderr.strip()}")
    return elapsed


def alternate(commands: dict[str, list[str]], runs: int, cwd: str | None = None,
              samples: dict[str, list[float]] | None = None) -> dict[str, float]:
    """Median wall time of each command, run in turn ``runs`` times (after one warm-up round);
    every time measured goes into ``samples`` when given."""
    times: dict[str, list[float]] = {k: [] for k in commands}
    for i in range(runs + 1):
        for key, cmd in commands.items():
            t = timed(cmd, cwd)
            if i:
                times[key].append(t)
    if samples is not None:
        samples.update(times)
    return {k: statistics.median(v) for k, v in times.items()}


def figure_times(runs: int) -> dict[str, float]:
    from mavplan.scenario.generate import generate_scenario
    from mavplan.planning.pipeline import run_planner
    from mavplan.figures.map import scenario_figure
    from mavplan.figures.process import planner_figure
    from mavplan.world.free_space import World

    scenario = generate_scenario(500, 2000.0, 5, 0)
    world = World.from_scenario(scenario)
    run = run_planner(scenario, world, "prm")
    out = {"scenario": [], "planner": []}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(runs + 1):
            t0 = time.perf_counter()
            scenario_figure(scenario, world, Path(tmp) / "map.png")
            t1 = time.perf_counter()
            planner_figure(scenario, world, run, Path(tmp) / "prm.png")
            t2 = time.perf_counter()
            if i:
                out["scenario"].append(t1 - t0)
                out["planner"].append(t2 - t1)
    return {k: statistics.median(v) for k, v in out.items()}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=5, help="runs per measurement (default 5)")
    ap.add_argument("--json", default=None, metavar="FILE", help="write the measurements as JSON ('-' for stdout)")
    args = ap.parse_args()

    import yaml

    from mavplan.scenario.generate import generate_document

    startup = alternate({"python": [sys.executable, "-c", "pass"], "version": [*MAVPLAN, "--version"],
                         "help": [*MAVPLAN, "--help"], "check": [*MAVPLAN, "check"]}, args.runs)
    with tempfile.TemporaryDirectory() as tmp:
        scenario = Path(tmp) / "random150.yaml"
        scenario.write_text(yaml.safe_dump(generate_document(150, 1000.0, 5, 0)))
        command = [*MAVPLAN, "plan", str(scenario), "--out", str(Path(tmp) / "out"), "--fence", "none"]
        # without figures too, in turn with it (not a bar): what the figures add to the run
        plan_samples: dict[str, list[float]] = {}
        plan = alternate({"plan": command, "plan_no_figures": [*command, "--no-figures"]}, args.runs, cwd=tmp,
                         samples=plan_samples)
    figures = figure_times(args.runs)

    over = {k: startup[k] - startup["python"] for k in ("version", "help")}
    bars = {
        f"--version <= python -c pass + {BARS['startup_over_python_s']:g} s": over["version"] <= BARS["startup_over_python_s"],
        f"--help <= python -c pass + {BARS['startup_over_python_s']:g} s": over["help"] <= BARS["startup_over_python_s"],
        f"check (paper) <= {BARS['check_s']:g} s": startup["check"] <= BARS["check_s"],
        f"scenario figure, 500 obstacles <= {BARS['figure_s']:g} s": figures["scenario"] <= BARS["figure_s"],
        f"plan, 150 obstacles, with figures <= {BARS['plan_s']:g} s": plan["plan"] <= BARS["plan_s"],
    }
    print(f"python -c pass        {startup['python']:.3f} s")
    print(f"mavplan --version     {startup['version']:.3f} s (+{over['version']:.3f} s)")
    print(f"mavplan --help        {startup['help']:.3f} s (+{over['help']:.3f} s)")
    print(f"mavplan check         {startup['check']:.3f} s (paper scenario)")
    print(f"figures, 500 obstacles: scenario {figures['scenario']:.3f} s, prm with roadmap {figures['planner']:.3f} s")
    print(f"mavplan plan          {plan['plan']:.3f} s (150 obstacles, prm, figures, mission files; "
          f"runs {min(plan_samples['plan']):.3f} to {max(plan_samples['plan']):.3f} s)")
    print(f"  without figures     {plan['plan_no_figures']:.3f} s (not a bar)")
    print(f"(medians of {args.runs} runs)")
    for bar, ok in bars.items():
        print(f"{'PASS' if ok else 'FAIL'}  {bar}")
    if args.json:
        doc = json.dumps({"startup": startup, "plan": plan, "plan_runs_s": plan_samples, "figures": figures,
                          "bars": bars}, indent=1)
        sys.stdout.write(doc + "\n") if args.json == "-" else Path(args.json).write_text(doc + "\n")
    return 0 if all(bars.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
