"""Scripted flights: plan from where the vehicle stands, fly, and prove the track kept clear.

The steps a SITL test script needs, as a Python API::

    from mavplan.scenario.files import load_scenario
    from mavplan.mavlink.link import connect
    from mavplan.fly import FlyOptions, fly, build_report, write_report

    scenario = load_scenario("missions/paper.yaml")
    link = connect("tcp:127.0.0.1:5760")              # ArduPilot SITL; PX4: udpin:127.0.0.1:14540
    link.wait_vehicle(timeout=30)
    result = fly(link, scenario, FlyOptions(planner="visibility", queries=[0, 1, 2, 3, 4]))
    link.close()
    report = build_report(result, scenario)           # the flight.json document
    write_report(report, scenario, result.plan.world, "out/flight")
    assert report["ok"], report["error"] or report["closest_approach"]

- :mod:`mavplan.fly.plan` - transits, queries and the way back as one mission;
- :mod:`mavplan.fly.runner` - readiness, upload, arming, following the mission, making safe;
- :mod:`mavplan.fly.report` - clearance on the flown track, cross-track error, files;
- :mod:`mavplan.fly.logs` - tracks from ArduPilot dataflash and PX4 ULog files.
"""

from mavplan.fly.flight_plan import FlightPlan, FlightPlanError
from mavplan.fly.plan import plan_flight
from mavplan.fly.report import build_report, write_report
from mavplan.fly.runner import FlightResult, FlyOptions
from mavplan.fly.session import fly

__all__ = ["fly", "FlyOptions", "FlightResult", "plan_flight", "FlightPlan", "FlightPlanError", "build_report",
           "write_report"]
