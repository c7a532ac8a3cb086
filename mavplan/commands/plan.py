"""`mavplan plan`: plan every (or one) query with one or all planners; write result.json,
figures and mission files."""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path
from typing import Any

from mavplan import atomic
from mavplan.commands.common import choose_queries, info, load_world, parse_overrides, safe_name, warn
from mavplan.mission.limits import build_checked_mission, check_fence_fits
from mavplan.planning.inputs import check_planner_memory
from mavplan.commands.flags import add_scenario_argument
from mavplan.errors import MavplanError
from mavplan.commands.flags import DEFAULT_FORMATS, SUFFIXES, add_mission_arguments, whole_number
from mavplan.progress import step

DEFAULT_MIN_LEG = 1.0  # m, SmoothOptions.min_leg (the tests check they agree)


def register(sub) -> None:
    p = sub.add_parser("plan", help="plan collision-free paths for the scenario's queries",
                       description="Plan each query with the chosen planner(s), smooth the paths, and write "
                                   "result.json, a figure per planner and mission files into --out.")
    add_scenario_argument(p)
    p.add_argument("--planner", default="prm",
                   help="planner name (prm, voronoi, visibility, or a plugin's: see `mavplan planners`) "
                        "or 'all' (default: prm)")
    p.add_argument("--query", default="all", help="query index, or 'all' (default)")
    p.add_argument("--seed", type=whole_number, default=0, help="random seed, a whole number >= 0 (default: 0)")
    p.add_argument("--out", default=None,
                   help="output directory (default: out/<scenario name>/, the name made safe as a file name)")
    p.add_argument("--json", action="store_true", help="also print result.json to stdout (and nothing else there)")
    p.add_argument("--param", action="append", default=[], metavar="PLANNER.KEY=VALUE",
                   help="override a planner parameter, e.g. prm.nodes=3000 (repeatable)")
    p.add_argument("--turn-radius", type=float, default=None, metavar="M",
                   help="round corners with arcs of this minimum turn radius, m (default for a plane or VTOL: "
                        "speed^2 / (g tan(vehicle.max_bank_deg)); for a multicopter: none, sharp corners)")
    p.add_argument("--max-leg", type=float, default=None, metavar="M", help="split legs longer than this, m")
    p.add_argument("--min-leg", type=float, default=DEFAULT_MIN_LEG, metavar="M",
                   help="merge runs of legs shorter than this round a corner into fewer waypoints, adding at "
                        f"most 0.1 %% to the length; 0: off (default: {DEFAULT_MIN_LEG:g})")
    p.add_argument("--no-figures", action="store_true", help="do not draw figures")
    add_mission_arguments(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from mavplan.figures.process import Figures

    # Started first of all: the figure process imports matplotlib while this one reads the
    # scenario, and renders the maps while it plans.
    with Figures(enabled=not args.no_figures) as figures:
        return _plan(args, figures)


def _plan(args: argparse.Namespace, figures) -> int:
    from mavplan.commands.flags import mission_options_from_args
    from mavplan.outputset import StagedOutputs
    from mavplan.planning.pipeline import PlannerRun, result_document
    from mavplan.planners import available, get_planner
    from mavplan.planners.base import parse_params
    from mavplan.planning.smoothing.paths import MIN_ARC_RADIUS
    from mavplan.planning.smoothing.smooth import SmoothOptions

    scenario, world = load_world(args.scenario)
    if scenario.surveys and not scenario.queries:
        return _plan_surveys(args, figures)
    if scenario.fleet:
        figures.show(scenario, world, [])  # the fleet's figure is drawn here
        return _plan_fleet(args, scenario, world)
    names = available() if args.planner == "all" else [args.planner]
    figures.show(scenario, world, names)
    overrides = parse_overrides(args.param)
    for planner in overrides:
        if planner not in names:
            raise MavplanError(f"--param {planner}.*: planner {planner!r} is not being run (running: {', '.join(names)})")
    for name in names:  # a bad value or one too large for the memory fails now, not part-way
        parse_params(get_planner(name), overrides.get(name, {}), f"--param {name}")
        check_planner_memory(scenario, world, name, overrides.get(name))
    # Beyond these a request cannot be flown anyway, and would only cost memory and time.
    # (Arcs tighter than MIN_ARC_RADIUS would be centimetre legs: leave such corners sharp.)
    for label, value, low, high in (("--turn-radius", args.turn_radius, MIN_ARC_RADIUS, 1e4),
                                    ("--max-leg", args.max_leg, 0.1, 1e6)):
        if value is not None and not low <= value <= high:
            raise MavplanError(f"{label}: must be {low:g} to {high:,.0f} m, got {value}")
    if not (args.min_leg >= 0 and math.isfinite(args.min_leg)):
        raise MavplanError(f"--min-leg: must be 0 (off) or a positive number of metres, got {args.min_leg}")
    queries = choose_queries(args.query, len(scenario.queries))
    smoothing = SmoothOptions(turn_radius=args.turn_radius, max_leg=args.max_leg, min_leg=args.min_leg or None)
    out_dir = Path(args.out) if args.out else Path("out") / safe_name(scenario.name)
    atomic.check_writable_dir(out_dir, "--out" if args.out else "output directory")
    options = mission_options_from_args(args)
    # Fence and rally points do not depend on the path: if they cannot fit, say so now.
    check_fence_fits(scenario, world, options)

    from mavplan.world.worlds import Worlds
    from mavplan.planning.queries import plan_queries, query_smoothing

    worlds = Worlds(scenario, world)
    from mavplan.world.tight_ends import tight_end_warnings

    for line in tight_end_warnings(scenario, worlds):
        warn(line)
    missions = _Missions(scenario, world, options)
    runs: list["PlannerRun"] = []
    for name in names:
        def done(result, name=name) -> None:  # its mission now, and its paths drawn while the next is planned
            missions.add(result)
            figures.path(name, result, missions.seqs.get((name, result.query)))

        runs.append(plan_queries(scenario, worlds, name, queries, args.seed, overrides.get(name), smoothing,
                                 options, on_roadmap=lambda roadmap, name=name: figures.roadmap(name, roadmap),
                                 on_result=done))
    results = [r for run_ in runs for r in run_.results]
    doc = result_document(scenario, args.seed, results)
    failures, fences, seqs = missions.failures, missions.fences, missions.seqs
    margin_note = _record_fence_margins(doc, missions.fitted, options)

    # The whole output set is staged and swapped in at once: a failure part-way (a full disk)
    # leaves the previous set as it was, and files of an earlier run that this one does not
    # write again (mission files of other planners or queries, figures) are removed, since
    # they would look current.
    with StagedOutputs(out_dir, is_plan_output, "--out" if args.out else "output directory") as stage, \
            step("writing mission files" + ("" if args.no_figures else " and figures")):
        try:
            if not args.no_figures:
                for run_ in runs:
                    name = run_.results[0].planner if run_.results else "plan"
                    figures.draw(run_, stage.dir / f"{name}.png", {q: s for (p, q), s in seqs.items() if p == name})
            _write_mission_files(args, scenario, missions.built, stage.dir)
            if "html" in (getattr(args, "formats", None) or ()):
                from mavplan.figures.html import plan_page

                atomic.write_text(stage.dir / "plan.html", plan_page(scenario, world, runs, seqs, fences))
            atomic.write_text(stage.dir / "result.json", json.dumps(doc, indent=1) + "\n")
            figures.finish()
        except BaseException:
            figures.abandon()  # before the staged outputs are removed: nothing writes there after
            raise
    written, removed = stage.written, stage.removed

    for r in results:
        if r.found:
            info(f"{r.planner:>10} query {r.query}: {r.length_m:8.2f} m raw, {r.smoothed_length_m:8.2f} m smoothed, "
                 f"clearance {f'{r.min_clearance_m:.2f} m' if math.isfinite(r.min_clearance_m) else 'n/a (no obstacles)'}, "
                 f"build {1e3 * r.build_s:.1f} ms, query {1e3 * r.query_s:.1f} ms, smooth {1e3 * r.smooth_s:.1f} ms"
                 + _turn_note(query_smoothing(scenario, r.query, smoothing, options).turn_radius, r.min_turn_radius_m))
        else:
            info(f"{r.planner:>10} query {r.query}: no path ({r.reason})")
    from mavplan.mission.builder import fenced_scenario

    for label, fitted, fworld in fences:  # what the fence had to simplify or leave out to fit the autopilot
        if fitted is not None and (fitted.simplified or fitted.left_out):
            info(f"{label}: {fitted.summary(fenced_scenario(scenario, fworld))}")
    if margin_note:
        warn(margin_note)
    for note in missions.end_notes:  # a plane's default end, moved to where it fits
        info(note)
    if removed:
        names = ", ".join(p.name for p in removed[:6]) + (f" and {len(removed) - 6} more" if len(removed) > 6 else "")
        info(f"removed {len(removed)} files of an earlier run that this one did not write: {names}")
    info(f"wrote {len(written)} files to {out_dir}/")
    if args.json:
        json.dump(doc, sys.stdout, indent=1)
        sys.stdout.write("\n")
    if failures:
        more = f"; {len(failures) - 1} other paths do not fit either" if len(failures) > 1 else ""
        raise MavplanError(f"{failures[0][1]}{more}; the paths are in {out_dir / 'result.json'}")
    return 3 if any(not r.found for r in results) else 0


def _plan_fleet(args: argparse.Namespace, scenario, world) -> int:
    """A fleet (mavplan.fly.fleet_plan): every vehicle's mission with its holds, result.json and
    fleet.png; exit 3 when no schedule keeps the separation (the error names the pair and place)."""
    from mavplan.commands.flags import mission_options_from_args
    from mavplan.fly.fleet_files import draw_plan, fleet_document, write_member_files
    from mavplan.fly.fleet_plan import plan_fleet
    from mavplan.outputset import StagedOutputs
    from mavplan.planners import available

    if args.planner == "all" or args.planner not in available():
        raise MavplanError(f"--planner: a fleet is planned with one planner ({', '.join(available())}), "
                           f"got {args.planner!r}")
    if args.query != "all":
        raise MavplanError("--query: a fleet flies the queries its fleet: section gives each vehicle; leave --query out")
    overrides = parse_overrides(args.param)
    check_planner_memory(scenario, world, args.planner, overrides.get(args.planner))
    out_dir = Path(args.out) if args.out else Path("out") / safe_name(scenario.name)
    atomic.check_writable_dir(out_dir, "--out" if args.out else "output directory")
    with step("planning the fleet"):
        plan = plan_fleet(scenario, args.planner, options=mission_options_from_args(args), seed=args.seed,
                          params=overrides.get(args.planner))
    doc = fleet_document(plan, args.planner, args.seed)
    formats = tuple(f for f in getattr(args, "formats", None) or DEFAULT_FORMATS if f != "html")
    with StagedOutputs(out_dir, is_plan_output, "--out" if args.out else "output directory") as stage, \
            step("writing mission files" + ("" if args.no_figures else " and the figure")):
        write_member_files(plan, stage.dir, args.planner, formats)
        if not args.no_figures:
            draw_plan(plan, world, stage.dir / "fleet.png")
        atomic.write_text(stage.dir / "result.json", json.dumps(doc, indent=1) + "\n")
    for entry in doc["fleet"]:
        holds = ", ".join(f"{h['seconds']:g} s at ({h['x']:.1f}, {h['y']:.1f})" for h in entry["holds"]) or "none"
        info(f"{entry['name']:>10}: queries {', '.join(map(str, entry['queries']))}, {entry['route_m']:.0f} m, "
             f"ends at {entry['predicted_end_s']:.0f} s (alone {entry['alone_s']:.0f} s); holds: {holds}")
    c = doc["min_separation"]
    info(f"predicted: closest {doc['min_separation_m']:.2f} m ({c['pair'][0]} and {c['pair'][1]} at {c['t']:.0f} s), "
         f"separation {scenario.separation.describe()}; makespan {doc['makespan_s']:.0f} s, longest alone "
         f"{doc['longest_alone_s']:.0f} s")
    for note in plan.notes:
        warn(note)
    info(f"wrote {len(stage.written)} files to {out_dir}/")
    if args.json:
        json.dump(doc, sys.stdout, indent=1)
        sys.stdout.write("\n")
    return 0


def _plan_surveys(args: argparse.Namespace, figures) -> int:
    """A scenario with surveys and no queries: its surveys, as `mavplan survey` plans them
    (mavplan.commands.survey_run), with this command's planner (the shortest for 'all')."""
    from mavplan.commands.survey_run import plan_surveys

    info("the scenario has surveys and no queries: planning its surveys, as mavplan survey does")
    args.survey = "all"
    if args.planner == "all":
        args.planner = "visibility"
    args.formats = tuple(f for f in args.formats if f != "html")  # (a survey has no HTML view)
    return plan_surveys(args, figures)


def _record_fence_margins(doc: dict, fitted: dict, options) -> str | None:
    """Each result's fence (``fence``: the margin its edges keep from the route, and its items)
    and, at the top, the smallest margin of them all: ArduPilot's FENCE_MARGIN must be no more.
    Returns the warning to give when an automatic margin came out below ArduPilot's default."""
    from mavplan.mission.fence_fit import DEFAULT_MARGIN_M
    from mavplan.humanize import metres

    for r in doc["results"]:
        f = fitted.get((r["planner"], r["query"]))
        if f is not None:
            r["fence"] = {"margin_m": f.margin, "items": f.items}
    if not fitted:
        return None
    tightest = min(fitted.values(), key=lambda f: f.margin)
    doc["fence"] = {"margin_m": tightest.margin, "margin": "auto" if tightest.auto_margin else "given"}
    if not tightest.auto_margin or tightest.margin >= DEFAULT_MARGIN_M:
        return None
    return (f"the fence keeps {metres(tightest.margin)} from the route, less than ArduPilot's default "
            f"{metres(DEFAULT_MARGIN_M)} margin ({tightest.margin_limited_by} is only that far from it): set "
            f"FENCE_MARGIN to {tightest.margin:g} or less on the vehicle (mavplan fly does it; mavplan upload "
            "--set-params does)")


def _turn_note(asked: float | None, flown: float | None) -> str:
    """With --turn-radius: the tightest turn the waypoints ask for, and whether it falls short."""
    if asked is None or flown is None:
        return ""
    short = " (the geometry allows no wider turn there)" if flown < asked - 1e-6 else ""
    return f", tightest turn {flown:.3g} m{short}"


def mission_stem(out_dir: Path, planner: str, query: int) -> Path:
    """Where `mavplan plan` writes a path's mission files: DIR/PLANNER_qN.plan and so on."""
    return out_dir / f"{planner}_q{query}"


def is_plan_output(name: str) -> bool:
    """Whether a file name is one `mavplan plan` writes: result.json, PLANNER.png and
    PLANNER_qN.SUFFIX for the registered planners and mission formats. Only these are removed
    when a rerun does not write them again."""
    from mavplan.planners import available

    from mavplan.fly.fleet_files import is_fleet_output

    planners = "|".join(map(re.escape, available()))
    suffixes = "|".join(map(re.escape, SUFFIXES.values()))
    return name in ("result.json", "plan.html") or \
        re.fullmatch(rf"({planners})(\.png|_q\d+({suffixes}))", name) is not None or \
        is_fleet_output(name, available(), list(SUFFIXES.values()))


class _Missions:
    """The mission of every path found, built and checked as each path is done. Paths whose
    mission does not fit the autopilot are kept with the reason instead (their result stays in
    result.json); also kept: how each mission's fence was fitted, and each mission's sequence
    number per point of its path (the figures number the waypoints with them)."""

    def __init__(self, scenario, world, options):
        self.scenario, self.world, self.options = scenario, world, options
        self.failures: list[tuple[Any, str]] = []
        self.fences: list[tuple[str, Any, Any]] = []
        self.seqs: dict[tuple[str, int], Any] = {}
        self.built: list[tuple[Any, Any]] = []  # (result, its mission)
        self.fitted: dict[tuple[str, int], Any] = {}  # (planner, query) -> its fitted fence
        self.end_notes: list[str] = []  # where a plane's default end was moved

    def add(self, r) -> None:
        if not r.found:
            return
        where = f"{self.scenario.file}: {r.planner} query {r.query}: mission"
        qworld = r.world or self.world
        try:
            mission = build_checked_mission(self.scenario, qworld, r.smoothed, self.options, where, query=r.query)
        except MavplanError as exc:
            self.failures.append((r, str(exc)))
            return
        self.fences.append((f"{r.planner:>10} query {r.query}", mission.fence_report, qworld))
        if mission.fence_report is not None:
            self.fitted[(r.planner, r.query)] = mission.fence_report
        if mission.end_note:
            self.end_notes.append(f"{r.planner:>10} query {r.query}: {mission.end_note}")
        self.seqs[(r.planner, r.query)] = mission.point_seq
        self.built.append((r, mission))  # written as it is: built once


def _write_mission_files(args, scenario, missions, out_dir: Path) -> None:
    """A .plan/.waypoints/.geojson (per --formats) for every mission that fits."""
    from mavplan.formats.files import render_built, write_texts

    formats = tuple(f for f in getattr(args, "formats", None) or DEFAULT_FORMATS if f != "html")
    for r, mission in missions:
        write_texts(render_built(mission, scenario, r.smoothed, formats), mission_stem(out_dir, r.planner, r.query))
