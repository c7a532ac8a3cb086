"""What `mavplan plan` writes for a fleet: result.json (the result contract's ``results`` for
every query flown, and the fleet's schedule: mavplan.fly.fleet_plan.FleetPlan.to_json), one
set of mission files per vehicle (``<name>_<planner>.plan`` and so on, holds included), and
``fleet.png``: every vehicle's route in its own colour, its holds and its gates."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np


def fleet_document(plan, planner: str, seed: int) -> dict[str, Any]:
    from mavplan.fly.fleet_plan import member_result_entries
    from mavplan.planning.pipeline import scenario_reference

    doc = {"scenario": plan.scenario.name, "scenario_file": scenario_reference(plan.scenario), "seed": seed,
           "results": member_result_entries(plan, planner)}
    doc.update(plan.to_json())
    fences = {m.name: m.flight.mission for m in plan.members if m.flight.mission.fence_margin is not None}
    for r in doc["results"]:
        mission = fences.get(r["vehicle"])
        if mission is not None:
            r["fence"] = {"margin_m": mission.fence_margin, "items": len(mission.fence)}
    if fences:  # as mavplan plan records it: the smallest margin (ArduPilot's FENCE_MARGIN must be no more)
        tightest = min(fences.values(), key=lambda mission: mission.fence_margin)
        auto = bool(getattr(tightest.fence_report, "auto_margin", False))
        doc["fence"] = {"margin_m": tightest.fence_margin, "margin": "auto" if auto else "given"}
    return doc


def member_stem(out_dir: Path, name: str, planner: str) -> Path:
    """Where a fleet member's mission files go: DIR/NAME_PLANNER.plan and so on."""
    return Path(out_dir) / f"{name}_{planner}"


def write_member_files(plan, out_dir: Path, planner: str, formats: Sequence[str] | None) -> list[Path]:
    from mavplan.formats.files import render_built, write_texts

    written = []
    for m in plan.members:
        texts = render_built(m.flight.mission, m.scenario, m.flight.path, formats)
        written += write_texts(texts, member_stem(out_dir, m.name, planner))
    return written


def figure_lines(plan) -> list:
    """Each member's route, holds and gates, for mavplan.figures.fleet."""
    from mavplan.figures.fleet import FleetLine

    lines = []
    for k, m in enumerate(plan.members):
        route = plan.routes[k]
        holds = []
        for at, seconds in sorted(m.holds.items()):
            if seconds > 0:
                p = route.at(np.array([at]))[0]
                holds.append((float(p[0]), float(p[1]), float(seconds)))
        gates = [tuple(map(float, route.at(np.array([o.gate.s]))[0, :2])) for o in plan.schedule.orders
                 if o.second.vehicle == k]
        lines.append(FleetLine(m.name, np.asarray(m.flight.path, float), holds, gates,
                               label=f"{m.name}: {route.length:.0f} m, ends at {plan.schedule.timelines[k].end_time:.0f} s"))
    return lines


def draw_plan(plan, world, target: Path) -> None:
    from mavplan.figures.fleet import Closest, fleet_figure

    sep = plan.scenario.separation
    c = plan.closest
    names = [m.name for m in plan.members]
    closest = None if c is None else Closest(c.distance, c.where, f"closest predicted: {names[c.pair[0]]} and "
                                             f"{names[c.pair[1]]}, {c.distance:.2f} m at {c.t:.0f} s")
    title = (f"{plan.scenario.name}: {len(plan.members)} vehicles, {sep.describe()} apart; makespan "
             f"{plan.schedule.makespan:.0f} s")
    fleet_figure(title, plan.scenario, world, figure_lines(plan), target, closest)


def is_fleet_output(name: str, planners: Sequence[str], suffixes: Sequence[str]) -> bool:
    """Whether a file name is one `mavplan plan` writes for a fleet (fleet.png, NAME_PLANNER.SUFFIX)."""
    import re

    names = "|".join(map(re.escape, planners))
    ends = "|".join(map(re.escape, suffixes))
    return name == "fleet.png" or re.fullmatch(rf"[A-Za-z0-9][A-Za-z0-9_.-]*_({names})({ends})", name) is not None


__all__ = ["fleet_document", "member_stem", "write_member_files", "draw_plan", "figure_lines", "is_fleet_output"]
