"""Command line: argument parsing only; every command calls the library.

Errors caused by input become one line on stderr and a non-zero exit code (2 for bad input,
3 when a planner finds no path); anything else is reported as an internal error, also in one
line unless MAVPLAN_DEBUG is set. Usage errors are one line too, pointing at --help. When
the reader of stdout goes away (``mavplan check | head -2``) mavplan stops quietly with exit
code 141, the status of a process ended by SIGPIPE, as other command-line tools do.

Start-up: `mavplan --help` and `mavplan --version` import every module in COMMANDS and call its
``register(subparsers)`` (a run of one command registers only that one), so a command module, at import and in ``register``, imports only light
modules (the standard library, mavplan.errors, mavplan.commands.flags, mavplan.atomic,
mavplan.commands.common). numpy, shapely, scipy, matplotlib, pyproj, yaml, pymavlink and
anything that imports them (scenario, world, planners, mission, formats, plotting, bench) are
imported inside the command's ``run`` (or the helpers it calls). Choices that heavy modules
define are repeated in mavplan.commands.flags, with a test that they agree. tests/test_startup.py
fails when a heavy module is loaded by the parser.

Progress: a step that can take over a second runs inside ``mavplan.progress.step`` (or counts
with ``Progress``); it shows on stderr only when stderr is a terminal, and never with -q/--quiet,
which every command accepts.
"""

from __future__ import annotations

import argparse
import os
import sys
from importlib import import_module

from mavplan import __version__, progress
from mavplan.errors import MavplanError

COMMANDS = ("check", "show", "plan", "survey", "planners", "export", "bench", "upload", "download", "verify",
            "clear", "sim", "fly")
USAGE_ERROR = 2
QUIET_HELP = "no progress on stderr (it is shown only on a terminal, for steps that take over a second)"
BROKEN_PIPE = 128 + 13  # 128 + SIGPIPE


class Parser(argparse.ArgumentParser):
    """argparse, with a usage error in one line: ``mavplan plan: error: ... (see mavplan plan --help)``."""

    def error(self, message: str):  # type: ignore[override]
        message = " ".join(message.split())
        self.exit(USAGE_ERROR, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The whole command line, or (``only``) the program's options and that one command: all
    a run of it parses, without importing and registering the ten others (20 ms)."""
    parser = Parser(prog="mavplan", description="Plan obstacle-avoiding drone flights and "
                                     "turn them into MAVLink missions.")
    parser.add_argument("--version", action="version", version=f"mavplan {__version__}")
    parser.add_argument("-q", "--quiet", action="store_true", help=QUIET_HELP)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    sub.required = True
    for name in COMMANDS if only is None else (only,):
        import_module(f"mavplan.commands.{name}").register(sub)
    for command in sub.choices.values():  # every command takes it too, also after its name
        if "--quiet" not in command._option_string_actions:
            command.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS, help=QUIET_HELP)
    return parser


# Options whose value may start with a minus sign (a southern latitude): argparse would take
# "--home -35.36,149.16,584" for two options, so such a value is joined to its option first.
SIGNED_VALUE_OPTIONS = ("--home",)


def _join_signed_values(argv: list[str]) -> list[str]:
    out: list[str] = []
    i = 0
    while i < len(argv):
        a = argv[i]
        nxt = argv[i + 1] if i + 1 < len(argv) else ""
        if a in SIGNED_VALUE_OPTIONS and len(nxt) > 1 and nxt[0] == "-" and (nxt[1].isdigit() or nxt[1] == "."):
            out.append(f"{a}={nxt}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def command_run(argv: list[str]) -> str | None:
    """The command these arguments run, when only it need be registered to parse them: it comes
    first, after nothing but -q/--quiet. Anything else before it (--help, --version, an
    abbreviation, a mistake) and an unknown command get the whole parser, whose help and usage
    errors list every command."""
    for arg in argv:
        if arg in ("-q", "--quiet"):
            continue
        return arg if arg in COMMANDS else None
    return None


def main(argv: list[str] | None = None) -> int:
    argv = _join_signed_values(list(sys.argv[1:] if argv is None else argv))
    parser = build_parser(only=command_run(argv))
    args = parser.parse_args(argv)
    progress.set_quiet(args.quiet)
    try:
        code = int(args.func(args) or 0)
        sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
        return code
    except BrokenPipeError:
        _silence_stdout()
        return BROKEN_PIPE
    except MavplanError as exc:
        print(f"mavplan: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("mavplan: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - last line of defence against tracebacks
        if os.environ.get("MAVPLAN_DEBUG"):
            raise
        print(f"mavplan: internal error: {exc.__class__.__name__}: {exc} (set MAVPLAN_DEBUG=1 for a traceback)",
              file=sys.stderr)
        return 1


def entry() -> None:
    """The ``mavplan`` program: :func:`main`, then out at once.

    When ``main`` returns, every output is written and closed and every child process joined.
    What is left is Python's own finalization: tearing down scipy, shapely and pyproj and
    collecting what the planners built, 0.1-0.2 s after a plan on a large map, as long as a
    third of the run (benchmarks/bench_cli.py). So the exit handlers run (atexit:
    multiprocessing's and any library's), the standard streams are flushed, and the process
    ends without the teardown. Usage errors, --help and --version leave through argparse's
    SystemExit as before (nothing heavy is loaded then); so does a run that leaves a thread
    that is not a daemon, which Python's normal exit waits for.
    """
    import atexit
    import threading

    limit_blas_threads()
    collect_less_often()
    code = main()
    if any(t.is_alive() and not t.daemon for t in threading.enumerate() if t is not threading.main_thread()):
        raise SystemExit(code)
    atexit._run_exitfuncs()  # what Python runs first at exit; it prints, not raises, their errors
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except BrokenPipeError:
            if code == 0:
                code = BROKEN_PIPE
        except (OSError, ValueError):
            pass
    os._exit(code)


BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS",)


def limit_blas_threads() -> None:
    """One BLAS thread, unless the user chose otherwise: mavplan's arrays are small (a few
    thousand points), so a BLAS thread pool never has work here. Its threads still start and
    spin when numpy and scipy load (OpenBLAS, one pool each): a `plan` of the 150-obstacle map
    used 0.3 s more CPU with them, taken from the second core, where it draws its figures. Set
    before numpy is first imported."""
    for name in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(name, "1")


PYTHON_GC_THRESHOLDS = (700, 10, 10)  # CPython's defaults
GC_THRESHOLDS = (10_000, 10, 10)


def collect_less_often() -> None:
    """The cycle collector every 10 000 allocations, not every 700, unless the program set its
    own thresholds: nearly everything mavplan makes lives until it exits (modules, the world,
    numpy arrays), so each collection finds little, and each full one walks every module. In a
    `plan` of the 150-obstacle map that was 130 collections and about 30 ms in each of its two
    processes; now 1 to 9, and 8 to 15 ms."""
    import gc

    if gc.get_threshold() == PYTHON_GC_THRESHOLDS:
        gc.set_threshold(*GC_THRESHOLDS)


def _silence_stdout() -> None:
    """Point stdout at /dev/null, so that Python's final flush of it does not fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):
        pass
