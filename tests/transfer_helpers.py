"""The vehicle's side of the mission protocol, message by message, for the machines' tests."""

from __future__ import annotations

from mavplan.dialect import MAV, message
from mavplan.mavlink.transfer import Timing, Upload
from mavplan.mission.model import MISSION, MissionItem

V = (1, 1)  # the vehicle
GCS = 255


def items(n: int, mission_type: int = MISSION) -> list[MissionItem]:
    return [MissionItem(seq=i, frame=MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT, command=MAV.MAV_CMD_NAV_WAYPOINT,
                        current=int(i == 0), x=-35.0 + i * 1e-4, y=149.0, z=20.0, mission_type=mission_type)
            for i in range(n)]


def req(seq: int, float_request: bool = False, mission_type: int = MISSION, src=V):
    return message("MISSION_REQUEST" if float_request else "MISSION_REQUEST_INT", src=src, target_system=GCS,
                   target_component=190, seq=seq, mission_type=mission_type)


def ack(code: int = MAV.MAV_MISSION_ACCEPTED, mission_type: int = MISSION, src=V):
    return message("MISSION_ACK", src=src, target_system=GCS, target_component=190, type=code,
                   mission_type=mission_type)


def text(s: str, src=V):
    return message("STATUSTEXT", src=src, severity=4, text=s.encode())


def kinds(msgs) -> list[str]:
    return [m.get_type() for m in msgs]


def upload(n: int = 3, timing: Timing = Timing(), seen_at: float | None = -100.0, **kw) -> Upload:
    u = Upload(items(n), MISSION, V, timing, vehicle_seen_at=seen_at, **kw)
    u.own_system = GCS
    return u


def run_upload(u: Upload, t: float = 0.0) -> float:
    """The vehicle asks for every item in turn and acknowledges; returns the time at the end."""
    for seq in range(u.count):
        t += 0.001
        out = u.handle(req(seq), t)
        assert kinds(out) == ["MISSION_ITEM_INT"] and out[0].seq == seq
    t += 0.001
    assert u.handle(ack(), t) == []
    return t


def all_items_sent(u: Upload, t: float = 0.0) -> float:
    u.start(t)
    for seq in range(u.count):
        t += 0.001
        assert kinds(u.handle(req(seq), t)) == ["MISSION_ITEM_INT"]
    return t
