"""What a survey covers and where it may fly: the survey polygon less the obstacles that block at
its altitude, grown by the wingspan (the *target*, which coverage is measured against), and the
part of it the vehicle's centre may be in (the *flyable* part: the target, also kept a wingspan
inside the area). The camera sees past an obstacle, so the target is not eroded any further;
lanes beside an obstacle cover what they can of the ground round it."""

from __future__ import annotations

from dataclasses import dataclass

import shapely
from shapely.geometry import MultiPolygon, Polygon

from mavplan.errors import ScenarioError
from mavplan.humanize import metres
from mavplan.scenario.model import Scenario
from mavplan.scenario.surveys import Survey
from mavplan.world.free_space import World
from mavplan.world.geometry import polygonal

MIN_FREE_M2 = 1.0  # a survey whose free part is smaller than this has nothing to cover


@dataclass(frozen=True)
class SurveyRegion:
    polygon: Polygon  # the survey polygon as given
    target: Polygon | MultiPolygon  # the polygon less the blocking obstacles grown by the wingspan
    flyable: Polygon | MultiPolygon  # the target where the vehicle's centre may be (in free space)
    world: World  # at the survey's altitude


def survey_region(scenario: Scenario, survey: Survey, world: World) -> SurveyRegion:
    """The target and flyable parts of ``survey`` in ``world`` (the world at its altitude), or
    the error that the polygon has no free part."""
    polygon = survey.polygon_shape
    target = polygonal(shapely.make_valid(shapely.difference(polygon, world.blocked)))
    flyable = polygonal(shapely.make_valid(shapely.intersection(target, world.free)))
    if flyable.area < MIN_FREE_M2:
        blocking = len(world.obstacles)
        raise ScenarioError(scenario.file, f"{survey.source}.polygon",
                            f"the survey polygon has no free part: the {blocking} obstacles that block at "
                            f"{metres(survey.altitude)}, grown by the wingspan {metres(world.inflation)}, and the area's "
                            f"edge cover it (free: {flyable.area:.2f} m2)")
    return SurveyRegion(polygon, target, flyable, world)


def region_part(region: SurveyRegion, piece: Polygon) -> SurveyRegion | None:
    """The part of ``region`` inside ``piece`` (a part of its polygon), or None where nothing of
    it is flyable."""
    target = polygonal(shapely.make_valid(shapely.intersection(region.target, piece)))
    flyable = polygonal(shapely.make_valid(shapely.intersection(region.flyable, piece)))
    if flyable.area < MIN_FREE_M2:
        return None
    return SurveyRegion(piece, target, flyable, region.world)


__all__ = ["SurveyRegion", "survey_region", "region_part", "MIN_FREE_M2"]
