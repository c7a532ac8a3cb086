"""A survey's mission files and its result document.

The .plan holds the survey as plain mission items (waypoints and DO_SET_CAM_TRIGG_DIST), not
as QGroundControl's Survey complex item: that item keeps only a polygon and regenerates its
transects from it when loaded (SurveyComplexItem), with no holes or exclusion zones, so it
could not hold lanes that go round the obstacles. QGC shows and uploads the items as they are.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Sequence

from mavplan.formats.base import SUFFIXES
from mavplan.formats.render import render

if TYPE_CHECKING:  # pragma: no cover
    from mavplan.mission.model import Mission
    from mavplan.planning.survey.plan import SurveyPlan
    from mavplan.scenario.model import Scenario

DEFAULT_SURVEY_FORMATS = ("plan", "waypoints", "geojson", "kml", "fence", "rally")


def survey_stem(index: int) -> str:
    """The name of survey ``index``'s files (its mission files, its figure): ``survey0``."""
    return f"survey{index}"


def survey_texts(plan: "SurveyPlan", mission: "Mission", formats: Sequence[str]) -> dict[str, str]:
    """File name -> text of each requested mission file (fence and rally files only when the
    mission has a fence or rally points)."""
    empty = {"fence": not mission.fence, "rally": not mission.rally}
    stem = survey_stem(plan.index)
    return {stem + SUFFIXES[fmt]: render(fmt, mission, plan.scenario, plan.route.path)
            for fmt in dict.fromkeys(formats) if not empty.get(fmt, False)}


def survey_entry(plan: "SurveyPlan", mission: "Mission") -> dict[str, Any]:
    """The plan's result (mavplan.planning.survey.plan.SurveyPlan.to_json) with its mission's items
    and fence."""
    doc = plan.to_json()
    doc["items"] = len(mission.mission)
    fitted = mission.fence_report
    doc["fence"] = None if fitted is None else {"margin_m": fitted.margin, "items": fitted.items}
    return doc


def survey_document(scenario: "Scenario", entries: list[dict[str, Any]]) -> dict[str, Any]:
    from mavplan.planning.pipeline import scenario_reference

    return {"scenario": scenario.name, "scenario_file": scenario_reference(scenario), "surveys": entries}


def is_survey_output(name: str) -> bool:
    """Whether a file name is one `mavplan survey` writes (only those are removed on a rerun)."""
    import re

    suffixes = "|".join(map(re.escape, list(SUFFIXES.values()) + [".png"]))
    return name == "result.json" or re.fullmatch(rf"survey\d+({suffixes})", name) is not None


__all__ = ["survey_texts", "survey_entry", "survey_document", "survey_stem", "is_survey_output",
           "DEFAULT_SURVEY_FORMATS"]
