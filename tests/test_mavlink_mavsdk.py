"""mavplan against MAVSDK's own implementations, so that the protocol is not only tested against
itself: MAVSDK's mission server as the vehicle for mavplan's uploader, and MAVSDK's client as
the ground station for `mavplan sim`. MAVSDK runs in subprocesses (tests/peers/) with hard
time-outs: its C library can hang."""

from __future__ import annotations

import json
import math
import selectors
import subprocess
import sys
from pathlib import Path

import pytest

from mavplan.mavlink import operations as ops
from mavplan.dialect import MAV
from mavplan.mavlink.sim import SimConfig
from mavplan.mission.model import FENCE, MISSION, RALLY, Mission, MissionItem

from mavlink_helpers import free_udp_port, paper_mission, running_sim, vehicle_link

PEERS = Path(__file__).resolve().parent / "peers"
FIELDS = ("seq", "frame", "command", "current", "autocontinue", "param1", "param2", "param3", "param4",
          "x", "y", "z", "mission_type")
ANSWER_TIMEOUT_S = 20.0


class Peer:
    """A MAVSDK peer script; JSON lines in and out."""

    def __init__(self, script: str, *args):
        self.proc = subprocess.Popen([sys.executable, str(PEERS / script), *map(str, args)], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        self.sel = selectors.DefaultSelector()
        self.sel.register(self.proc.stdout, selectors.EVENT_READ)
        try:
            hello = self.read()
        except AssertionError as exc:
            self.close()
            pytest.skip(f"MAVSDK cannot run here: {exc}")
        if not hello.get("ready"):
            self.close()
            pytest.skip(f"MAVSDK cannot run here: {hello}")

    def read(self) -> dict:
        if not self.sel.select(ANSWER_TIMEOUT_S):
            raise AssertionError(f"no answer from MAVSDK within {ANSWER_TIMEOUT_S:g} s")
        line = self.proc.stdout.readline()
        assert line, "the MAVSDK peer exited"
        return json.loads(line)

    def ask(self, **req) -> dict:
        self.proc.stdin.write(json.dumps(req) + "\n")
        self.proc.stdin.flush()
        return self.read()

    def close(self) -> None:
        self.sel.close()
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(timeout=10)


def rows(items: list[MissionItem]) -> list[list]:
    return [[it.seq, it.frame, it.command, it.current, it.autocontinue, it.param1, it.param2, it.param3, it.param4,
             it.x_int, it.y_int, it.z, it.mission_type] for it in items]


def same_row(a: list, b: list) -> bool:
    for x, y in zip(a, b):
        if isinstance(x, float) and math.isnan(x):
            if not (isinstance(y, float) and math.isnan(y)):
                return False
        elif abs(float(x) - float(y)) > 1e-6 * max(1.0, abs(float(x))):
            return False
    return len(a) == len(b)


def from_row(r: list) -> MissionItem:
    frame = r[1]
    scale = 1e7 if frame != MAV.MAV_FRAME_MISSION else 1.0
    return MissionItem(seq=r[0], frame=frame, command=r[2], current=r[3], autocontinue=r[4], param1=r[5],
                       param2=r[6], param3=r[7], param4=r[8], x=r[9] / scale, y=r[10] / scale, z=r[11],
                       mission_type=r[12])


@pytest.fixture
def mavsdk_vehicle():
    port = free_udp_port()
    peer = Peer("mavsdk_vehicle.py", port)
    yield peer, f"udpout:127.0.0.1:{port}"
    peer.close()


def test_mavsdk_mission_server_receives_exactly_the_items_mavplan_sends(mavsdk_vehicle):
    peer, url = mavsdk_vehicle
    mission = paper_mission("px4")  # MAVSDK's server keeps seq 0 as an item, like PX4
    with vehicle_link(url) as link:
        assert link.vehicle.flavour == "generic"
        results = ops.upload(link, mission)
        assert [r.ok for r in results] == [True] * 3, [r.error for r in results]
        incoming = peer.read()
        assert incoming["incoming"] == "SUCCESS"
        got, sent = incoming["items"], rows(mission.mission)
        assert len(got) == len(sent) and all(same_row(s, g) for s, g in zip(sent, got)), (sent, got)
        # fence and rally went up too; MAVSDK serves them back as stored
        held, downs = ops.download(link, [FENCE, RALLY])
    assert all(d.ok for d in downs)
    assert [rows([it])[0] for it in held.fence] == rows(mission.fence)
    assert len(held.rally) == 2 and all(same_row(s, g) for s, g in zip(rows(mission.rally), rows(held.rally)))


def test_mavsdk_mission_server_survives_uploads_of_empty_lists(mavsdk_vehicle):
    """MAVSDK's server hangs after a MISSION_COUNT of 0; mavplan clears instead and the next upload works."""
    peer, url = mavsdk_vehicle
    mission = paper_mission("px4")
    empty_rally = Mission.assemble("px4", mission.home, mission.planned_items(), mission.fence, [])
    with vehicle_link(url) as link:
        first = ops.upload(link, empty_rally)
        assert [r.ok for r in first] == [True] * 3 and first[2].items == 0
        peer.read()  # the mission
        again = ops.upload(link, mission, [MISSION])
        assert again[0].ok
        assert peer.read()["incoming"] == "SUCCESS"


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_mavsdk_client_uploads_to_the_sim_which_stores_exactly_what_it_sent(autopilot):
    mission = Mission.assemble(autopilot, paper_mission(autopilot).home, [
        MissionItem(0, MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, MAV.MAV_CMD_NAV_TAKEOFF, x=-35.3632, y=149.1652, z=20),
        *[MissionItem(0, MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, MAV.MAV_CMD_NAV_WAYPOINT, x=-35.3632 + i * 1e-5,
                      y=149.1652 + i * 2e-5, z=20 + i) for i in range(1, 30)]])
    sent = mission.mission
    fence = paper_mission(autopilot).fence
    rally = [it.replace(z=30.0) for it in paper_mission(autopilot).rally]
    with running_sim(SimConfig(autopilot=autopilot, boot_not_ready_s=0)) as (sim, url):
        port = int(url.rsplit(":", 1)[1])
        peer = Peer("mavsdk_gcs.py", f"udpout://127.0.0.1:{port}")
        try:
            for kind, items in (("mission", sent), ("fence", fence), ("rally", rally)):
                answer = peer.ask(op="upload", type=kind, items=rows(items))
                assert answer["result"] == "SUCCESS", (kind, answer)
            for mtype, items in ((MISSION, sent), (FENCE, fence), (RALLY, rally)):
                stored = sim.store.lists[mtype]
                first = 1 if (autopilot == "ardupilot" and mtype == MISSION) else 0  # seq 0 is home there
                assert len(stored) == len(items)
                for s, it in zip(stored[first:], items[first:]):
                    assert (s.command, s.x_int, s.y_int, s.z, s.mission_type) == \
                        (it.command, it.x_int, it.y_int, it.z, it.mission_type), (s, it)
            down = peer.ask(op="download", type="mission")
            assert down["result"] == "SUCCESS" and len(down["items"]) == len(sent)
            for i, (row, it) in enumerate(zip(down["items"], sent)):
                if i == 0 and autopilot == "ardupilot":
                    continue
                assert (row[2], row[9], row[10], row[11]) == (it.command, it.x_int, it.y_int, it.z)
        finally:
            peer.close()
