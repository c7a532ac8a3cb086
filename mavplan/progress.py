"""Progress on stderr for steps that can take over a second: shown only when stderr is a
terminal, never with ``--quiet`` (mavplan.cli calls set_quiet), so logs and pipes stay clean.

* ``step(label)``: a context manager for one long step (a roadmap or graph build, the optimum
  in `bench`). After a second, a line "label ... 3 s" appears and counts up; when the step ends
  it reads "label: 3.2 s". A step that ends within the second prints nothing.
* ``Progress(total, label)``: a bar for counted work (bench runs, a sweep, files written).

Standard library only: the command line imports this before anything heavy.
"""

from __future__ import annotations

import sys
import threading
import time
from contextlib import contextmanager
from typing import Iterator, TextIO

_quiet = False
_showing = 0  # steps and bars in progress: only the outermost one draws (one line at a time)
DELAY_S = 1.0  # a step shows itself after this long
TICK_S = 0.5


def set_quiet(quiet: bool) -> None:
    global _quiet
    _quiet = bool(quiet)


def enabled(stream: TextIO | None = None) -> bool:
    """Whether progress is shown on ``stream`` (default stderr): a terminal, and not --quiet."""
    stream = stream or sys.stderr
    if _quiet:
        return False
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # closed or not a real stream
        return False


@contextmanager
def step(label: str, stream: TextIO | None = None, delay: float = DELAY_S) -> Iterator[None]:
    """Show how long ``label`` has been running, once it has taken ``delay`` seconds."""
    global _showing
    stream = stream or sys.stderr
    if not enabled(stream) or _showing:
        yield
        return
    _showing += 1
    done = threading.Event()
    shown = threading.Event()
    t0 = time.perf_counter()

    def tick() -> None:
        if done.wait(delay):
            return
        while not done.is_set():
            shown.set()
            stream.write(f"\r{label} ... {time.perf_counter() - t0:.0f} s")
            stream.flush()
            done.wait(TICK_S)

    thread = threading.Thread(target=tick, name="mavplan-progress", daemon=True)
    thread.start()
    try:
        yield
    finally:
        done.set()
        thread.join()
        _showing -= 1
        if shown.is_set():
            stream.write(f"\r{label}: {time.perf_counter() - t0:.1f} s\n")
            stream.flush()


class Progress:
    """A plain-text progress bar on stderr for counted work, drawn only where ``enabled``."""

    def __init__(self, total: int, label: str = "bench", stream: TextIO | None = None, enabled: bool | None = None,
                 unit: str = "runs"):
        self.total, self.label, self.done, self.unit = total, label, 0, unit
        self.stream = stream or sys.stderr
        self.enabled = globals()["enabled"](self.stream) if enabled is None else enabled
        self.t0 = time.perf_counter()
        self._holding = self.enabled and total > 0
        if self._holding:  # steps inside the counted work stay silent: the bar holds the line
            global _showing
            _showing += 1

    def update(self, n: int = 1) -> None:
        """Count ``n`` more; the bar holds the line until it is full."""
        global _showing
        self.done += n
        if not self.enabled:
            return
        width = 30
        filled = int(width * self.done / max(self.total, 1))
        elapsed = time.perf_counter() - self.t0
        self.stream.write(f"\r{self.label} [{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} "
                          f"{self.unit}, {elapsed:.1f} s")
        if self.done >= self.total:
            self.stream.write("\n")
            if self._holding:
                self._holding = False
                _showing -= 1
        self.stream.flush()
