"""Atomic file output: write to a temporary file beside the target, then rename.

An error half-way (or a killed process) never leaves a truncated file where a user or a
ground station would pick it up.

A symbolic link is followed: the file it points at is replaced (the temporary file is made
in that file's directory, so the rename stays on one file system) and the link itself is
kept. A target that exists but is not a regular file (a directory, a FIFO, a device) is
refused, since renaming over it would silently turn it into a plain file. Problems with
the target's location (a missing permission, a parent that is a file, a read-only or
pseudo file system) are :class:`OutputError`: one line, exit code 2. A missing directory is
an error too, never created here: only an output directory the user names as such (`plan
--out`, `bench --out`) is created, by the command.
"""

from __future__ import annotations

import os
import stat
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from mavplan.errors import MavplanError


class OutputError(MavplanError):
    """A file cannot be written where the user asked: ``FILE: problem``."""


def _reason(exc: OSError) -> str:
    return exc.strerror or exc.__class__.__name__


def real_target(target: str | Path) -> Path:
    """Where writing ``target`` really goes: symbolic links resolved, checked to be writable
    in kind (absent, or a regular file). Raises OutputError otherwise."""
    label = str(target)
    real = Path(os.path.realpath(target))
    try:
        st = os.stat(real)
    except FileNotFoundError:
        st = None
    except NotADirectoryError:
        raise OutputError(f"{label}: cannot write: a parent directory is a file") from None
    except OSError as exc:
        raise OutputError(f"{label}: cannot write ({_reason(exc)})") from None
    if st is not None and not stat.S_ISREG(st.st_mode):
        kind = ("a directory" if stat.S_ISDIR(st.st_mode) else "a FIFO" if stat.S_ISFIFO(st.st_mode)
                else "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode)
                else "a socket" if stat.S_ISSOCK(st.st_mode) else "not a regular file")
        where = "" if real == Path(target).absolute() else f" ({real})"
        raise OutputError(f"{label}: exists and is {kind}{where}; mavplan only writes regular files")
    if st is None:
        parent = real.parent
        if not parent.is_dir():
            if parent.exists() or any(p.exists() and not p.is_dir() for p in parent.parents):
                raise OutputError(f"{label}: cannot write: a parent directory is a file")
            raise OutputError(f"{label}: cannot write: the directory {parent} does not exist "
                              "(mavplan does not create it; make it first)")
    return real


def check_writable_dir(directory: str | Path, label: str) -> None:
    """Fail early (before any long computation) if ``directory`` cannot be a directory to
    write into: it, or the nearest ancestor that exists, is not a directory."""
    wanted = Path(os.path.realpath(directory))
    p = wanted
    while not p.exists():
        if p.parent == p:
            return
        p = p.parent
    if p.is_dir():
        return
    if p == wanted:
        raise OutputError(f"{label}: {directory}: exists and is not a directory")
    raise OutputError(f"{label}: {directory}: cannot be created, {p} is a file")


@contextmanager
def atomic_path(target: str | Path) -> Iterator[Path]:
    """Yield a temporary path; on success it replaces ``target``, on error it is removed."""
    label = str(target)
    real = real_target(target)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{real.name}.", suffix=".tmp", dir=real.parent)
    except (FileExistsError, NotADirectoryError):
        raise OutputError(f"{label}: cannot write: a parent directory is a file") from None
    except OSError as exc:
        raise OutputError(f"{label}: cannot write the file there ({_reason(exc)})") from None
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        try:
            yield tmp_path
        except OSError as exc:  # writing the temporary file failed: a full disk, a quota...
            raise OutputError(f"{label}: cannot write ({_reason(exc)})") from None
        # mkstemp makes the file owner-only: give it the permissions of the file it replaces,
        # or those open() would give a new one.
        umask = os.umask(0)
        os.umask(umask)
        try:
            mode = stat.S_IMODE(real.stat().st_mode) if real.is_file() else 0o666 & ~umask
            os.chmod(tmp_path, mode)
            os.replace(tmp_path, real)
        except OSError as exc:
            raise OutputError(f"{label}: cannot write ({_reason(exc)})") from None
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def write_text(target: str | Path, text: str) -> None:
    with atomic_path(target) as tmp:
        tmp.write_text(text, encoding="utf-8")


def write_bytes(target: str | Path, data: bytes) -> None:
    with atomic_path(target) as tmp:
        tmp.write_bytes(data)
