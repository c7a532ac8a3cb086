"""`mavplan upload`, `download`, `clear` and `sim` as a user runs them: sockets, exit codes, one
JSON object per transfer, one-line errors. The vehicle is `mavplan sim` in a process of its own;
the commands run through mavplan.cli.main in the test's process (one of them as a program)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from mavplan.formats.qgc_plan import read_plan
from mavplan.formats.waypoints import read_waypoints

from cli_run import mavplan, mavplan_process
from mavlink_helpers import free_udp_port, one_error_line, sim_processes

MISSIONS = Path(__file__).resolve().parent.parent / "missions"
KEY = "00112233445566778899aabbccddeeff00112233445566778899aabbccddeeff"
JSON_KEYS = {"ok", "type", "items", "upload_s", "verify_s", "retries", "error"}


@pytest.fixture
def sim():
    with sim_processes() as start:
        yield start


def test_upload_with_no_file_sends_the_built_in_scenario(sim):
    s = sim()
    r = mavplan_process("upload", "--connect", s.url, "--json")
    assert r.returncode == 0, r.stderr
    assert [json.loads(line)["type"] for line in r.stdout.splitlines()] == ["mission", "fence", "rally"]
    assert "from <builtin>/paper.yaml" in r.stderr and "fence: FENCE_MARGIN is 2 m, within" in r.stderr


def test_a_plan_whose_fence_keeps_less_than_fence_margin_is_warned_and_set_on_request(sim, tmp_path):
    """The .plan records its fence margin; ArduPilot's FENCE_MARGIN (2 m) is held to it."""
    import yaml

    doc = yaml.safe_load((MISSIONS / "paper.yaml").read_text())
    doc["vehicle"]["wingspan"] = 1.5
    (tmp_path / "narrow.yaml").write_text(yaml.safe_dump(doc))
    plan = tmp_path / "narrow.plan"
    r = mavplan("export", tmp_path / "narrow.yaml", "-o", plan)
    assert r.returncode == 0, r.stderr
    assert json.loads(plan.read_text())["geoFence"]["margin_m"] == pytest.approx(1.51)
    s = sim()
    r = mavplan("upload", plan, "--connect", s.url)
    assert r.returncode == 0 and "warning: FENCE_MARGIN is 2 m, more than the 1.51 m" in r.stderr, r.stderr
    r = mavplan("upload", plan, "--connect", s.url, "--set-params")
    assert r.returncode == 0 and "set FENCE_MARGIN = 1.51 (was 2)" in r.stderr, r.stderr
    r = mavplan("upload", plan, "--connect", s.url, "--type", "mission")
    assert r.returncode == 0 and "FENCE_MARGIN" not in r.stderr  # no fence sent: nothing to say
    px4 = sim("--autopilot", "px4")  # PX4 has no FENCE_MARGIN: nothing is read or said
    r = mavplan("upload", tmp_path / "narrow.yaml", "--connect", px4.url)
    assert r.returncode == 0 and "fence: 13 items uploaded" in r.stderr and "FENCE_MARGIN" not in r.stderr, r.stderr


def test_upload_a_scenario_prints_one_json_object_per_list_and_the_download_matches(sim, tmp_path):
    s = sim("--autopilot", "px4")
    r = mavplan("upload", MISSIONS / "paper.yaml", "--planner", "visibility", "--connect", s.url, "--json")
    assert r.returncode == 0, r.stderr
    lines = [json.loads(line) for line in r.stdout.splitlines()]
    assert [d["type"] for d in lines] == ["mission", "fence", "rally"]
    for d in lines:
        assert JSON_KEYS <= set(d) and d["ok"] is True and d["error"] is None
        assert d["upload_s"] > 0 and d["verify_s"] is not None and d["retries"] >= 0
    assert lines[0]["items"] > 5 and lines[1]["items"] == 13 and lines[2]["items"] == 0
    out = tmp_path / "down.plan"
    d = mavplan("download", "--connect", s.url, "-o", out)
    assert d.returncode == 0, d.stderr
    held = read_plan(out)
    assert held.autopilot == "px4" and len(held.mission) == lines[0]["items"] and len(held.fence) == 13
    # and the file uploads again as it is
    again = mavplan("upload", out, "--connect", s.url)
    assert again.returncode == 0, again.stderr


def test_upload_of_plan_waypoints_and_result_files(sim, tmp_path):
    s = sim()
    p = mavplan("plan", MISSIONS / "paper.yaml", "--planner", "visibility", "--out", tmp_path / "out", "--no-figures")
    assert p.returncode == 0, p.stderr
    for f in ("visibility_q2.plan", "visibility_q2.waypoints", "result.json"):
        r = mavplan("upload", tmp_path / "out" / f, "--connect", s.url, "--json")
        assert r.returncode == 0, (f, r.stderr)
        types = [json.loads(x)["type"] for x in r.stdout.splitlines()]
        assert types == (["mission"] if f.endswith(".waypoints") else ["mission", "fence", "rally"])
    w = mavplan("download", "--connect", s.url, "-o", tmp_path / "d.waypoints")
    assert w.returncode == 0, w.stderr
    assert len(read_waypoints(tmp_path / "d.waypoints").mission) > 3


def test_no_vehicle_is_exit_4_with_one_line(tmp_path):
    port = free_udp_port()
    r = mavplan("upload", MISSIONS / "paper.yaml", "--connect", f"udpout:127.0.0.1:{port}", "--wait", "1")
    assert r.returncode == 4
    assert "no heartbeat from an autopilot" in one_error_line(r.stderr) and r.stdout == ""


def test_a_refusal_is_exit_5_and_on_fail_clear_leaves_nothing_behind(sim, tmp_path):
    s = sim("--autopilot", "ardupilot", "--reject", "INVALID_PARAM7@4")
    r = mavplan("upload", MISSIONS / "paper.yaml", "--connect", s.url, "--json")
    assert r.returncode == 5
    line = one_error_line(r.stderr)
    assert "MAV_MISSION_INVALID_PARAM7" in line and "item 4" in line and "partial mission" in line
    first = json.loads(r.stdout.splitlines()[0])
    assert first["ok"] is False and first["result"] == "MAV_MISSION_INVALID_PARAM7" and first["exit_code"] == 5
    r = mavplan("upload", MISSIONS / "paper.yaml", "--connect", s.url, "--on-fail", "clear")
    assert r.returncode == 5 and "was cleared" in one_error_line(r.stderr)
    d = mavplan("download", "--connect", s.url, "-o", tmp_path / "d.plan", "--type", "mission")
    assert d.returncode == 0 and read_plan(tmp_path / "d.plan").planned_items() == []


def test_a_verify_mismatch_is_exit_6(sim):
    s = sim("--autopilot", "px4", "--corrupt-at", "3")
    r = mavplan("upload", MISSIONS / "paper.yaml", "--connect", s.url)
    assert r.returncode == 6 and "verify mismatch at mission item 3" in one_error_line(r.stderr)
    r = mavplan("upload", MISSIONS / "paper.yaml", "--connect", s.url, "--no-verify", "--type", "mission")
    assert r.returncode == 0, r.stderr


def test_a_stalled_upload_is_exit_4(sim):
    s = sim("--autopilot", "px4", "--stall-at", "2")
    r = mavplan("upload", MISSIONS / "paper.yaml", "--connect", s.url, "--timeout", "0.3", "--retries", "1")
    assert r.returncode == 4 and "timeout at mission item 2" in one_error_line(r.stderr)


def test_signing_on_the_command_line(sim, tmp_path):
    s = sim("--autopilot", "px4", "--signing-key", KEY)
    r = mavplan("upload", MISSIONS / "paper.yaml", "--connect", s.url, "--timeout", "0.3", "--retries", "1")
    assert r.returncode == 4 and "--signing-key" in one_error_line(r.stderr)
    key = tmp_path / "key"
    key.write_text(KEY + "\n")
    os.chmod(key, 0o644)
    r = mavplan("upload", MISSIONS / "paper.yaml", "--connect", s.url, "--signing-key", key)
    assert r.returncode == 2 and "can be read by others" in one_error_line(r.stderr) and "chmod 600" in r.stderr
    os.chmod(key, 0o600)
    r = mavplan("upload", MISSIONS / "paper.yaml", "--connect", s.url, "--signing-key", key)
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize("args, message", [
    (["upload", "nope.plan", "--connect", "udpout:127.0.0.1:9"], "file not found"),
    (["upload", "missions/paper.yaml", "--connect", "udpout:127.0.0.1:9", "--signing-key", "abc"], "64 hex digits"),
    (["upload", "missions/paper.yaml", "--connect", "udpout:127.0.0.1:9", "--allow-unsigned"], "--signing-key"),
    (["download", "--connect", "udpout:127.0.0.1:9", "-o", "x.kml"], ".plan or .waypoints"),
    (["download", "--connect", "udpout:127.0.0.1:9", "-o", "x.waypoints", "--type", "fence"], "only the mission"),
    (["upload", "missions/paper.yaml", "--connect", "bogus:xx"], "not a connection string pymavlink understands"),
    (["download", "--connect", "tcp:127.0.0.1:notaport", "-o", "x.plan"], "not a connection string"),
    (["sim", "--listen", "udpin:127.0.0.1:1", "--drop", "2"], "--drop: must be 0 to 1"),
    (["sim", "--listen", "udpin:127.0.0.1:1", "--reject", "BOGUS@1"], "unknown MAV_MISSION_RESULT"),
])
def test_input_errors_are_exit_2_before_any_connection(args, message):
    r = mavplan(*args)
    assert r.returncode == 2, r.stderr
    assert message in r.stderr and "Traceback" not in r.stderr


def test_a_mission_alone_needs_no_fence_that_fits(sim, tmp_path):
    """A fence that cannot keep its margin off the path stops an upload that sends it, and only that."""
    s = sim()
    both = mavplan("upload", MISSIONS / "paper.yaml", "--connect", s.url, "--fence-margin", "3", "--json")
    assert both.returncode == 2 and "fence margin of 3 m" in one_error_line(both.stderr) and both.stdout == ""
    alone = mavplan("upload", MISSIONS / "paper.yaml", "--connect", s.url, "--fence-margin", "3", "--type", "mission",
                    "--json")
    assert alone.returncode == 0, alone.stderr
    assert [json.loads(x)["type"] for x in alone.stdout.splitlines()] == ["mission"]


def test_waypoints_input_cannot_carry_a_fence(tmp_path):
    p = mavplan("plan", MISSIONS / "paper.yaml", "--query", "0", "--out", tmp_path, "--no-figures")
    assert p.returncode == 0
    r = mavplan("upload", tmp_path / "prm_q0.waypoints", "--connect", "udpout:127.0.0.1:9", "--type", "fence")
    assert r.returncode == 2 and "holds only the mission" in one_error_line(r.stderr)


def test_plan_for_px4_refused_by_an_ardupilot_vehicle(sim, tmp_path):
    from mavplan.formats.qgc_plan import write_plan
    from mavplan.mission.model import Mission

    s = sim("--autopilot", "ardupilot")
    p = mavplan("plan", MISSIONS / "paper.yaml", "--query", "0", "--out", tmp_path, "--no-figures")
    assert p.returncode == 0
    m = read_plan(tmp_path / "prm_q0.plan")
    px4 = Mission.assemble("px4", m.home, m.planned_items(), m.fence, m.rally)
    write_plan(px4, tmp_path / "px4.plan")
    r = mavplan("upload", tmp_path / "px4.plan", "--connect", s.url)
    assert r.returncode == 2 and "the plan is for PX4, but the vehicle is ArduPilot" in one_error_line(r.stderr)
