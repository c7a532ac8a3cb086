"""Real autopilots for the tests: ArduPilot SITL (and PX4 SITL) started from their launchers.

``MAVPLAN_SITL`` is the path of an ArduPilot SITL launcher that takes
``VEHICLE WORKDIR --speedup N --instance I --wipe [--home LAT,LON,ALT,YAW]`` (the one in
../shared/sitl/run-sitl does); ``MAVPLAN_SITL_URL`` names a SITL that is already running
instead. ``MAVPLAN_PX4_SITL`` is the path of run-px4-sitl. Where none is set, the tests that
need one skip and say why.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import shapely

from mavplan.scenario.model import CircleObstacle

SITL_ENV = "MAVPLAN_SITL"
SITL_URL_ENV = "MAVPLAN_SITL_URL"
PX4_ENV = "MAVPLAN_PX4_SITL"
NOT_SET = (f"{SITL_ENV} is not set: point it at an ArduPilot SITL launcher (../shared/sitl/run-sitl) "
           f"or set {SITL_URL_ENV} to a running SITL to run the ArduPilot SITL tests")


@dataclass
class RunningSitl:
    url: str
    process: subprocess.Popen | None
    workdir: Path | None
    speedup: float
    home: tuple[float, float, float] | None = None

    def stop(self) -> None:
        self.stop_process()
        if self.workdir is not None:
            shutil.rmtree(self.workdir, ignore_errors=True)

    def stop_process(self) -> None:
        """Stop the autopilot and keep its folder (its logs are read afterwards)."""
        if self.process is not None and self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout=10)


def _tcp_port_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def free_instance(base: int = 5760, first: int = 3, last: int = 60) -> int:
    """An ArduPilot SITL instance number whose ports (5760 + 10 I and the two after) are free."""
    start = first + os.getpid() % (last - first)
    for k in range(last - first):
        i = first + (start - first + k) % (last - first)
        if all(_tcp_port_free(base + 10 * i + d) for d in (0, 2, 3)):
            return i
    raise RuntimeError("no free SITL instance")


def start_ardupilot(vehicle: str = "copter", speedup: float = 10, home: str | None = None,
                    sysid: int | None = None) -> RunningSitl:
    """Launch (or find) an ArduPilot SITL (answering as system ``sysid``); skip the test when
    none is configured."""
    url = os.environ.get(SITL_URL_ENV)
    if url:
        return RunningSitl(url, None, None, speedup)
    launcher = os.environ.get(SITL_ENV)
    if not launcher:
        pytest.skip(NOT_SET)
    if not Path(launcher).exists():
        pytest.skip(f"{SITL_ENV}={launcher}: no such launcher")
    instance = free_instance()
    workdir = Path(tempfile.mkdtemp(prefix=f"mavplan-sitl-{vehicle}-"))
    args = [launcher, vehicle, str(workdir), "--speedup", f"{speedup:g}", "--instance", str(instance), "--wipe"]
    if home:
        args += ["--home", home]
    if sysid is not None:
        args += ["--sysid", str(sysid)]
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    port = 5760 + 10 * instance
    end = time.monotonic() + 20
    while time.monotonic() < end:
        if proc.poll() is not None:
            shutil.rmtree(workdir, ignore_errors=True)
            raise RuntimeError(f"SITL exited at start (code {proc.returncode}): {' '.join(args)}")
        if not _tcp_port_free(port):
            break
        time.sleep(0.05)
    return RunningSitl(f"tcp:127.0.0.1:{port}", proc, workdir, speedup)


_PX4_TREE: Path | None = None


def px4_launcher() -> Path:
    """The PX4 launcher to run, with its bin/ folder whole.

    The launcher's rcS calls the module commands (``px4-param``, ...) that PX4's build makes as
    symbolic links to ``px4``. A copy that lost them (plain 3-byte files, as in a folder copied
    without links) starts a PX4 that cannot set a parameter. Then the launcher, etc/ and
    overlay/ are copied to a private folder whose bin/ links every command to the real binary.
    """
    global _PX4_TREE
    launcher = os.environ.get(PX4_ENV)
    if not launcher:
        pytest.skip(f"{PX4_ENV} is not set: point it at run-px4-sitl (../shared/sitl/px4/run-px4-sitl) "
                    "to run the PX4 SITL tests")
    src = Path(launcher).resolve().parent
    if not (src / "bin" / "px4").exists():
        pytest.skip(f"{PX4_ENV}={launcher}: no bin/px4 beside it")
    probe = src / "bin" / "px4-param"
    if probe.is_symlink() or os.access(probe, os.X_OK):
        return Path(launcher)
    if _PX4_TREE is None:
        tree = Path(tempfile.mkdtemp(prefix="mavplan-px4-tree-"))
        for name in ("etc", "overlay"):
            shutil.copytree(src / name, tree / name, symlinks=True)
        shutil.copy2(src / Path(launcher).name, tree / Path(launcher).name)
        (tree / "bin").mkdir()
        (tree / "bin" / "px4").symlink_to(src / "bin" / "px4")
        shutil.copy2(src / "bin" / "px4-alias.sh", tree / "bin" / "px4-alias.sh")
        for cmd in (src / "bin").glob("px4-*"):
            if cmd.name != "px4-alias.sh":
                (tree / "bin" / cmd.name).symlink_to("px4")
        for path in tree.rglob("*"):
            if not path.is_symlink():
                path.chmod(path.stat().st_mode | 0o200)
        _PX4_TREE = tree
    return _PX4_TREE / Path(launcher).name


def free_px4_instance() -> int:
    """A PX4 instance number whose UDP ports (18570+I, 14580+I, 14540+I) are free; PX4 keeps its
    own lock per instance number in /tmp, so a busy one fails to start and the next is tried."""
    for i in list(range(5, 10)) + [1, 2, 3, 4]:
        ports = (18570 + i, 14580 + i, 14540 + i, 14280 + i, 13030 + i, 19450 + i)
        ok = True
        for port in ports:
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
                try:
                    s.bind(("127.0.0.1", port))
                except OSError:
                    ok = False
                    break
        if ok and not Path(f"/tmp/px4_lock-{i}").exists():
            return i
    raise RuntimeError("no free PX4 instance")


def start_px4(speedup: float = 10, home: str | None = None, ulog: bool = False) -> RunningSitl:
    """PX4 SITL (SIH quadrotor); the API link (udpin 14540+I) is the one to connect to."""
    launcher = px4_launcher()
    instance = free_px4_instance()
    workdir = Path(tempfile.mkdtemp(prefix="mavplan-px4-"))
    args = [str(launcher), str(workdir), "--instance", str(instance), "--speedup", f"{speedup:g}", "--wipe"]
    if not ulog:
        args.append("--no-ulog")
    if home:
        args += ["--home", home]
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    time.sleep(0.3)
    if proc.poll() is not None:
        shutil.rmtree(workdir, ignore_errors=True)
        raise RuntimeError(f"PX4 SITL exited at start (code {proc.returncode}): {' '.join(args)}")
    return RunningSitl(f"udpin:127.0.0.1:{14540 + instance}", proc, workdir, speedup)


# ---------------------------------------------------------------- for the flight tests
def fly(*args, timeout: float = 400) -> subprocess.CompletedProcess:
    """`mavplan fly ARGS` in a child process, as a user runs it."""
    return subprocess.run([sys.executable, "-m", "mavplan", "fly", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout)


def clearance_of(scenario, lat, lon) -> float:
    """The track's closest approach to any raw obstacle, computed here (shapely on the scenario
    file's own shapes), not by mavplan's report."""
    xy = np.asarray(scenario.frame.to_local(np.asarray(lat), np.asarray(lon)))
    line = shapely.LineString(xy)
    return min((line.distance(shapely.Point(o.center)) - o.radius) if isinstance(o, CircleObstacle)
               else line.distance(shapely.Polygon(o.points)) for o in scenario.obstacles)


def record(name: str, doc: dict) -> None:
    """A flight's figures into $MAVPLAN_FLIGHT_FIGURES (a JSON file), when that is set."""
    target = os.environ.get("MAVPLAN_FLIGHT_FIGURES")
    if not target:
        return
    path = Path(target)
    data = json.loads(path.read_text()) if path.exists() else {}
    data[name] = {"closest_approach_m": doc["closest_approach_m"], "max_cross_track_m": doc["max_cross_track_m"],
                  "flight_time_s": doc["flight_time_s"], "legs": doc["legs"], "track_source": doc["track_source"],
                  "simulator_truth": doc.get("simulator_truth")}
    path.write_text(json.dumps(data, indent=1))
