"""Where runs execute: in this process, in a process pool or on a Dask cluster, with a progress bar.

run_specs() hands every RunSpec to mavplan.bench.runs.execute wherever it runs and gives the
records back in spec order, with an Execution saying how the sweep ran.
"""

from __future__ import annotations

import multiprocessing
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Callable, Sequence

from mavplan.bench.runs import BenchError, RunRecord, RunSpec, execute
from mavplan.progress import Progress  # noqa: F401  (re-exported: mavplan.bench.Progress)

EXECUTORS = ("process", "dask")
DASK_HINT = "pip install -e '.[dask]'"


# ------------------------------------------------------------------------------ executors


@dataclass
class Execution:
    """How a sweep ran, for the report's metadata."""

    executor: str
    workers: int
    scheduler: str | None
    wall_s: float


def run_specs(specs: Sequence[RunSpec], workers: int = 1, executor: str = "process", scheduler: str | None = None,
              progress: Progress | None = None) -> tuple[list[RunRecord], Execution]:
    """Execute every spec; records come back in spec order whatever ran where."""
    if executor not in EXECUTORS:
        raise BenchError(f"--executor: expected one of {', '.join(EXECUTORS)}, got {executor!r}")
    if workers < 1:
        raise BenchError(f"--workers: must be at least 1, got {workers}")
    if scheduler and executor != "dask":
        raise BenchError("--scheduler: only with --executor dask")
    t0 = time.perf_counter()
    tick = progress.update if progress else (lambda n=1: None)
    if executor == "dask":
        out, address, workers = _run_dask(specs, workers, scheduler, tick)
    elif workers == 1:
        out, address = [], None
        for spec in specs:
            out.append(execute(spec))
            tick()
    else:
        workers = min(workers, len(specs))  # what ran, not what was asked for
        out, address = (_run_processes(specs, workers, tick) if workers > 1 else [execute(s) for s in specs]), None
    records = [r for batch in out for r in batch]
    return records, Execution(executor, workers, address, time.perf_counter() - t0)


def _run_processes(specs: Sequence[RunSpec], workers: int, tick: Callable[[], None]) -> list[list[RunRecord]]:
    # fork: workers start in milliseconds with everything imported; elsewhere the default.
    context = multiprocessing.get_context("fork") if sys.platform.startswith("linux") else None
    out: list[list[RunRecord] | None] = [None] * len(specs)
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        futures = {pool.submit(execute, spec): i for i, spec in enumerate(specs)}
        try:
            for future in as_completed(futures):
                out[futures[future]] = future.result()
                tick()
        except BaseException:
            for future in futures:
                future.cancel()
            raise
    return out  # type: ignore[return-value]


def dask_modules():
    """dask.distributed's Client and LocalCluster, or a one-line error saying how to install them."""
    try:
        from dask.distributed import Client, LocalCluster, as_completed as dask_as_completed
    except ImportError:
        raise BenchError(f"--executor dask needs dask.distributed, which is not installed: {DASK_HINT}") from None
    return Client, LocalCluster, dask_as_completed


def _run_dask(specs: Sequence[RunSpec], workers: int, scheduler: str | None,
              tick: Callable[[], None]) -> tuple[list[list[RunRecord]], str, int]:
    """Runs on a Dask cluster (an existing one at ``scheduler``, else a local one of ``workers``)."""
    Client, LocalCluster, dask_as_completed = dask_modules()
    import logging

    cluster = None
    try:
        if scheduler:
            client = Client(scheduler, timeout="10s")
        else:
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=logging.ERROR)
            client = Client(cluster)
    except (OSError, TimeoutError) as exc:
        raise BenchError(f"--scheduler {scheduler}: cannot reach the Dask scheduler ({exc})") from None
    except ValueError as exc:  # e.g. "missing port number in address"
        raise BenchError(f"--scheduler {scheduler!r}: not a Dask scheduler address, e.g. tcp://host:8786 "
                         f"({exc})") from None
    try:
        address = scheduler or "LocalCluster"
        n_workers = len(client.scheduler_info().get("workers", {})) or workers
        futures = client.map(execute, list(specs), pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        out: list[list[RunRecord] | None] = [None] * len(specs)
        for future in dask_as_completed(futures):
            out[index[future.key]] = future.result()
            tick()
        return out, address, n_workers  # type: ignore[return-value]
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
