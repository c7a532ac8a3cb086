"""What a scripted flight flies, as one mission: its legs (transits, queries, the way back),
the whole path from where the vehicle stands, and the mission built from it; shared by the
copter's flight plan (mavplan.fly.plan) and the plane's (mavplan.fly.plane_flight)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mavplan.errors import MavplanError
from mavplan.mission.model import Mission
from mavplan.scenario.model import Query, Scenario
from mavplan.world.free_space import World

AT_START_M = 3.0  # a vehicle this close to the start flies the query from where it stands


class FlightPlanError(MavplanError):
    """The flight cannot be planned from where the vehicle is (exit code 2; 3 when no path)."""

    def __init__(self, message: str, exit_code: int = 2):
        super().__init__(message)
        self.exit_code = exit_code


@dataclass
class Leg:
    kind: str  # "transit" | "query" | "return"
    query: int  # the query it leads to or is
    path: np.ndarray  # local metres
    first: int = 0  # index of its first point in the flight path
    last: int = 0  # index of its last point
    slow_from: int | None = None  # index of the point from which it flies slowly into a hop (HOP_SPEED)
    passed_m: float = 0.0  # how far from its start or goal the leg ends (a plane's: mavplan.fly.plane_legs)


@dataclass
class FlightPlan:
    scenario: Scenario  # as given: its wingspan is what the report holds the flight to
    planning_scenario: Scenario  # wingspan grown by the margin: what the paths were planned with
    world: World
    legs: list[Leg]
    path: np.ndarray  # the whole flight, local metres, from the take-off point
    mission: Mission
    margin: float
    corner_hold_s: float
    first_waypoint_seq: int  # mission seq of the first path point flown to
    queries: list[int] = field(default_factory=list)
    skipped_points: int = 0  # leading path points a plane does not fly to (its climb-out)
    notes: list[str] = field(default_factory=list)  # what to say before take-off (mavplan.fly.margin_check)
    # a plane's: the guidance it was planned for (mavplan.fly.plane), how it ends
    # (mavplan.fly.plane_end) and the heading it climbs out on
    guidance: object = None
    end: object = None
    heading_deg: float | None = None
    expected_path: np.ndarray | None = None  # the path with what the end flies (a loiter's circle)
    survey: object = None  # a survey's flight: its plan (mavplan.planning.survey.SurveyPlan)

    def seq_of_point(self, i: int) -> int:
        """The mission seq of path point i, or of the first point after it that is flown to
        (a plane leaves out the points of its climb-out)."""
        seqs = self.mission.point_seq
        later = [int(s) for s in seqs[i:] if s >= 0]
        return later[0] if later else self.first_waypoint_seq + i


def vehicle_xy(scenario: Scenario, lat: float, lon: float) -> np.ndarray:
    return np.asarray(scenario.frame.to_local(lat, lon), float).reshape(2)


def start_as_home(scenario: Scenario, query: Query) -> str:
    lat, lon = scenario.frame.to_geodetic(np.asarray(query.start, float))
    return f"{float(lat):.7f},{float(lon):.7f},{scenario.origin.alt:g}"


__all__ = ["FlightPlan", "Leg", "FlightPlanError", "AT_START_M", "vehicle_xy", "start_as_home"]
