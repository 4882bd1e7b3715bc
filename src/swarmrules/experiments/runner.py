"""Run a benchmark: every pending target, in parallel, each record saved as it arrives.

Executors (all give the same records, since a record is a function of its target alone):
- one worker: in this process (no start-up cost);
- several: a local ``ProcessPoolExecutor`` whose processes fork from a fork server that
  preloaded the main module and ``swarmrules.experiments.worker`` with
  ``NUMBA_NUM_THREADS=1`` (so imports are paid once, and each worker uses one core);
- a Dask scheduler address: ``client.submit`` / ``as_completed`` on that cluster.

Targets go out in batches (``batch_size``): few enough tasks to keep the per-task cost
negligible, small enough that an interruption loses little and the cores stay balanced.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path

from swarmrules.errors import InputError
from swarmrules.experiments.store import ResultStore
from swarmrules.experiments.targets import BenchmarkConfig, TargetSpec

__all__ = ["RunReport", "run_benchmark", "batch_size", "default_workers", "execute"]

WORKER_MODULE = "swarmrules.experiments.worker"
CONNECT_TIMEOUT = 10.0  # seconds to reach a Dask scheduler
_TRACKER_WARNING = "ignore::UserWarning:multiprocessing.resource_tracker"
Batch = list[TargetSpec]


@dataclass
class RunReport:
    store: ResultStore
    computed: int  # targets computed by this run (the others were already in the folder)
    seconds: float  # wall time of this run


def default_workers() -> int:
    """One worker per core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def batch_size(pending: int, workers: int) -> int:
    """Targets per task: about eight tasks per worker, at most 4 targets each."""
    return max(1, min(4, pending // (8 * max(1, workers))))


def batches(specs: Sequence[TargetSpec], size: int) -> list[Batch]:
    return [list(specs[i : i + size]) for i in range(0, len(specs), size)]


@contextlib.contextmanager
def _environment(**values: str) -> Iterator[None]:
    old = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _local_pool(workers: int) -> ProcessPoolExecutor:
    """Processes forked from a fork server that imported the worker with one numba thread.

    The fork server is started here, with NUMBA_NUM_THREADS=1 in its environment (read by
    numba when the preload imports it); this process's own environment is restored."""
    from multiprocessing import forkserver

    ctx = multiprocessing.get_context("forkserver")
    # "__main__" too: every worker re-imports the parent's main module (for the console
    # script, the whole CLI) unless the fork server already did, once for all of them
    ctx.set_forkserver_preload(["__main__", WORKER_MODULE])
    # The resource tracker starts here too. After Ctrl-C the workers are terminated and
    # it frees their queues' semaphores itself: its warning about them is only noise.
    quiet = ",".join(filter(None, [os.environ.get("PYTHONWARNINGS"), _TRACKER_WARNING]))
    with _environment(NUMBA_NUM_THREADS="1", PYTHONWARNINGS=quiet):
        forkserver.ensure_running()
    from swarmrules.experiments import worker

    return ProcessPoolExecutor(
        max_workers=workers,
        mp_context=ctx,
        initializer=worker.init_worker,
        initargs=(os.getpid(),),
    )


def _payload(config: BenchmarkConfig, batch: Batch) -> tuple[dict, list[dict]]:
    return config.to_dict(), [s.to_dict() for s in batch]


def _in_process(config: BenchmarkConfig, work: list[Batch]) -> Iterator[dict]:
    from swarmrules.experiments import worker

    cfg = config.to_dict()
    for batch in work:
        for spec in batch:  # one target at a time: each record is saved at once
            yield from worker.run_batch(cfg, [spec.to_dict()])


def _pool(config: BenchmarkConfig, work: list[Batch], workers: int) -> Iterator[dict]:
    from swarmrules.experiments import worker

    pool = _local_pool(workers)
    try:
        futures = {pool.submit(worker.run_batch, *_payload(config, b)) for b in work}
        while futures:
            done, futures = wait(futures, return_when=FIRST_COMPLETED)
            for future in done:
                yield from future.result()
    except BaseException:  # an error, Ctrl-C, or the consumer stopped early
        _abandon(pool)
        raise
    pool.shutdown()


def _abandon(pool: ProcessPoolExecutor) -> None:
    """Drop queued batches and stop the running ones now: their targets are lost either
    way (nothing half-done is ever saved), and waiting for them would delay the exit."""
    processes = list((getattr(pool, "_processes", None) or {}).values())  # before shutdown
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.terminate()


def _dask(config: BenchmarkConfig, work: list[Batch], address: str) -> Iterator[dict]:
    try:
        from distributed import Client, as_completed
    except ImportError as exc:
        raise InputError(f"--scheduler needs dask distributed: {exc}") from None
    from swarmrules.experiments import worker

    try:
        client = Client(address, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
    try:
        futures = [client.submit(worker.run_batch, *_payload(config, b), pure=False) for b in work]
        for future in as_completed(futures):
            yield from future.result()
    finally:
        client.close()


def execute(
    config: BenchmarkConfig,
    specs: Sequence[TargetSpec],
    *,
    workers: int = 1,
    scheduler: str | None = None,
    batch: int | None = None,
) -> Iterator[dict]:
    """Records of ``specs``, in the order they finish."""
    size = batch or batch_size(len(specs), workers)
    work = batches(specs, size)
    if scheduler:
        return _dask(config, work, scheduler)
    if workers <= 1 or len(specs) == 1:
        return _in_process(config, work)
    return _pool(config, work, min(workers, len(work)))


def run_benchmark(
    config: BenchmarkConfig,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    batch: int | None = None,
    only: Sequence[int] | None = None,
    on_record: Callable[[dict], object] | None = None,
    on_start: Callable[[int], object] | None = None,
) -> RunReport:
    """Compute the targets of ``config`` that ``out`` does not hold yet; save each record.

    only: restrict this run to these target indices (the rest stay pending).
    on_start(n) is called with the number of targets to compute, on_record(record)
    after each one is saved. Raises InputError before writing anything if ``out`` holds
    another benchmark, foreign files or damaged records.
    """
    start = time.perf_counter()
    store = ResultStore.open(out, config)
    if config.source == "video":
        from swarmrules.experiments.worker import video_available

        why = video_available()
        if why:
            raise InputError(f"--from video: {why}")
    todo = store.pending
    if only is not None:
        keep = set(only)
        todo = [s for s in todo if s.index in keep]
    if on_start:
        on_start(len(todo))
    store.prepare()
    computed = 0
    if todo:
        for record in execute(
            config, todo, workers=workers or default_workers(), scheduler=scheduler, batch=batch
        ):
            store.add(record)
            computed += 1
            if on_record:
                on_record(record)
    return RunReport(store, computed, time.perf_counter() - start)
