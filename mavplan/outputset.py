"""An output directory replaced as a set: what `mavplan plan` writes appears all at once.

Every file of a run is written into a staging directory inside the output directory first.
Only when all of them exist are they moved into place (a rename each, on the same file
system: no data is written then, so a full disk cannot stop it part-way), and the files of an
earlier run that this run did not write again are removed. A failure while the set is being
written (a full disk, a figure that cannot be drawn, an interrupt) removes the staging
directory and leaves the previous set exactly as it was, byte for byte.

The command says which names are its own (``is_own``): only those are ever removed, so other
files in the directory are safe. Targets that are symbolic links are followed, as
:mod:`mavplan.atomic` follows them; a target that exists and is not a regular file is an
error before anything is moved.
"""

from __future__ import annotations

import os
import shutil
import stat
import tempfile
from pathlib import Path
from typing import Callable

from mavplan.atomic import OutputError, atomic_path, real_target

STAGING_PREFIX = ".mavplan-staging-"


def _reason(exc: OSError) -> str:
    return exc.strerror or exc.__class__.__name__


class StagedOutputs:
    """``with StagedOutputs(out_dir, is_own, label) as stage:`` write into ``stage.dir``; on a
    clean exit the set replaces the previous one (``written`` and ``removed`` say what changed)."""

    def __init__(self, out_dir: Path, is_own: Callable[[str], bool], label: str = "--out"):
        self.out_dir = Path(out_dir)
        self.is_own = is_own
        self.label = label
        self.dir: Path = Path()
        self.written: list[Path] = []
        self.removed: list[Path] = []

    def __enter__(self) -> "StagedOutputs":
        try:
            self.out_dir.mkdir(parents=True, exist_ok=True)
            self.dir = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=self.out_dir))
        except FileExistsError:
            raise OutputError(f"{self.label}: {self.out_dir}: cannot create it, a parent is a file") from None
        except OSError as exc:
            raise OutputError(f"{self.label}: {self.out_dir}: cannot write there ({_reason(exc)})") from None
        return self

    def __exit__(self, kind, exc, tb) -> None:
        try:
            if kind is None:
                self._commit()
        finally:
            shutil.rmtree(self.dir, ignore_errors=True)
        if isinstance(exc, OutputError) and str(self.dir) in str(exc):
            # name the file the user knows, not its staging copy, and say that nothing changed
            message = str(exc).replace(str(self.dir), str(self.out_dir))
            raise OutputError(f"{message}; the files in {self.out_dir} are as they were") from None

    def _commit(self) -> None:
        names = sorted(p.name for p in self.dir.iterdir())
        targets = {name: real_target(self.out_dir / name) for name in names}  # refuses FIFOs, directories...
        for name in names:
            self._install(self.dir / name, self.out_dir / name, targets[name])
            self.written.append(self.out_dir / name)
        for entry in sorted(self.out_dir.iterdir()):
            if entry.name in targets or entry.name.startswith(STAGING_PREFIX) or not self.is_own(entry.name):
                continue
            if entry.is_symlink() or entry.is_file():
                try:
                    entry.unlink()
                except OSError as exc:
                    raise OutputError(f"{entry}: cannot remove the file of an earlier run ({_reason(exc)})") from None
                self.removed.append(entry)

    def _install(self, staged: Path, target: Path, real: Path) -> None:
        """Move one staged file into place, keeping the permissions of the file it replaces."""
        try:
            if real.parent.resolve() != self.dir.parent.resolve():
                # a symbolic link to elsewhere (maybe another file system): replace what it points at
                with atomic_path(target) as tmp:
                    shutil.copyfile(staged, tmp)
                return
            if real.is_file():
                os.chmod(staged, stat.S_IMODE(real.stat().st_mode))
            os.replace(staged, real)
        except OSError as exc:
            raise OutputError(f"{target}: cannot write ({_reason(exc)})") from None


__all__ = ["StagedOutputs", "STAGING_PREFIX"]
