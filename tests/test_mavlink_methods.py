"""--method auto|ftp|mission against the simulated vehicle: which lists go which way, the
fallback from FTP to the mission protocol and what it leaves on the vehicle, never a false
success; the command line's flags and JSON."""

from __future__ import annotations

import json

import pytest

from mavplan.mavlink import operations as ops
from mavplan.dialect import MAV
from mavplan.mavlink.radio import RadioLink
from mavplan.mavlink.results import Failure, MavlinkError
from mavplan.mavlink.server import TransferFaults
from mavplan.mavlink.sim import SimConfig
from mavplan.mavlink.sim import identity
from mavplan.mavlink.transfer import Timing
from mavplan.mavlink.verify import compare
from mavplan.mission.model import FENCE, MISSION, RALLY

from cli_run import mavplan
from mavlink_helpers import (FAST_BOOT, SimProcess, big_mission, one_error_line, paper_mission, running_sim,
                             vehicle_link)

QUICK = Timing(timeout_s=0.3, retries=2)


def ardupilot(**kw) -> SimConfig:
    return SimConfig(autopilot="ardupilot", boot_not_ready_s=FAST_BOOT, **kw)


def test_auto_on_ardupilot_writes_the_mission_file_and_reads_every_list_back_by_ftp():
    mission = paper_mission("ardupilot")
    with running_sim(ardupilot()) as (sim, url), vehicle_link(url) as link:
        results = ops.upload(link, mission)
        assert [(r.method, r.verify_method) for r in results] == [("ftp", "ftp"), ("mission", "ftp"),
                                                                  ("mission", "ftp")]
        assert all(r.ok for r in results) and sim.ftp.uploads == 1
        held, downloads = ops.download(link)
        assert [d.method for d in downloads] == ["ftp"] * 3
        for t in (MISSION, FENCE, RALLY):
            assert compare(mission.items(t), held.items(t), "ardupilot", mission_type=t) is None


def test_auto_on_px4_is_the_mission_protocol_and_asks_nothing_more():
    with running_sim(SimConfig(autopilot="px4")) as (sim, url), vehicle_link(url) as link:
        results = ops.upload(link, paper_mission("px4"))
        assert all(r.ok and r.method == "mission" == r.verify_method for r in results)
        assert link.vehicle.capabilities is None  # no AUTOPILOT_VERSION asked for: PX4 has no @MISSION files
        with pytest.raises(MavlinkError, match="--method ftp: .*no @MISSION files") as e:
            ops.upload(link, paper_mission("px4"), method="ftp")
        assert e.value.exit_code == 5


def test_an_ardupilot_without_ftp_gets_the_mission_protocol(monkeypatch):
    monkeypatch.setitem(identity.VERSIONS, "ardupilot", (0xFBEF & ~0x20, 0x040602FF))
    with running_sim(ardupilot()) as (sim, url), vehicle_link(url) as link:
        (r,) = ops.upload(link, big_mission("ardupilot", 5), [MISSION])
        assert r.ok and r.method == "mission" and r.verify_method == "mission" and sim.ftp.uploads == 0
        assert link.vehicle.capabilities == 0xFBEF & ~0x20
        with pytest.raises(MavlinkError, match="does not report MAVLink FTP"):
            ops.download(link, [MISSION], method="ftp")


def test_an_ftp_session_that_stops_part_way_falls_back_and_leaves_no_half_mission():
    before = big_mission("ardupilot", 4)
    mission = big_mission("ardupilot", 40)
    with running_sim(ardupilot()) as (sim, url), vehicle_link(url) as link:
        assert ops.upload(link, before, [MISSION], method="mission")[0].ok
        sim.server.faults.stall_at = 20  # the vehicle stops answering FTP at the write that reaches item 20
        (r,) = ops.upload(link, mission, [MISSION], method="ftp", timing=QUICK)
        assert not r.ok and r.failure is Failure.TIMEOUT and r.method == "ftp"
        assert "keeps its previous mission" in r.error
        assert compare(before.items(MISSION), sim.store.items(MISSION), "ardupilot") is None
        sim.ftp.stalled = False
        sim.server.faults.stall_at = 20
        (r,) = ops.upload(link, mission, [MISSION], timing=QUICK)
        assert r.ok and r.method == "mission" and "sent with the mission protocol: the FTP upload" in r.notes[0]
        assert compare(mission.items(MISSION), sim.store.items(MISSION), "ardupilot") is None


def test_a_file_the_vehicle_cannot_load_whole_falls_back_to_the_mission_protocol_which_names_the_item():
    with running_sim(ardupilot(transfer=TransferFaults(reject={6: MAV.MAV_MISSION_INVALID_PARAM7}))) as (sim, url), \
            vehicle_link(url) as link:
        (r,) = ops.upload(link, big_mission("ardupilot", 12), [MISSION])
        assert not r.ok and r.failure is Failure.REFUSED and r.method == "mission" and r.at_item == 6
        assert "MAV_MISSION_INVALID_PARAM7" in r.error and "partial mission" in r.error
        assert sim.ftp.log[-1] == "cut at item 6: it does not load"
        (r,) = ops.upload(link, big_mission("ardupilot", 12), [MISSION], on_fail="clear")
        assert "was cleared (--on-fail clear)" in r.error and sim.store.lists[MISSION] == []


def test_a_vehicle_that_stores_something_else_is_never_a_success():
    with running_sim(ardupilot(transfer=TransferFaults(corrupt_at=3))) as (sim, url), vehicle_link(url) as link:
        for method in ("ftp", "auto"):
            (r,) = ops.upload(link, big_mission("ardupilot", 8), [MISSION], method=method)
            assert not r.ok and r.failure is Failure.MISMATCH and "item 3 of 9: latitude" in r.error


def test_a_lost_close_acknowledgement_is_settled_by_the_read_back(monkeypatch):
    from mavplan.mavlink import ftp
    from mavplan.mavlink.sim.ftp_server import FtpServer

    real = FtpServer._dispatch

    def no_close_ack(self, request, now):
        replies = real(self, request, now)
        return None if request.opcode == ftp.TERMINATE_SESSION and self.uploads else replies

    monkeypatch.setattr(FtpServer, "_dispatch", no_close_ack)
    mission = big_mission("ardupilot", 10)
    with running_sim(ardupilot()) as (sim, url), vehicle_link(url) as link:
        (r,) = ops.upload(link, mission, [MISSION], method="ftp", timing=QUICK)
        assert r.ok and r.unacknowledged and any("did not acknowledge closing" in n for n in r.notes)
        assert compare(mission.items(MISSION), sim.store.items(MISSION), "ardupilot") is None


@pytest.mark.parametrize("method", ["auto", "mission"])
def test_verified_uploads_over_a_lossy_radio(method):
    """ArduPilot at speedup 10 (its re-requests every 0.1 s) behind a radio that loses 10 % each way."""
    radio = RadioLink(latency_ms=20, baud=57600, loss=0.1)
    mission = big_mission("ardupilot", 40)
    with running_sim(ardupilot(radio=radio, seed=3, speedup=10)) as (sim, url), vehicle_link(url) as link:
        (r,) = ops.upload(link, mission, [MISSION], method=method)
        assert r.ok, r.error
        assert r.method == ("ftp" if method == "auto" else "mission") and r.retries > 0
        assert compare(mission.items(MISSION), sim.store.items(MISSION), "ardupilot") is None


def test_the_command_line_takes_method_and_reports_it(tmp_path):
    from mavplan.formats.render import render

    plan = tmp_path / "paper.plan"
    plan.write_text(render("plan", paper_mission("ardupilot")))
    s = SimProcess("--autopilot", "ardupilot")
    try:
        r = mavplan("upload", plan, "--connect", s.url, "--json", "--method", "ftp")
        assert r.returncode == 0, r.stderr
        lines = [json.loads(x) for x in r.stdout.splitlines()]
        # ArduPilot takes fence and rally only by the mission protocol; all three are read back by FTP
        assert [(x["type"], x["method"], x["verify_method"]) for x in lines] == [
            ("mission", "ftp", "ftp"), ("fence", "mission", "ftp"), ("rally", "mission", "ftp")]
        r = mavplan("verify", plan, "--connect", s.url, "--json", "--method", "mission")
        assert r.returncode == 0 and all(json.loads(x)["method"] == "mission" for x in r.stdout.splitlines())
        other = tmp_path / "other.plan"
        other.write_text(render("plan", paper_mission("ardupilot", 1)))
        r = mavplan("verify", other, "--connect", s.url)
        assert r.returncode == 6 and "verify mismatch at mission item" in one_error_line(r.stderr)
        r = mavplan("download", "-o", tmp_path / "held.plan", "--connect", s.url, "--method", "bogus")
        assert r.returncode == 2 and "invalid choice" in r.stderr
    finally:
        s.stop()
    p = SimProcess("--autopilot", "px4")
    try:
        r = mavplan("download", "-o", tmp_path / "held.plan", "--connect", p.url, "--method", "ftp")
        assert r.returncode == 5 and "no @MISSION files" in one_error_line(r.stderr)
    finally:
        p.stop()
