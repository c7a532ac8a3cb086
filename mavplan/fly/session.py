"""One vehicle's scripted flight, step by step: get it ready, plan, upload, start, follow, and
record what was flown (the steps are mavplan.fly.runner's). :func:`fly` runs them in turn for
one vehicle; a fleet (mavplan.fly.fleet) runs each step for every vehicle before the next.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from mavplan.fly.runner import (ARDUPILOT_STREAMS, PX4_QUIET, STREAMS, FlightResult, FlyOptions, Progress, configure,
                                default_timeout, follow, make_safe, planned_type, start, wait_ready)
from mavplan.mavlink import operations as ops
from mavplan.mavlink.control import Commander
from mavplan.mavlink.results import MavlinkError


class FlightSession:
    """A vehicle on a link, the flight's options, and the FlightResult its steps fill in."""

    def __init__(self, link, scenario, options: FlyOptions, say: Progress | None = None):
        from mavplan.fly.params import ParamChanges

        self.link, self.scenario, self.options = link, scenario, options
        self.say = say or (lambda text: None)
        vehicle = link.vehicle
        self.planned = planned_type(scenario, vehicle, self.say)
        self.cmd = Commander(link, vehicle.flavour, vehicle.is_plane)
        self.result = FlightResult(False, flavour=vehicle.flavour, vehicle=vehicle.describe(),
                                   param_changes=ParamChanges())
        self.arduplane = vehicle.flavour == "ardupilot" and self.planned == "plane"
        self.guidance: dict | None = None

    @property
    def autopilot(self) -> str:
        return "px4" if self.cmd.flavour != "ardupilot" else "ardupilot"

    def prepare(self, rates: dict[int, float] | None = None) -> np.ndarray:
        """Streams (and ``rates`` on top), a plane's guidance, the parameters, then until it can
        arm; where it stands, local metres."""
        from mavplan.fly.flight_plan import vehicle_xy
        from mavplan.fly.setup import read_guidance

        cmd = self.cmd
        streams = dict(STREAMS)
        if cmd.flavour == "ardupilot":
            streams.update(ARDUPILOT_STREAMS)
        if cmd.flavour == "px4":
            streams.update({m: 0 for m in PX4_QUIET})
        streams.update(rates or {})
        cmd.request_streams(streams)
        # a plane's guidance is read first: RTL_AUTOLAND among it is set before the pre-arm checks
        self.guidance = read_guidance(cmd, self.say) if self.arduplane else None
        configure(cmd, self.say, self.result.param_changes, self.guidance)
        wait_ready(cmd, self.options.ready_timeout_s, self.say)
        t = cmd.telemetry
        return vehicle_xy(self.scenario, t.position.lat, t.position.lon)

    def plan(self, here: np.ndarray):
        """The flight from ``here`` through the chosen queries (mavplan.fly.plan), or the chosen
        survey (mavplan.fly.survey)."""
        o, t = self.options, self.cmd.telemetry
        if o.survey is not None:
            from mavplan.fly.survey import plan_survey_flight

            return plan_survey_flight(self.scenario, o.survey, o.planner, here, self.autopilot, o.mission, o.margin,
                                      o.corner_hold_s, self.planned == "plane", o.seed, o.params)
        from mavplan.fly.plan import plan_flight

        heading = t.heading_deg if self.arduplane else None
        return plan_flight(self.scenario, o.planner, o.queries or [0], here, self.autopilot, o.mission, o.margin,
                           o.corner_hold_s, self.planned == "plane", o.seed, o.params, o.smoothing,
                           vehicle_params=self.guidance, heading_deg=heading)

    def tell_plan(self, plan) -> None:
        if self.options.survey is not None:
            legs = f"survey {self.options.survey} ({len(plan.survey.route.lanes)} lanes)"
        else:
            legs = ", ".join(f"{leg.kind} {leg.query}" for leg in plan.legs)
        length = float(np.sum(np.hypot(*np.diff(plan.path, axis=0).T))) if len(plan.path) > 1 else 0.0
        self.say(f"planned {legs}: {length:.0f} m, {len(plan.mission.mission)} mission items")
        for note in plan.notes:
            self.say(f"warning: {note}")
        if plan.guidance is not None:
            self.say(plan.guidance.describe() + (f"; {plan.guidance.speed_note}" if plan.guidance.speed_note else ""))
            self.say(f"climbing out on {plan.heading_deg:.0f} degrees; the end: {plan.end.note}")

    def upload(self, plan) -> None:
        """The plan's parameters (a plane's), mission, fence and rally (verified), the fence margin."""
        from mavplan.fly.setup import apply_changes, enable_fence

        self.result.plan = plan
        cmd, result = self.cmd, self.result
        if self.arduplane:
            apply_changes(cmd, plan, self.guidance, result.param_changes, self.say)
        result.uploads = ops.upload(self.link, plan.mission, timing=self.options.timing)
        failed = next((r for r in result.uploads if not r.ok), None)
        if failed is not None:
            raise MavlinkError(f"{failed.type_name} upload failed: {failed.error}", failed.failure)
        if plan.mission.fence:
            from mavplan.mavlink.fence_margin import hold_fence_margin

            def record(name: str, value: float, old: float, why: str) -> float:
                return result.param_changes.set(cmd, name, value, why, {name: old}).confirmed

            note = hold_fence_margin(self.link, plan.mission.fence_margin, set_it=True, setter=record)
            if note:
                self.say(note)
        if self.arduplane:
            result.fence = enable_fence(cmd, plan, self.guidance, result.param_changes, self.say)
        result.fence_breaches_before = cmd.telemetry.fence_breaches

    def start(self) -> None:
        start(self.cmd)
        t = self.cmd.telemetry
        self.result.armed_at = t.vehicle_time()
        t.recording = True

    def follow(self, timeout_s: float | None = None, tick: Callable | None = None) -> None:
        o, plan = self.options, self.result.plan
        follow(self.cmd, plan, timeout_s or o.timeout_s or default_timeout(plan, self.scenario, o.loiter_turns),
               self.say, o.loiter_turns, self.result, tick if tick is not None else o.tick)
        self.result.ok = True

    def failed(self, exc: MavlinkError) -> None:
        """The flight ends with ``exc``: recorded, and the vehicle left as safe as can be."""
        r = self.result
        r.error = str(exc)
        r.failure = getattr(exc, "kind", exc.failure.value)
        r.exit_code = exc.exit_code
        if self.cmd.telemetry.armed:
            r.safe_action = make_safe(self.cmd, self.say)

    def finish(self) -> FlightResult:
        """What was flown into the result; the parameters put back when asked; the link let go."""
        r, t, cmd = self.result, self.cmd.telemetry, self.cmd
        r.track, r.reached, r.passed, r.texts = list(t.track), dict(t.reached), dict(t.passed), list(t.texts)
        r.ended_at = t.vehicle_time()
        r.home = t.home
        r.ended_mode = cmd.mode_name()
        r.fence_breaches, r.fence_breach_status = t.fence_breaches, t.fence_breach
        if self.options.restore_params and r.param_changes.changes:
            try:
                for p in r.param_changes.restore(cmd):
                    self.say(f"restored {p['name']} = {p['value']:g}" if p["restored"] else
                             f"did not restore {p['name']}: {p['why']}")
            except MavlinkError as exc:
                self.say(f"could not restore the parameters: {exc}")
        if t in self.link.observers:
            self.link.observers.remove(t)
        return r


def fly(link, scenario, options: FlyOptions, progress: Progress | None = None) -> FlightResult:
    """Plan from where the vehicle is, upload, arm, fly and follow the mission to its end."""
    session = FlightSession(link, scenario, options, progress)
    try:
        plan = session.plan(session.prepare())
        session.result.plan = plan
        session.tell_plan(plan)
        session.upload(plan)
        session.start()
        session.follow()
    except MavlinkError as exc:
        session.failed(exc)
    finally:
        session.finish()
    return session.result


__all__ = ["FlightSession", "fly"]
