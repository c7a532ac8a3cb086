"""Tracks from the autopilots' own logs: ArduPilot dataflash (.BIN, pymavlink's DFReader) and
PX4 ULog (.ulg, pyulog). The report can prove clearance on what the autopilot itself recorded
rather than only on the telemetry mavplan received."""

from __future__ import annotations

from pathlib import Path

from mavplan.errors import MavplanError
from mavplan.mavlink.control import Sample


class LogError(MavplanError):
    """A flight log that cannot be read (exit code 2)."""


def newest_log(path: str | Path) -> Path:
    """``path`` itself, or the newest .BIN / .ulg file under it (SITL's logs/ folder)."""
    p = Path(path)
    if p.is_file():
        return p
    if not p.is_dir():
        raise LogError(f"--log {path}: no such file or directory")
    logs = [f for f in p.rglob("*") if f.suffix.lower() in (".bin", ".ulg") and f.is_file()]
    if not logs:
        raise LogError(f"--log {path}: no .BIN or .ulg log in it")
    return max(logs, key=lambda f: f.stat().st_mtime)


def read_track(path: str | Path) -> list[Sample]:
    p = newest_log(path)
    if p.suffix.lower() == ".bin":
        return dataflash_track(p)
    return ulog_track(p)


def read_truth(path: str | Path) -> tuple[list[Sample], str] | None:
    """Where the simulator put the vehicle, from a SITL log: ArduPilot's SIM messages, PX4 SIH's
    vehicle_global_position_groundtruth; with the name of its source. None for a log without
    (a real flight's). The autopilot's own track is its estimate, which errs by tens of cm."""
    p = newest_log(path)
    if p.suffix.lower() == ".bin":
        samples = _dataflash_samples(p, "SIM", lambda m: (m.Lat, m.Lng, m.Alt, None))
        return (samples, "SIM") if samples else None
    try:
        samples = _ulog_samples(p, GROUNDTRUTH_TOPIC)
    except LogError:
        return None
    return samples, GROUNDTRUTH_TOPIC


def dataflash_track(path: Path) -> list[Sample]:
    """POS messages (the EKF's position: TimeUS, Lat, Lng, Alt, RelHomeAlt)."""
    out = _dataflash_samples(path, "POS", lambda m: (m.Lat, m.Lng, m.Alt, m.RelHomeAlt))
    if not out:
        raise LogError(f"{path}: the log has no POS messages")
    return out


def _dataflash_samples(path: Path, kind: str, fields) -> list[Sample]:
    """Every ``kind`` message as a Sample; ``fields``: message -> (lat, lon, alt AMSL, alt above
    home, or None for above the first sample)."""
    from pymavlink import DFReader

    try:
        log = DFReader.DFReader_binary(str(path), zero_time_base=False)
    except Exception as exc:  # noqa: BLE001 - DFReader raises whatever a broken file makes it
        raise LogError(f"{path}: not a readable dataflash log ({exc.__class__.__name__}: {exc})") from None
    out: list[Sample] = []
    ground = None
    while True:
        m = log.recv_match(type=kind)
        if m is None:
            break
        lat, lon, alt, rel = (float(v) if v is not None else None for v in fields(m))
        ground = alt if ground is None else ground
        out.append(Sample(m.TimeUS / 1e6, lat, lon, alt, rel if rel is not None else alt - ground))
    return out


def camera_commands(path: str | Path) -> list[tuple[float, int, float]] | None:
    """(time, mission seq, distance) of every DO_SET_CAM_TRIGG_DIST the autopilot ran, from an
    ArduPilot dataflash log's MISE messages (each mission command as it starts; CMD is the mission as
    uploaded); None
    for a log without them (PX4's ULog: the telemetry's times are used instead)."""
    from pymavlink import DFReader

    p = newest_log(path)
    if p.suffix.lower() != ".bin":
        return None
    try:
        log = DFReader.DFReader_binary(str(p), zero_time_base=False)
    except Exception as exc:  # noqa: BLE001
        raise LogError(f"{p}: not a readable dataflash log ({exc.__class__.__name__}: {exc})") from None
    out = []
    while True:
        m = log.recv_match(type="MISE")
        if m is None:
            break
        if int(m.CId) == CAM_TRIGG_DIST:
            out.append((m.TimeUS / 1e6, int(m.CNum), float(m.Prm1)))
    return out


CAM_TRIGG_DIST = 206  # MAV_CMD_DO_SET_CAM_TRIGG_DIST
GROUNDTRUTH_TOPIC = "vehicle_global_position_groundtruth"


def ulog_track(path: Path) -> list[Sample]:
    """vehicle_global_position (lat, lon, alt AMSL); altitude above the first sample, on the ground."""
    return _ulog_samples(path, "vehicle_global_position")


def _ulog_samples(path: Path, topic: str) -> list[Sample]:
    try:
        from pyulog import ULog
    except ImportError:
        raise LogError("reading PX4 logs needs pyulog (pip install pyulog)") from None
    try:
        ulog = ULog(str(path), [topic])
    except Exception as exc:  # noqa: BLE001
        raise LogError(f"{path}: not a readable ULog ({exc.__class__.__name__}: {exc})") from None
    data = next((d for d in ulog.data_list if d.name == topic), None)
    if data is None or len(data.data["timestamp"]) == 0:
        raise LogError(f"{path}: the log has no {topic}")
    d = data.data
    ground = float(d["alt"][0])
    return [Sample(float(t) / 1e6, float(la), float(lo), float(a), float(a) - ground)
            for t, la, lo, a in zip(d["timestamp"], d["lat"], d["lon"], d["alt"])]


__all__ = ["read_track", "read_truth", "newest_log", "dataflash_track", "ulog_track", "camera_commands", "LogError"]
