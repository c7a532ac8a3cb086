"""ArduPlane SITL for the plane benchmarks: start one, fly hand-made missions on it, and read
its dataflash log. Used by calibrate_plane.py (what ArduPlane's guidance really flies) and
check_plane_flights.py (the bars, read from the log on their own).

The SITL launcher is $MAVPLAN_SITL (default /work/shared/sitl/run-sitl); each script takes
its own instance number (ports 5760 + 10 I).
"""

from __future__ import annotations

import math
import os
import shutil
import signal
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

DEFAULT_LAUNCHER = "/work/shared/sitl/run-sitl"


@dataclass
class Sitl:
    process: subprocess.Popen
    workdir: Path
    instance: int

    @property
    def url(self) -> str:
        return f"tcp:127.0.0.1:{5760 + 10 * self.instance}"

    @property
    def logs(self) -> Path:
        return self.workdir / "logs"

    def stop(self) -> None:
        """SIGTERM, then SIGKILL after a grace period (a landed ArduPlane may ignore SIGTERM)."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout=5)


def sitl_arguments(ap, instance: int) -> None:
    """--instance and --speedup, as every plane script takes them."""
    ap.add_argument("--instance", type=int, default=instance, help=f"SITL instance (ports 5760 + 10 I; default {instance})")
    ap.add_argument("--speedup", type=float, default=10.0, help="SITL speedup (default 10)")


def output_arguments(ap) -> None:
    """--json FILE (write the figures) and --table FILE (print the tables of an earlier --json)."""
    ap.add_argument("--json", default=None, metavar="FILE", help="write the figures as JSON")
    ap.add_argument("--table", default=None, metavar="FILE", help="print the tables of an earlier run's --json and stop")


def print_table(args, table) -> bool:
    """With --table, print the tables of that file; whether it did."""
    import json

    if not args.table:
        return False
    print(table(json.loads(Path(args.table).read_text())))
    return True


def start_sitl(workdir: str | Path, instance: int, speedup: float = 10, home: str | None = None,
               vehicle: str = "plane", sysid: int | None = None) -> Sitl:
    launcher = os.environ.get("MAVPLAN_SITL", DEFAULT_LAUNCHER)
    workdir = Path(workdir)
    shutil.rmtree(workdir, ignore_errors=True)
    workdir.mkdir(parents=True)
    args = [launcher, vehicle, str(workdir), "--speedup", f"{speedup:g}", "--instance", str(instance), "--wipe"]
    if home:
        args += ["--home", home]
    if sysid is not None:
        args += ["--sysid", str(sysid)]
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    time.sleep(0.3)
    if proc.poll() is not None:
        raise RuntimeError(f"SITL exited at start: {' '.join(args)}")
    return Sitl(proc, workdir, instance)


# ---------------------------------------------------------------- the dataflash log
@dataclass
class LogTrack:
    """POS samples of a dataflash log: time (s since boot), lat, lon, altitude above home."""

    t: np.ndarray
    lat: np.ndarray
    lon: np.ndarray
    alt: np.ndarray
    arms: list[tuple[float, bool]]  # (time, armed) from the ARM messages
    texts: list[tuple[float, str]]  # MSG
    aspd: tuple[np.ndarray, np.ndarray]  # (time, airspeed) from CTUN / ARSP
    roll: tuple[np.ndarray, np.ndarray]  # (time, roll degrees) from ATT

    def between(self, t0: float, t1: float) -> "LogTrack":
        k = (self.t >= t0) & (self.t <= t1)
        return LogTrack(self.t[k], self.lat[k], self.lon[k], self.alt[k], self.arms, self.texts, self.aspd, self.roll)


def newest_bin(logs: Path) -> Path:
    return max(Path(logs).glob("*.BIN"), key=lambda p: p.stat().st_mtime)


def read_log(path: Path) -> LogTrack:
    """POS, ARM, MSG, ARSP and ATT of a dataflash log (pymavlink's DFReader)."""
    from pymavlink import DFReader

    log = DFReader.DFReader_binary(str(path), zero_time_base=False)
    t, lat, lon, alt = [], [], [], []
    arms, texts, at, av, rt, rv = [], [], [], [], [], []
    while True:
        m = log.recv_match(type=["POS", "ARM", "MSG", "ARSP", "ATT"])
        if m is None:
            break
        kind = m.get_type()
        ts = m.TimeUS / 1e6
        if kind == "POS":
            t.append(ts)
            lat.append(m.Lat)
            lon.append(m.Lng)
            alt.append(m.RelHomeAlt)
        elif kind == "ARM":
            arms.append((ts, bool(m.ArmState)))
        elif kind == "MSG":
            texts.append((ts, m.Message))
        elif kind == "ARSP":
            at.append(ts)
            av.append(m.Airspeed)
        elif kind == "ATT":
            rt.append(ts)
            rv.append(m.Roll)
    return LogTrack(np.array(t), np.array(lat), np.array(lon), np.array(alt), arms, texts,
                    (np.array(at), np.array(av)), (np.array(rt), np.array(rv)))


def flights(track: LogTrack) -> list[tuple[float, float]]:
    """(armed, disarmed) time pairs; a flight still armed at the end of the log ends there. A log
    that begins with a disarm began at the arming (LOG_DISARMED 0: ArduPilot starts its log when
    it arms, and the ARM message of that arming is not in it)."""
    out, start = [], None
    if track.arms and not track.arms[0][1] and len(track.t):
        start = float(track.t[0])
    for ts, armed in track.arms:
        if armed and start is None:
            start = ts
        elif not armed and start is not None:
            out.append((start, ts))
            start = None
    if start is not None:
        out.append((start, float(track.t[-1]) if len(track.t) else start))
    return out


# ---------------------------------------------------------------- geometry of a flown track
def circle_fit(xy: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares circle through points (Kasa): centre, radius."""
    x, y = xy[:, 0], xy[:, 1]
    a = np.c_[2 * x, 2 * y, np.ones(len(x))]
    b = x ** 2 + y ** 2
    (cx, cy, c), *_ = np.linalg.lstsq(a, b, rcond=None)
    return np.array([cx, cy]), float(math.sqrt(c + cx ** 2 + cy ** 2))


def headings(xy: np.ndarray) -> np.ndarray:
    d = np.diff(xy, axis=0)
    return np.unwrap(np.arctan2(d[:, 1], d[:, 0]))


# ---------------------------------------------------------------- flying hand-made missions
class Plane:
    """A connected ArduPlane: telemetry, parameters, missions in local metres round ``origin``
    (where it stood when connected), arming in AUTO."""

    def __init__(self, url: str, ready_timeout: float = 120.0):
        from mavplan.fly.runner import ARDUPILOT_STREAMS, STREAMS, wait_ready
        from mavplan.mavlink import link as links
        from mavplan.mavlink.control import Commander
        from mavplan.mavlink.link import connect

        links.LOST_FLOOR_S = 5.0  # a shared machine under load stalls the SITL for seconds
        self.link = connect(url, timeout=20)
        self.link.wait_vehicle(timeout=30)
        self.cmd = Commander(self.link, "ardupilot", plane=True)
        self.cmd.request_streams({**STREAMS, **ARDUPILOT_STREAMS, 30: 10, 74: 4})  # + ATTITUDE, VFR_HUD
        self.yaw_deg: float | None = None
        self.link.observers.append(self._attitude)
        wait_ready(self.cmd, ready_timeout, lambda s: None)
        self.t = self.cmd.telemetry

    def _attitude(self, msg, now) -> None:
        if msg.get_type() == "ATTITUDE":
            self.yaw_deg = math.degrees(msg.yaw) % 360.0

    def close(self) -> None:
        self.link.close()

    def params(self, names) -> dict[str, float]:
        from mavplan.fly.params import read_params

        return read_params(self.cmd, names)

    def set(self, name: str, value: float) -> None:
        self.cmd.set_param(name, float(value))

    def frame(self):
        from mavplan.frame import GeoPoint, LocalFrame

        p = self.t.position
        return LocalFrame(GeoPoint(p.lat, p.lon, p.alt_amsl))

    def heading(self) -> float:
        """Degrees (0 north, clockwise), from ATTITUDE yaw."""
        self.cmd.pump(0.2)
        return self.yaw_deg if self.yaw_deg is not None else 0.0

    def upload(self, frame, items: list) -> None:
        """``items``: mavplan MissionItems whose x, y are local metres in ``frame``."""
        from mavplan.frame import GeoPoint
        from mavplan.mavlink import operations as ops
        from mavplan.mission.model import MISSION, Mission, is_global

        out = []
        for it in items:
            if is_global(it.frame):
                lat, lon = frame.to_geodetic(np.array([it.x, it.y]))
                it = it.replace(x=float(lat), y=float(lon))
            out.append(it)
        o = frame.origin
        mission = Mission.assemble("ardupilot", GeoPoint(o.lat, o.lon, o.alt), out)
        res = ops.upload(self.link, mission, types=[MISSION])
        if not all(r.ok for r in res):
            raise RuntimeError(f"upload failed: {[r.error for r in res]}")

    def fly(self, until, timeout_s: float) -> float:
        """AUTO, arm, and follow until ``until(telemetry)`` is true; returns the arming time."""
        from mavplan.dialect import MAV

        self.t.reached.clear()
        self.t.passed.clear()
        # after a landing ArduPlane stays "in landing sequence" and will not arm: start again
        self.cmd.command(MAV.MAV_CMD_DO_SET_MISSION_CURRENT, 1.0, 1.0)
        self.cmd.set_mode("AUTO")
        self.cmd.arm()
        armed_at = self.t.vehicle_time()
        self.t.recording = True
        while True:
            self.cmd.pump(0.05)
            if until(self.t):
                return armed_at
            if self.t.vehicle_time() - armed_at > timeout_s:
                raise RuntimeError(f"flight timed out at item {self.t.mission_current}")

    def wait_disarmed(self, timeout_s: float = 120.0) -> None:
        start = self.t.vehicle_time()
        while self.t.armed and self.t.vehicle_time() - start < timeout_s:
            self.cmd.pump(0.05)

    def jump(self, seq: int) -> None:
        from mavplan.dialect import MAV

        self.cmd.command(MAV.MAV_CMD_DO_SET_MISSION_CURRENT, float(seq), 0.0)


def wp(x: float, y: float, alt: float, accept: float = 0.0):
    from mavplan.dialect import MAV
    from mavplan.mission.model import MissionItem

    return MissionItem(0, MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV.MAV_CMD_NAV_WAYPOINT, param2=accept,
                       param4=math.nan, x=x, y=y, z=alt)


def takeoff(alt: float, pitch: float = 15.0):
    from mavplan.dialect import MAV
    from mavplan.mission.model import MissionItem

    return MissionItem(0, MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV.MAV_CMD_NAV_TAKEOFF, param1=pitch,
                       param4=math.nan, z=alt)


def speed(v: float):
    from mavplan.mission.flight_items import speed_item

    return speed_item("plane", v)


def loiter_unlim(x: float, y: float, alt: float, radius: float):
    from mavplan.dialect import MAV
    from mavplan.mission.model import MissionItem

    return MissionItem(0, MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV.MAV_CMD_NAV_LOITER_UNLIM, param3=radius,
                       param4=math.nan, x=x, y=y, z=alt)


def land(x: float, y: float):
    from mavplan.dialect import MAV
    from mavplan.mission.model import MissionItem

    return MissionItem(0, MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV.MAV_CMD_NAV_LAND, param4=math.nan, x=x, y=y, z=0.0)
