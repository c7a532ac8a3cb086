"""Planner figures drawn beside the planning, in a second process.

Importing matplotlib and rendering a map takes about as long as planning a 150-obstacle map.
On a machine with a second core, a child forked when `plan` starts, before the scenario is
even read, imports matplotlib meanwhile; it lays out and renders each planner's map as soon as
the world is sent to it, draws each roadmap as soon as it is built, and each query's paths as
soon as they are smoothed (``mavplan.figures.planner.PlannerFigure``'s steps). What is left when the
run arrives is what goes on top of every path (waypoints, their numbers, start and goal
markers), the paths' legend and the PNG. Without ``fork`` or a second core the same steps run
in this process, one after the other, when the run is done.

What crosses the pipe is only what a figure shows (``figure_run``): the scenario and world,
paths, lengths and the roadmap's nodes and edges, not the planner. Messages are pickled here,
at once (so that what they hold cannot change meanwhile), and written by a thread, so that
planning never waits for a child still busy importing or drawing.
"""

from __future__ import annotations

import gc
import multiprocessing
import os
import queue
import sys
import threading
from dataclasses import dataclass
from multiprocessing.reduction import ForkingPickler
from pathlib import Path
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from mavplan.errors import MavplanError

if TYPE_CHECKING:  # pragma: no cover
    from mavplan.scenario.model import Scenario
    from mavplan.world.free_space import World


@dataclass(frozen=True)
class FigureResult:
    planner: str
    query: int
    found: bool
    path: np.ndarray | None
    smoothed: np.ndarray | None
    length_m: float | None
    smoothed_length_m: float | None
    altitude_m: float | None
    other_height: bool  # planned in a world of its own altitude, not the figure's


@dataclass(frozen=True)
class FigureRoadmap:
    nodes: np.ndarray
    edges: np.ndarray

    @classmethod
    def of(cls, roadmap) -> "FigureRoadmap":
        """A planner's roadmap as plain arrays, to cross the pipe."""
        return cls(np.asarray(roadmap.nodes), np.asarray(roadmap.edges))


@dataclass(frozen=True)
class FigureRun:
    results: list[FigureResult]
    roadmap: FigureRoadmap | None  # None also when it was sent ahead (Figures.roadmap)
    roadmap_size: tuple[int, int] | None = None  # (nodes, edges), for the title

    def without_roadmap(self) -> "FigureRun":
        return FigureRun(self.results, None, self.roadmap_size)


def figure_result(r, world) -> FigureResult:
    """What a figure shows of one query's result (``world``: the figure's)."""
    own = getattr(r, "world", None)
    return FigureResult(r.planner, int(r.query), bool(r.found), r.path, r.smoothed, r.length_m, r.smoothed_length_m,
                        getattr(r, "altitude_m", None), own is not None and own is not world)


def figure_run(run, world) -> FigureRun:
    """What ``run``'s figure shows, and nothing else."""
    results = [figure_result(r, world) for r in run.results]
    roadmap = run.roadmap
    if roadmap is None:
        return FigureRun(results, None)
    light = FigureRoadmap.of(roadmap)
    return FigureRun(results, light, (len(light.nodes), len(light.edges)))


class Figures:
    """Draws the planner figures of one ``plan``: entered (``start``) first of all, ``show`` as
    soon as the world is known, ``roadmap`` and ``path`` while planning, ``draw`` per planner
    run, and ``finish`` before the outputs are kept (it raises if a figure failed).

    ``Figures(scenario, world, names)`` starts and shows at once, for callers that have them."""

    def __init__(self, scenario=None, world=None, names: Sequence[str] = (), enabled: bool | None = None):
        self.scenario, self.world, self.names = scenario, world, list(names)
        self.enabled = bool(self.names) if enabled is None else enabled
        self._pending: list[str] = []
        self._ahead: set[str] = set()  # planners whose roadmap the child has been sent
        self._conn: Any = None
        self._proc: Any = None
        self._outbox: queue.SimpleQueue | None = None
        self._sender: threading.Thread | None = None
        self._lost = False  # a write to the child failed: it is gone
        self._frozen = False  # gc.freeze() was called for the child

    # ------------------------------------------------------------------ the two ways
    def start(self) -> "Figures":
        """Fork the child now, if figures are wanted and there is a second core for it."""
        if not self.enabled or self._proc is not None or not _can_fork():
            return self
        # What the child needs that this process needs too (the world model, and numpy, shapely,
        # pyproj and yaml under it) is imported before the fork, once, not again in the child:
        # the same start for the child on two free cores, and 0.15 s less work on a busy machine.
        import mavplan.world.free_space  # noqa: F401

        ctx = multiprocessing.get_context("fork")
        parent, child = ctx.Pipe()
        sys.stdout.flush()
        sys.stderr.flush()
        proc = ctx.Process(target=_serve, args=(child,), name="mavplan-figures", daemon=True)
        # What exists now is inherited by the child and lives on here: the collector leaves it
        # alone in both until the figures are done (Python's advice for fork, gc.freeze). Else
        # each full collection walks every module, and in the child copies each page it walks.
        if gc.get_freeze_count() == 0:  # (not when the program has frozen objects of its own)
            gc.freeze()
            self._frozen = True
        try:
            proc.start()
        except OSError:
            self._thaw()
            return self  # no process to be had: draw here
        child.close()
        self._conn, self._proc = parent, proc
        self._outbox = queue.SimpleQueue()
        self._sender = threading.Thread(target=self._send_all, name="mavplan-figures-sender", daemon=True)
        self._sender.start()
        return self

    def show(self, scenario, world, names: Sequence[str]) -> None:
        """The scenario and world the figures are of, and the planners to draw: the child lays
        out and renders their maps while the planners run."""
        self.scenario, self.world, self.names = scenario, world, list(names)
        if not self.names:
            self._stop()
            return
        self._post(("map", scenario, world, self.names))

    def roadmap(self, name: str, roadmap) -> None:
        """``name``'s roadmap, as soon as it is built: the child draws it while the queries run.
        (Drawn here, it would only delay the queries: then it waits for ``draw``.)"""
        if roadmap is not None and self._post(("roadmap", name, FigureRoadmap.of(roadmap))):
            self._ahead.add(name)

    def path(self, name: str, result, seqs: Sequence[int] | None = None) -> None:
        """One query's result as soon as it is smoothed, with its waypoints' mission sequence
        numbers: the child draws it on the roadmap drawn ahead (only then: drawn before the
        roadmap, its paths would be covered by it)."""
        if name in self._ahead:
            self._post(("path", name, figure_result(result, self.world), seqs))

    def draw(self, run, target: str | Path, waypoint_seqs: dict[int, Sequence[int]] | None = None) -> None:
        name = run.results[0].planner if run.results else "planner"
        job = (name, figure_run(run, self.world), str(target), waypoint_seqs)
        if self._conn is not None:
            # a roadmap the child has already is not sent again
            shown = job[1].without_roadmap() if name in self._ahead else job[1]
            if not self._post(("figure", name, shown, *job[2:])):
                self._stop()
                raise MavplanError(f"{target}: the figure was not drawn (its process ended)")
            self._pending.append(str(target))
            return
        self._draw_here(*job)

    def call(self, target: str | Path, func, *args) -> None:
        """Another figure, ``func(*args)`` (a module-level function that writes ``target``),
        drawn in the child as the planner figures are, or here at once without one (a survey's
        figure: mavplan.figures.survey)."""
        if self._conn is not None:
            if not self._post(("call", func, args)):
                self._stop()
                raise MavplanError(f"{target}: the figure was not drawn (its process ended)")
            self._pending.append(str(target))
            return
        func(*args)

    def finish(self) -> None:
        """Wait for every figure; a failure is raised as the MavplanError the drawing gave."""
        errors = []
        try:
            while self._pending:
                target = self._pending[0]
                try:
                    ok, message = self._conn.recv()
                except (OSError, EOFError):
                    raise MavplanError(f"{target}: the figure was not drawn (its process ended)") from None
                self._pending.pop(0)
                if not ok:
                    errors.append(message)
        except BaseException:
            self.abandon()
            raise
        # Told now that nothing more comes, the child ends by itself while this process keeps
        # its outputs; leaving the context waits for it.
        self._close()
        if errors:
            raise MavplanError(errors[0])

    # ------------------------------------------------------------------ the pipe
    def _post(self, message) -> bool:
        """Queue a message for the child, pickled now; False when there is no child to take it."""
        if self._conn is None or self._lost:
            return False
        self._outbox.put(ForkingPickler.dumps(message))
        return True

    def _send_all(self) -> None:
        """The sender thread: writes each queued message in turn, until the ``None`` that ends it."""
        while (data := self._outbox.get()) is not None:
            if self._lost:
                continue
            try:
                self._conn.send_bytes(data)
            except (OSError, EOFError, ValueError):
                self._lost = True  # the child is gone: draw() and finish() say so

    def abandon(self) -> None:
        """Stop the child at once, whatever it is drawing: the run failed, and its outputs are
        about to be removed (nothing may write into them after that)."""
        self._pending.clear()
        self._stop()

    def _stop(self) -> None:
        """End the child: wait for it when it was told to end (finish), else kill it, unless it
        is drawing what it was asked for (then it is told to end when that is done)."""
        if self._proc is not None and self._conn is not None and not self._pending:
            self._proc.kill()  # no need to wait for it to finish importing or rendering a map
        self._close()
        self._reap()

    def _close(self) -> None:
        """No more messages: the child ends when it has read those sent before."""
        if self._conn is not None:
            self._post(None)
            self._outbox.put(None)
            self._sender.join(timeout=30.0)
            self._conn.close()
            self._conn = None

    def _reap(self) -> None:
        """Wait for the child's end (it has ended or been told to), then collect as before."""
        if self._proc is not None:
            self._proc.join(timeout=5.0)
            if self._proc.is_alive():
                self._proc.kill()
                self._proc.join(timeout=5.0)
            self._proc = None
        self._thaw()

    def _thaw(self) -> None:
        if self._frozen:
            gc.unfreeze()
            self._frozen = False

    def _draw_here(self, name: str, run: FigureRun, target: str, seqs) -> None:
        from mavplan.figures.planner import PlannerFigure

        PlannerFigure(self.scenario, self.world, name).finish(run, target, seqs)

    def __enter__(self) -> "Figures":
        self.start()
        if self.scenario is not None:
            self.show(self.scenario, self.world, self.names)
        return self

    def __exit__(self, kind, *exc) -> None:
        if kind is not None:
            self.abandon()
        self._stop()  # after finish(): the child has ended, or is ending, by itself


def _can_fork() -> bool:
    return sys.platform.startswith("linux") and (os.cpu_count() or 1) > 1 \
        and "fork" in multiprocessing.get_all_start_methods()


MAPS_AHEAD = 4  # beyond a few planners, a map is laid out when its roadmap or run comes


def _serve(conn) -> None:
    """The child: import matplotlib, lay out and render each planner's map, draw what is sent
    as it comes, and finish the figures asked for. Between messages, it draws what can wait
    (a key legend, on a guess of what the roadmap will show)."""
    broken = ""
    try:
        from mavplan.figures.planner import PlannerFigure
    except Exception as exc:  # noqa: BLE001 - said for each figure asked for
        broken = f"{type(exc).__name__}: {exc}"
    scenario = world = None
    figures: dict[str, Any] = {}  # planner -> its PlannerFigure, drawn so far
    failed: dict[str, str] = {}  # planner -> why a step drawn ahead failed (told with its figure)

    def ahead(name: str, step=None) -> None:
        """A step drawn before the figure is asked for: no answer, a failure is told with it."""
        if broken or name in failed:
            return
        try:
            if name not in figures:
                figures[name] = PlannerFigure(scenario, world, name)
            if step is not None:
                step(figures[name])
        except Exception as exc:  # noqa: BLE001
            failed[name] = f"{type(exc).__name__}: {exc}"

    try:
        while True:
            keys = [name for name, f in figures.items() if f.key_pending and name not in failed]
            if keys and not conn.poll():  # nothing waiting: a key now
                ahead(keys[0], lambda f: f.add_key(guess=True))
                continue
            job = conn.recv()
            if job is None:
                break
            kind = job[0]
            if kind == "map":
                _, scenario, world, names = job
                for name in names[:MAPS_AHEAD]:
                    ahead(name)
            elif kind == "roadmap":
                ahead(job[1], lambda f, roadmap=job[2]: f.add_roadmap(roadmap))
            elif kind == "path":
                ahead(job[1], lambda f, result=job[2], seqs=job[3]: f.add_path(result, seqs))
            elif kind == "call":
                try:
                    job[1](*job[2])
                    conn.send((True, ""))
                except MavplanError as exc:
                    conn.send((False, str(exc)))
                except Exception as exc:  # noqa: BLE001 - reported by the parent as one line
                    conn.send((False, f"the figure could not be drawn: {type(exc).__name__}: {exc}"))
            else:
                _, name, run, target, seqs = job
                why = broken or failed.pop(name, "")
                drawing = figures.pop(name, None)
                if why:
                    conn.send((False, f"{target}: the figure could not be drawn: {why}"))
                    continue
                try:
                    (drawing or PlannerFigure(scenario, world, name)).finish(run, target, seqs)
                    conn.send((True, ""))
                except MavplanError as exc:
                    conn.send((False, str(exc)))
                except Exception as exc:  # noqa: BLE001 - reported by the parent as one line
                    conn.send((False, f"{target}: the figure could not be drawn: {type(exc).__name__}: {exc}"))
    except (EOFError, OSError, KeyboardInterrupt):
        pass
    finally:
        conn.close()
        os._exit(0)  # nothing of the parent's to flush or clean up here


def planner_figure(scenario: Scenario, world: World, run, target: str | Path,
                   waypoint_seqs: dict[int, Sequence[int]] | None = None) -> None:
    """The paper's Figs. 7-9 / 11-13 in one: map, roadmap, raw (dashed) and smoothed paths, and
    the smoothed paths' waypoints numbered with their mission sequence numbers
    (``waypoint_seqs``: query -> one seq per smoothed point, -1 where none)."""
    from mavplan.figures.planner import PlannerFigure

    name = run.results[0].planner if run.results else "planner"
    PlannerFigure(scenario, world, name).finish(figure_run(run, world), target, waypoint_seqs)


__all__ = ["Figures", "FigureRun", "FigureResult", "figure_result", "figure_run"]
