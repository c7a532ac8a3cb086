"""A bench's output directory, replaced as a set: every file is written into a staging
directory first and moved into place only when all of them exist, so a failure part-way
leaves the previous outputs as they were; files of an earlier run that this run does not
produce again (another scenario's query maps, figures after --no-figures) are removed."""

from __future__ import annotations

import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator, Sequence

from mavplan.bench.runs import BenchError


def check_out_dir(out_dir: Path) -> None:
    """Fail before any run when ``--out`` cannot become a writable directory."""
    for p in (out_dir, *out_dir.parents):
        if p.exists():
            if not p.is_dir():
                raise BenchError(f"--out {out_dir}: {p} is not a directory")
            if not os.access(p, os.W_OK | os.X_OK):
                raise BenchError(f"--out {out_dir}: {p} is not writable")
            return


@contextmanager
def staged_outputs(out_dir: Path, own_patterns: Sequence[str]) -> Iterator[Path]:
    """Yield a staging directory; on success move its files into ``out_dir`` and delete the
    files there that match ``own_patterns`` (this command's file names) but were not made now."""
    check_out_dir(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(prefix=".mavplan-staging-", dir=out_dir))
    except OSError as exc:
        raise BenchError(f"--out {out_dir}: cannot create it ({exc.strerror or exc})") from None
    try:
        yield stage
        names = sorted(p.name for p in stage.iterdir())
        for name in names:
            target = out_dir / name
            if target.is_symlink() or (target.exists() and not target.is_file()):
                raise BenchError(f"{target}: exists and is not a regular file; nothing was written")
        for name in names:
            os.replace(stage / name, out_dir / name)
        for pattern in own_patterns:
            for old in out_dir.glob(pattern):
                if old.name not in names and old.is_file() and not old.is_symlink():
                    old.unlink()
    finally:
        shutil.rmtree(stage, ignore_errors=True)
