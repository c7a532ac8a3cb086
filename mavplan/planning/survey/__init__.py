"""Survey missions: lawnmower coverage of a polygon with no-fly zones inside it.

The free part of the survey polygon (less the obstacles that block at its altitude, grown by the
wingspan) is cut into boustrophedon cells, lanes are laid in each at the survey's spacing, the
cells are ordered and joined by transits from mavplan's planners, and the coverage of the
camera-on lanes is measured. ``plan_survey`` is the entry point; docs/surveys.md describes it.
"""

from mavplan.planning.survey.plan import (DEFAULT_PLANNER, SurveyError, SurveyPlan, SurveySettings, choose_survey,
                                          plan_survey, survey_settings)

__all__ = ["plan_survey", "choose_survey", "survey_settings", "SurveyPlan", "SurveySettings", "SurveyError",
           "DEFAULT_PLANNER"]
