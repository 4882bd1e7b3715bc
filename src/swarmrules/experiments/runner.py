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

import asyncio
import concurrent.futures
import contextlib
import logging
import math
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
from swarmrules.observation import locked_folder

__all__ = ["RunReport", "run_benchmark", "batch_size", "default_workers", "execute"]

WORKER_MODULE = "swarmrules.experiments.worker"
CONNECT_TIMEOUT = 10.0  # seconds to reach a Dask scheduler
DASK_TIMEOUT = 60.0  # seconds a cluster may run nothing before the run stops
_POLL = 1.0  # seconds between two questions to an idle scheduler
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


def dask_timeout() -> float:
    """Seconds a Dask cluster may run nothing (no worker, or its scheduler unreachable)
    before the run stops: ``SWARMRULES_DASK_TIMEOUT``, default 60."""
    text = os.environ.get("SWARMRULES_DASK_TIMEOUT", "")
    try:
        value = float(text) if text else DASK_TIMEOUT
    except ValueError:
        value = -1.0
    if not (math.isfinite(value) and value > 0):
        raise InputError(f"SWARMRULES_DASK_TIMEOUT must be a positive number of seconds: {text!r}")
    return value


@contextlib.contextmanager
def quiet_dask(verbose: bool) -> Iterator[None]:
    """Keep Dask's own logging (reconnection attempts, worker tracebacks) off stderr for
    the block, unless ``verbose``: what matters reaches the user as one `error:` line."""
    if verbose:
        yield
        return
    # distributed configures a level per child logger (distributed.client, ...), so one
    # switch for every logger is the only reliable one; swarmrules itself does not log.
    previous = logging.root.manager.disable
    logging.disable(logging.CRITICAL)
    try:
        yield
    finally:
        logging.disable(previous)


def connect(address: str, timeout: float):
    """A Dask client of the scheduler at ``address`` with at least one worker; InputError
    otherwise (after ``timeout`` seconds at most)."""
    try:
        from distributed import Client
    except ImportError as exc:
        raise InputError(f"--scheduler needs dask distributed: {exc}") from None
    try:
        client = Client(address, timeout=min(CONNECT_TIMEOUT, timeout))
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
    try:
        client.wait_for_workers(1, timeout=timeout)
    except (TimeoutError, OSError) as exc:
        client.close()
        if isinstance(exc, TimeoutError):
            raise InputError(
                f"no Dask workers are connected to the scheduler at {address} (waited"
                f" {timeout:g} s); start some with 'dask worker {address}'"
            ) from None
        raise _lost(address) from None
    except BaseException:
        client.close()
        raise
    return client


def _lost(address: str) -> InputError:
    return InputError(
        f"lost the Dask scheduler at {address}; every finished target is saved: run the same"
        " command again to resume"
    )


def _workers(client, wait: float) -> int | None:
    """Workers the scheduler knows now; None when it does not answer within ``wait``."""
    try:
        info = client.sync(client.scheduler.identity, callback_timeout=wait)
    except Exception:  # any failure to talk to the scheduler is the same news
        return None
    return len(info.get("workers", {}))


def _dask(
    config: BenchmarkConfig, work: list[Batch], client, address: str, timeout: float
) -> Iterator[dict]:
    """Records from the cluster. Every second without a result, the scheduler is asked
    how many workers it has; none (or no answer) for ``timeout`` seconds stops the run."""
    from distributed import as_completed

    from swarmrules.experiments import worker

    try:
        futures = [client.submit(worker.run_batch, *_payload(config, b), pure=False) for b in work]
        pending = as_completed(futures)
        idle = time.monotonic()
        while not pending.is_empty():
            progressed = False
            for future in pending.next_batch(block=False) if pending.has_ready() else []:
                records = _fetch(future, address)
                if records is None:  # its worker died: recomputed elsewhere, or never
                    pending.add(future)
                    continue
                progressed = True
                yield from records
            if progressed:
                idle = time.monotonic()
                continue
            time.sleep(_POLL)
            workers = _workers(client, _POLL)
            if workers:
                idle = time.monotonic()
            elif time.monotonic() - idle > timeout:
                if workers is None:
                    raise _lost(address)
                raise InputError(
                    f"every Dask worker of the scheduler at {address} is gone (none for"
                    f" {timeout:g} s); finished targets are saved: start workers and run"
                    " the same command again to resume"
                )
    finally:
        with contextlib.suppress(Exception):
            client.close(timeout=2)


def _fetch(future, address: str) -> list[dict] | None:
    """The future's records, or None when they cannot be had within a poll: it is not
    done again yet, or its result sat on a worker that died."""
    if not future.done():
        return None
    try:
        return future.result(timeout=_POLL)
    except TimeoutError:
        return None
    except InputError:
        raise
    except (asyncio.CancelledError, concurrent.futures.CancelledError, OSError) as exc:
        raise _lost(address) from exc
    except Exception as exc:
        if type(exc).__name__ in ("FutureCancelledError", "CommClosedError"):
            raise _lost(address) from exc
        raise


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
        timeout = dask_timeout()
        return _dask(config, work, connect(scheduler, timeout), scheduler, timeout)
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
    another benchmark, foreign files or damaged records, if another run is writing it
    (the folder is locked for the run), or if the Dask cluster cannot be reached.
    """
    start = time.perf_counter()
    ResultStore.open(out, config)  # every check that needs no lock, before the folder exists
    if config.source == "video":
        from swarmrules.experiments.worker import video_available

        why = video_available()
        if why:
            raise InputError(f"--from video: {why}")
    with locked_folder(out):
        store = ResultStore.open(out, config)  # again: another run may have added records
        todo = store.pending
        if only is not None:
            keep = set(only)
            todo = [s for s in todo if s.index in keep]
        if on_start:
            on_start(len(todo))
        records = iter(())
        if todo:  # connects to a Dask cluster now: a bad address leaves no manifest behind
            records = execute(
                config, todo, workers=workers or default_workers(), scheduler=scheduler, batch=batch
            )
        store.prepare()
        computed = 0
        for record in records:
            store.add(record)
            computed += 1
            if on_record:
                on_record(record)
    return RunReport(store, computed, time.perf_counter() - start)
