"""Surveys planned and written for a command (`mavplan survey`, and `mavplan plan` on a scenario
that has surveys and no queries): result.json, a figure and mission files per survey."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from mavplan import atomic
from mavplan.commands.common import info, load_world, parse_overrides, safe_name
from mavplan.errors import MavplanError
from mavplan.progress import step


def plan_surveys(args: argparse.Namespace, figures) -> int:
    """Every survey ``args.survey`` chooses, with ``args.planner`` for the transits, into ``args.out``."""
    from mavplan.commands.flags import mission_options_from_args
    from mavplan.formats.survey import is_survey_output, survey_document, survey_entry, survey_stem, survey_texts
    from mavplan.mission.survey import build_survey_mission
    from mavplan.outputset import StagedOutputs
    from mavplan.planners import available
    from mavplan.planning.survey import choose_survey, plan_survey

    scenario, _ = load_world(args.scenario)
    chosen = choose_survey(scenario, args.survey)
    if args.planner not in available():
        raise MavplanError(f"--planner: unknown planner {args.planner!r} (available: {', '.join(available())})")
    overrides = parse_overrides(args.param)
    for planner in overrides:
        if planner != args.planner:
            raise MavplanError(f"--param {planner}.*: planner {planner!r} is not being run (running: {args.planner})")
    options = mission_options_from_args(args)
    out_dir = Path(args.out) if args.out else Path("out") / safe_name(scenario.name) / "survey"
    atomic.check_writable_dir(out_dir, "--out" if args.out else "output directory")
    done = []
    for index in chosen:
        with step(f"planning survey {index}"):
            plan = plan_survey(scenario, index, args.planner, args.seed, overrides.get(args.planner), options)
            mission = build_survey_mission(plan, options)
        done.append((plan, mission))
    doc = survey_document(scenario, [survey_entry(plan, mission) for plan, mission in done])
    with StagedOutputs(out_dir, is_survey_output, "--out" if args.out else "output directory") as stage, \
            step("writing mission files" + ("" if args.no_figures else " and figures")):
        try:
            if not args.no_figures:
                from mavplan.figures.survey import draw_survey, survey_drawing

                for plan, _ in done:
                    target = stage.dir / f"{survey_stem(plan.index)}.png"
                    figures.call(target, draw_survey, survey_drawing(plan), target)
            for plan, mission in done:
                for name, text in survey_texts(plan, mission, args.formats).items():
                    atomic.write_text(stage.dir / name, text)
            atomic.write_text(stage.dir / "result.json", json.dumps(doc, indent=1) + "\n")
            figures.finish()
        except BaseException:
            figures.abandon()  # before the staged outputs are removed: nothing writes there after
            raise
    for entry in doc["surveys"]:
        gaps = f", {entry['uncovered_m2']:.0f} m2 not covered" if entry["uncovered_m2"] >= 1 else ""
        gsd = f", GSD {entry['gsd_cm']:.2f} cm/px" if entry["gsd_cm"] is not None else ""
        angles = entry.get("angles_deg") or [entry["angle_deg"]]
        named = list(dict.fromkeys(f"{h:.0f}" for h in angles))  # parts at one heading: it once
        parts = f" in {len(angles)} parts" if len(named) < len(angles) else ""
        info(f"survey {entry['survey']} ({entry['name']}): {entry['lanes']} lanes in {entry['cells']} cells at "
             f"{' and '.join(named)} degrees{parts}, "
             f"{entry['spacing_m']:g} m apart{gsd}; {entry['length_m']:.0f} m, "
             f"about {entry['flight_time_s']:.0f} s; coverage {100 * entry['coverage']:.2f} %{gaps}; "
             f"{entry['photos']} photos every {entry['trigger_m']:g} m; {entry['items']} mission items; "
             f"clearance {entry['min_clearance_m']:.2f} m")
    for plan, mission in done:
        fitted = mission.fence_report
        if fitted is not None and (fitted.simplified or fitted.left_out):
            from mavplan.mission.builder import fenced_scenario

            info(f"survey {plan.index}: fence: {fitted.summary(fenced_scenario(scenario, plan.world))}")
    info(f"wrote {len(stage.written)} files to {out_dir}/")
    if args.json:
        json.dump(doc, sys.stdout, indent=1)
        sys.stdout.write("\n")
    return 0


__all__ = ["plan_surveys"]
