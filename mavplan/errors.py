"""Errors that the command line turns into one line on stderr and an exit code."""

from __future__ import annotations

import os
import stat
from pathlib import Path


class MavplanError(Exception):
    """A problem caused by the user's input; printed as one line, never as a traceback."""

    exit_code = 2


class InputFileError(MavplanError):
    """A file the user gave is unreadable or invalid: ``FILE: WHERE: PROBLEM``.

    ``field`` is where in the file: a dotted/indexed path such as
    ``obstacles[2].circle.radius``, a JSON path, or a line number, so that a user can fix it
    without reading code.
    """

    def __init__(self, file: str, field: str, problem: str):
        self.file = file
        self.field = field
        self.problem = problem
        where = f"{file}: {field}" if field else file
        super().__init__(f"{where}: {problem}")

    @property
    def where(self) -> str:
        return self.field


class ScenarioError(InputFileError):
    """A scenario file (or a GeoJSON file it refers to) is unreadable or invalid."""


# The largest file of each kind mavplan reads. Far above any real file (a city of 60,000
# building footprints is about 30 MB of GeoJSON), and low enough that parsing the largest one
# stays within a few hundred MB of memory (JSON takes about 7 times its size in Python
# objects; YAML is parsed in pure Python, at about 0.5 MB/s). docs/scenario.md lists them.
MiB = 1 << 20
READ_LIMITS = {
    "scenario": 8 * MiB,
    "geojson": 64 * MiB,
    "result": 64 * MiB,
    "plan": 16 * MiB,
    "waypoints": 16 * MiB,
}
KIND_NAMES = {"scenario": "scenario file", "geojson": "GeoJSON file", "result": "result file",
              "plan": ".plan file", "waypoints": ".waypoints file"}
_CHUNK = 1 << 20


def file_kind(mode: int) -> str:
    """What a stat mode is, in words for messages."""
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def check_readable_file(path: Path, label: str, error: type[InputFileError] = InputFileError,
                        kind: str = "scenario") -> None:
    """Fail unless ``path`` is a regular file within the size limit for its kind (from its
    stat alone: nothing is opened, so a FIFO or a device cannot block or stream)."""
    from mavplan.humanize import size

    limit = READ_LIMITS[kind]
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise error(label, "", "file not found") from None
    except NotADirectoryError:
        raise error(label, "", "file not found (a parent directory is a file)") from None
    except OSError as exc:
        raise error(label, "", f"cannot read file ({exc.strerror or exc.__class__.__name__})") from None
    if stat.S_ISDIR(st.st_mode):
        raise error(label, "", "is a directory, not a file")
    if not stat.S_ISREG(st.st_mode):
        raise error(label, "", f"is {file_kind(st.st_mode)}, not a regular file; mavplan reads only regular files")
    if st.st_size > limit:
        have, most = size(st.st_size), size(limit)
        if have == most:  # just over: say so in bytes
            have, most = f"{st.st_size:,} bytes", f"{most} ({limit:,} bytes)"
        raise error(label, "", f"is {have}, more than the {most} a {KIND_NAMES[kind]} may have")


def read_bytes_limited(path: Path, label: str, error: type[InputFileError] = InputFileError,
                       kind: str = "scenario") -> bytes:
    """The bytes of a user's regular file of at most ``READ_LIMITS[kind]`` bytes.

    Devices (/dev/zero, /dev/urandom), FIFOs, sockets and directories are refused from their
    stat, before anything is read; so are files over the limit. The file is opened without
    blocking (a FIFO swapped in after the stat cannot hang the open), checked again on the
    open descriptor, and read with the limit, so a file that grows meanwhile cannot get past it.
    """
    from mavplan.humanize import size

    limit = READ_LIMITS[kind]
    check_readable_file(path, label, error, kind)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0)
                     | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise error(label, "", f"cannot read file ({exc.strerror or exc.__class__.__name__})") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise error(label, "", f"is {file_kind(mode)}, not a regular file; mavplan reads only regular files")
        chunks: list[bytes] = []
        total = 0
        while total <= limit:
            chunk = os.read(fd, min(_CHUNK, limit + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
    except OSError as exc:
        raise error(label, "", f"cannot read file ({exc.strerror or exc.__class__.__name__})") from None
    finally:
        os.close(fd)
    if total > limit:
        raise error(label, "", f"grew while being read past the {size(limit)} a {KIND_NAMES[kind]} may have")
    return b"".join(chunks)


def read_text_file(path: Path, label: str, error: type[InputFileError] = InputFileError,
                   encoding: str = "utf-8", kind: str = "scenario") -> str:
    """The text of a user's file (see read_bytes_limited), or ``error`` saying in one line why
    it cannot be had."""
    data = read_bytes_limited(Path(path), label, error, kind)
    try:
        text = data.decode(encoding)
    except UnicodeDecodeError as exc:
        raise error(label, "", f"cannot read file: not {encoding.upper().replace('-SIG', '')} text "
                               f"({exc.reason} at byte {exc.start})") from None
    if not text.strip():
        raise error(label, "", "file is empty")
    return text


class NoPathError(MavplanError):
    """Raised by callers that need a path when a planner found none."""

    exit_code = 3
