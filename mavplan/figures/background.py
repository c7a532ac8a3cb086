"""Figures drawn in a child process while the command goes on: the child is forked when the
command starts and imports matplotlib meanwhile (a second of a survey's run), then draws each
figure it is sent. Without ``fork`` or a second core, figures are drawn here, when asked for.

A figure is a module-level function and its arguments, pickled here at once and written by a
thread (the child may still be importing), as mavplan.figures.process does for the planners.
"""

from __future__ import annotations

import gc
import multiprocessing
import os
import queue
import sys
import threading
from multiprocessing.reduction import ForkingPickler
from typing import Any, Callable

from mavplan.errors import MavplanError


class Background:
    """``with Background(enabled) as bg: bg.draw(func, *args); ...; bg.wait()``"""

    def __init__(self, enabled: bool = True, warm: str = "mavplan.figures.map"):
        self.enabled, self.warm = enabled, warm
        self._conn: Any = None
        self._proc: Any = None
        self._outbox: queue.SimpleQueue | None = None
        self._sender: threading.Thread | None = None
        self._asked = 0
        self._frozen = False

    def __enter__(self) -> "Background":
        if self.enabled and _can_fork():
            ctx = multiprocessing.get_context("fork")
            parent, child = ctx.Pipe()
            sys.stdout.flush()
            sys.stderr.flush()
            if gc.get_freeze_count() == 0:
                gc.freeze()
                self._frozen = True
            proc = ctx.Process(target=_serve, args=(child, self.warm), name="mavplan-figures", daemon=True)
            try:
                proc.start()
            except OSError:
                self._thaw()
                return self
            child.close()
            self._conn, self._proc = parent, proc
            self._outbox = queue.SimpleQueue()
            self._sender = threading.Thread(target=self._send_all, name="mavplan-figures-sender", daemon=True)
            self._sender.start()
        return self

    def draw(self, func: Callable[..., None], *args: Any) -> None:
        """Draw ``func(*args)`` in the child (here, at once, where there is none)."""
        if self._proc is None:
            func(*args)
            return
        self._outbox.put(bytes(ForkingPickler.dumps((func, args))))
        self._asked += 1

    def wait(self) -> None:
        """Until every figure asked for is drawn; the first failure as one error."""
        if self._proc is None:
            return
        failure = None
        for _ in range(self._asked):
            try:
                ok, message = self._conn.recv()
            except (EOFError, OSError):
                ok, message = False, "the figure process ended before drawing every figure"
            if not ok and failure is None:
                failure = message
        self._asked = 0
        if failure:
            raise MavplanError(failure)

    def _send_all(self) -> None:
        while True:
            data = self._outbox.get()
            if data is None:
                return
            try:
                self._conn.send_bytes(data)
            except (OSError, ValueError):
                return

    def __exit__(self, kind, *exc) -> None:
        if self._proc is None:
            return
        self._outbox.put(None)
        self._sender.join(timeout=5)
        try:
            self._conn.send_bytes(ForkingPickler.dumps(None))
        except (OSError, ValueError):
            pass
        self._conn.close()
        self._proc.join(timeout=5 if kind is None else 0.5)
        if self._proc.is_alive():
            self._proc.terminate()
            self._proc.join(timeout=5)
        self._thaw()

    def _thaw(self) -> None:
        if self._frozen:
            gc.unfreeze()
            self._frozen = False


def _can_fork() -> bool:
    return sys.platform.startswith("linux") and (os.cpu_count() or 1) > 1 \
        and "fork" in multiprocessing.get_all_start_methods()


def _serve(conn, warm: str) -> None:
    """The child: import ``warm`` (matplotlib under it), then draw what comes."""
    import importlib
    import pickle

    try:
        importlib.import_module(warm)
    except Exception:  # noqa: BLE001 - each figure says why when it is asked for
        pass
    try:
        while True:
            job = pickle.loads(conn.recv_bytes())
            if job is None:
                break
            func, args = job
            try:
                func(*args)
                conn.send((True, ""))
            except MavplanError as exc:
                conn.send((False, str(exc)))
            except Exception as exc:  # noqa: BLE001 - one line, in the parent
                conn.send((False, f"the figure could not be drawn: {type(exc).__name__}: {exc}"))
    except (EOFError, OSError, KeyboardInterrupt):
        pass
    finally:
        conn.close()
        os._exit(0)


__all__ = ["Background"]
