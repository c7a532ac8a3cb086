"""A loop that serves in a thread of its own: the simulated vehicle, the radio relay.

For tests and scripts that run both ends in one process; ``serve()`` is the loop, and runs
until :meth:`Served.stop` (it checks ``self._stop``).
"""

from __future__ import annotations

import threading


class Served:
    """``start()`` serves in a daemon thread, ``stop()`` ends it and closes the sockets
    (``_close``); a ``with`` block does both."""

    thread_name = "mavplan"
    _stop: threading.Event
    _thread: threading.Thread | None = None

    def serve(self, duration: float | None = None) -> None:
        raise NotImplementedError

    def _close(self) -> None:
        raise NotImplementedError

    def start(self):
        """Serve in a background thread (for tests and scripts in one process)."""
        self._thread = threading.Thread(target=self.serve, name=self.thread_name, daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self._close()

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


__all__ = ["Served"]
