"""Planner figures drawn beside the planning, in a second process.

Importing matplotlib and rendering a map takes about as long as planning a 150-obstacle map.
On a machine with a second core, a child forked before the planning starts does that part
meanwhile (``mavplan.plotting.PlannerFigure``'s first step), draws each planner's roadmap as
soon as it is built, while the queries run, and the paths on top when the run arrives. Without
``fork`` or a second core the same steps run in this process, one after the other.

What crosses the pipe is only what a figure shows (``figure_run``): paths, lengths and the
roadmap's nodes and edges, not the planner or its worlds.
"""

from __future__ import annotations

import gc
import multiprocessing
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from mavplan.errors import MavplanError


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


def figure_run(run, world) -> FigureRun:
    """What ``run``'s figure shows, and nothing else."""
    results = []
    for r in run.results:
        own = getattr(r, "world", None)
        results.append(FigureResult(r.planner, int(r.query), bool(r.found), r.path, r.smoothed, r.length_m,
                                    r.smoothed_length_m, getattr(r, "altitude_m", None),
                                    own is not None and own is not world))
    roadmap = run.roadmap
    if roadmap is None:
        return FigureRun(results, None)
    light = FigureRoadmap.of(roadmap)
    return FigureRun(results, light, (len(light.nodes), len(light.edges)))


class Figures:
    """Draws the planner figures of one ``plan``: ``prepare`` as soon as the world is known,
    ``draw`` per planner run, ``finish`` before the outputs are kept (it raises if one failed)."""

    def __init__(self, scenario, world, names: Sequence[str]):
        self.scenario, self.world, self.names = scenario, world, list(names)
        self._pending: list[str] = []
        self._ahead: set[str] = set()  # planners whose roadmap the child has been sent
        self._conn: Any = None
        self._proc: Any = None
        self._frozen = False  # gc.freeze() was called for the child

    # ------------------------------------------------------------------ the two ways
    def prepare(self) -> "Figures":
        if self.names and _can_fork():
            ctx = multiprocessing.get_context("fork")
            parent, child = ctx.Pipe()
            sys.stdout.flush()
            sys.stderr.flush()
            proc = ctx.Process(target=_serve, args=(child, self.scenario, self.world, self.names),
                               name="mavplan-figures", daemon=True)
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
        return self

    def roadmap(self, name: str, roadmap) -> None:
        """``name``'s roadmap, as soon as it is built: the child draws it while the queries run.
        (Drawn here, it would only delay the queries: then it waits for ``draw``.)"""
        if self._conn is None or roadmap is None:
            return
        try:
            self._conn.send(("roadmap", name, FigureRoadmap.of(roadmap)))
            self._ahead.add(name)
        except (OSError, EOFError):
            pass  # the child is gone: draw() says so for the figure

    def draw(self, run, target: str | Path, waypoint_seqs: dict[int, Sequence[int]] | None = None) -> None:
        name = run.results[0].planner if run.results else "planner"
        job = (name, figure_run(run, self.world), str(target), waypoint_seqs)
        if self._conn is not None:
            try:
                # a roadmap the child has already is not sent again (it would wait for the child to
                # finish drawing it before the pipe takes it)
                shown = job[1].without_roadmap() if name in self._ahead else job[1]
                self._conn.send(("figure", name, shown, *job[2:]))
                self._pending.append(str(target))
                return
            except (OSError, EOFError):
                self._stop()
                raise MavplanError(f"{target}: the figure was not drawn (its process ended)") from None
        self._draw_here(*job)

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
        finally:
            self._stop()
        if errors:
            raise MavplanError(errors[0])

    def _stop(self) -> None:
        if self._conn is not None:
            try:
                self._conn.send(None)
            except (OSError, EOFError):
                pass
            self._conn.close()
            self._conn = None
        if self._proc is not None:
            self._proc.join(timeout=5.0)
            if self._proc.is_alive():
                self._proc.kill()
            self._proc = None
        self._thaw()

    def _thaw(self) -> None:
        if self._frozen:
            gc.unfreeze()
            self._frozen = False

    def _draw_here(self, name: str, run: FigureRun, target: str, seqs) -> None:
        from mavplan.plotting import PlannerFigure

        PlannerFigure(self.scenario, self.world, name).finish(run, target, seqs)

    def __enter__(self) -> "Figures":
        return self.prepare()

    def __exit__(self, *exc) -> None:
        self._stop()


def _can_fork() -> bool:
    return sys.platform.startswith("linux") and (os.cpu_count() or 1) > 1 \
        and "fork" in multiprocessing.get_all_start_methods()


def _serve(conn, scenario, world, names: list[str]) -> None:
    """The child: lay out and render each planner's map, then finish the figures sent to it."""
    prepared: dict[str, Any] = {}
    broken = ""
    try:
        from mavplan.plotting import PlannerFigure

        for name in names[:4]:  # beyond a few, a map is laid out when its run comes
            prepared[name] = PlannerFigure(scenario, world, name)
    except Exception as exc:  # noqa: BLE001 - said for each figure asked for
        broken = f"{type(exc).__name__}: {exc}"
    ahead: dict[str, str] = {}  # planner -> why its roadmap could not be drawn ahead
    try:
        while True:
            job = conn.recv()
            if job is None:
                break
            if job[0] == "roadmap":  # no answer: a failure is told with the figure
                _, name, roadmap = job
                if not broken:
                    try:
                        if name not in prepared:
                            prepared[name] = PlannerFigure(scenario, world, name)
                        prepared[name].add_roadmap(roadmap)
                    except Exception as exc:  # noqa: BLE001
                        ahead[name] = f"{type(exc).__name__}: {exc}"
                continue
            _, name, run, target, seqs = job
            if broken or name in ahead:
                conn.send((False, f"{target}: the figure could not be drawn: {broken or ahead.pop(name)}"))
                prepared.pop(name, None)
                continue
            try:
                figure = prepared.pop(name, None) or PlannerFigure(scenario, world, name)
                figure.finish(run, target, seqs)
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


__all__ = ["Figures", "FigureRun", "FigureResult", "figure_run"]
