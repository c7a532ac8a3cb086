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


def dataflash_track(path: Path) -> list[Sample]:
    """POS messages (the EKF's position: TimeUS, Lat, Lng, Alt, RelHomeAlt)."""
    from pymavlink import DFReader

    try:
        log = DFReader.DFReader_binary(str(path), zero_time_base=False)
    except Exception as exc:  # noqa: BLE001 - DFReader raises whatever a broken file makes it
        raise LogError(f"{path}: not a readable dataflash log ({exc.__class__.__name__}: {exc})") from None
    out = []
    while True:
        m = log.recv_match(type="POS")
        if m is None:
            break
        out.append(Sample(m.TimeUS / 1e6, float(m.Lat), float(m.Lng), float(m.Alt), float(m.RelHomeAlt)))
    if not out:
        raise LogError(f"{path}: the log has no POS messages")
    return out


def ulog_track(path: Path) -> list[Sample]:
    """vehicle_global_position (lat, lon, alt AMSL); altitude above the first sample, on the ground."""
    try:
        from pyulog import ULog
    except ImportError:
        raise LogError("reading PX4 logs needs pyulog (pip install pyulog)") from None
    try:
        ulog = ULog(str(path), ["vehicle_global_position"])
    except Exception as exc:  # noqa: BLE001
        raise LogError(f"{path}: not a readable ULog ({exc.__class__.__name__}: {exc})") from None
    data = next((d for d in ulog.data_list if d.name == "vehicle_global_position"), None)
    if data is None or len(data.data["timestamp"]) == 0:
        raise LogError(f"{path}: the log has no vehicle_global_position")
    d = data.data
    ground = float(d["alt"][0])
    return [Sample(float(t) / 1e6, float(la), float(lo), float(a), float(a) - ground)
            for t, la, lo, a in zip(d["timestamp"], d["lat"], d["lon"], d["alt"])]


__all__ = ["read_track", "newest_log", "dataflash_track", "ulog_track", "LogError"]
