"""`mavplan ARGS` for the tests: through :func:`mavplan.cli.main` in the test's process, or as a
program in a process of its own. Both give a CompletedProcess (returncode, stdout, stderr)."""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys


def mavplan(*args, cwd: str | os.PathLike | None = None) -> subprocess.CompletedProcess:
    """`mavplan ARGS` run by :func:`mavplan.cli.main` in this process, stdout and stderr captured.

    The same parsing, run and exit code as the program, without the 1-2 s of CPU a new
    interpreter spends importing numpy, scipy, shapely, pyproj and matplotlib. What only a
    process shows (leaving at once, pipes, signals, start-up imports) is tested on processes:
    :func:`mavplan_process`, tests/test_cli_robustness.py, tests/test_startup.py.
    """
    from mavplan.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.ExitStack() as stack:
        if cwd is not None:
            stack.enter_context(contextlib.chdir(cwd))
        stack.enter_context(contextlib.redirect_stdout(out))
        stack.enter_context(contextlib.redirect_stderr(err))
        try:
            code = main([str(a) for a in args])
        except SystemExit as exc:  # argparse's usage errors and --help
            code = exc.code if isinstance(exc.code, int) else 1
    return subprocess.CompletedProcess(["mavplan", *map(str, args)], code, out.getvalue(), err.getvalue())


def mavplan_process(*args, cwd: str | os.PathLike | None = None, timeout: float = 120) -> subprocess.CompletedProcess:
    """`python -m mavplan ARGS` in a process of its own, as a user or a script runs it."""
    return subprocess.run([sys.executable, "-m", "mavplan", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout)
