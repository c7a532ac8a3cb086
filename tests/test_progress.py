"""Progress on stderr: only on a terminal, only for steps that take over a second, never with --quiet."""

from __future__ import annotations

import io
import os
import pty
import subprocess
import sys
import time

import pytest

from mavplan import progress


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.fixture(autouse=True)
def loud():
    progress.set_quiet(False)
    yield
    progress.set_quiet(False)


def test_a_long_step_on_a_terminal_counts_up_then_says_how_long():
    term = Terminal()
    with progress.step("building", stream=term, delay=0.05):
        time.sleep(0.3)
    out = term.getvalue()
    assert "\rbuilding ... 0 s" in out
    assert out.endswith("s\n") and "\rbuilding: 0." in out


def test_a_short_step_a_pipe_and_quiet_print_nothing():
    term = Terminal()
    with progress.step("quick", stream=term, delay=0.5):
        pass
    assert term.getvalue() == ""
    pipe = io.StringIO()
    with progress.step("long", stream=pipe, delay=0.01):
        time.sleep(0.1)
    assert pipe.getvalue() == ""
    progress.set_quiet(True)
    with progress.step("long", stream=term, delay=0.01):
        time.sleep(0.1)
    assert term.getvalue() == "" and not progress.enabled(term)


def test_only_the_outermost_step_or_bar_draws():
    term = Terminal()
    with progress.step("outer", stream=term, delay=0.02):
        with progress.step("inner", stream=term, delay=0.0):
            time.sleep(0.15)
    assert "outer" in term.getvalue() and "inner" not in term.getvalue()
    bar_stream = Terminal()
    bar = progress.Progress(2, "sweep", stream=bar_stream)
    with progress.step("inside the bar", stream=bar_stream, delay=0.0):
        time.sleep(0.05)
    bar.update(2)
    assert "inside the bar" not in bar_stream.getvalue() and "2/2 runs" in bar_stream.getvalue()
    after = Terminal()
    with progress.step("after the bar", stream=after, delay=0.0):
        time.sleep(0.05)
    assert "after the bar" in after.getvalue()  # the full bar let go of the line


def _run_on_a_terminal(args: list[str]) -> tuple[int, str]:
    """Run mavplan with stderr on a pseudo-terminal; returns (exit code, what stderr showed)."""
    master, slave = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "mavplan", *args], stdin=subprocess.DEVNULL,
                            stdout=subprocess.DEVNULL, stderr=slave)
    os.close(slave)
    chunks = []
    while True:
        try:
            chunk = os.read(master, 4096)
        except OSError:  # the other end closed
            break
        if not chunk:
            break
        chunks.append(chunk)
    os.close(master)
    return proc.wait(timeout=120), b"".join(chunks).decode()


def test_bench_shows_its_bar_on_a_terminal_and_quiet_turns_it_off(tmp_path):
    args = ["bench", "--planners", "visibility", "--runs", "1", "--no-figures", "--no-memory"]
    code, shown = _run_on_a_terminal([*args, "--out", str(tmp_path / "a")])
    assert code == 0 and "bench [" in shown and "5/5 runs" in shown
    code, shown = _run_on_a_terminal([*args, "--out", str(tmp_path / "b"), "--quiet"])
    assert code == 0 and shown == ""
    piped = subprocess.run([sys.executable, "-m", "mavplan", *args, "--out", str(tmp_path / "d")],
                           capture_output=True, text=True, timeout=120)
    assert piped.returncode == 0 and "bench [" not in piped.stderr


def test_quiet_goes_before_or_after_any_command():
    from mavplan.cli import COMMANDS, build_parser

    parser = build_parser()
    assert parser.parse_args(["--quiet", "check"]).quiet is True
    assert parser.parse_args(["check", "-q"]).quiet is True
    assert parser.parse_args(["check"]).quiet is False
    for name in COMMANDS:  # every command, also those added later, takes it
        assert "--quiet" in parser._subparsers._group_actions[0].choices[name]._option_string_actions
