"""One extraction's batches on a Dask cluster (``extract --scheduler``).

Every batch an ``Evaluator`` simulates and measures goes through ``measure``: here, or,
inside ``on_cluster(client, address)``, cut into one piece per thread of the cluster and
sent to its workers. A run depends only on its own tree, start and headings (a batch
equals a loop of single runs, bit for bit), so the metrics are those of a local run
whatever the pieces or the workers that ran them. The search, the sensing fit, the
validation and the verdict all score through an ``Evaluator``; the report's one run of
the chosen tree, for its animation, stays local.
"""

from __future__ import annotations

import contextlib
import contextvars
import time
from collections.abc import Iterator

import numpy as np

from swarmrules.config import SimConfig
from swarmrules.errors import InputError
from swarmrules.metrics import compute_metrics
from swarmrules.simulation import simulate

__all__ = ["measure", "on_cluster", "run_batch"]

_CLUSTER: contextvars.ContextVar = contextvars.ContextVar("swarmrules_cluster", default=None)


def run_batch(
    rows: np.ndarray, init: np.ndarray, headings: np.ndarray, config: SimConfig, sensing: float
) -> np.ndarray:
    """Metrics (runs, frames, 9) of the runs of encoded trees ``rows`` (runs, leaves) from
    ``init`` (runs, agents, 2) under ``headings`` (runs, ticks, agents); the positions
    are freed on return."""
    pos = simulate(rows, init, headings, config)
    return compute_metrics(pos, sensing_distance=sensing, period=config.period)


@contextlib.contextmanager
def on_cluster(client, address: str) -> Iterator[None]:
    """Within the block, ``measure`` sends its batches to the Dask ``client``."""
    token = _CLUSTER.set((client, address))
    try:
        yield
    finally:
        _CLUSTER.reset(token)


def _pieces(runs: int, threads: int) -> list[slice]:
    size = -(-runs // max(1, threads))
    return [slice(i, min(i + size, runs)) for i in range(0, runs, size)]


def measure(
    rows: np.ndarray, init: np.ndarray, headings: np.ndarray, config: SimConfig, sensing: float
) -> np.ndarray:
    """``run_batch`` here, or on the cluster set by ``on_cluster`` (the same bits)."""
    cluster = _CLUSTER.get()
    if cluster is None:
        return run_batch(rows, init, headings, config, sensing)
    client, address = cluster
    try:
        threads = sum(client.nthreads().values())
        futures = [
            client.submit(run_batch, rows[s], init[s], headings[s], config, sensing, pure=False)
            for s in _pieces(len(rows), threads)
        ]
        parts = _gather(client, futures, address)
    except InputError:
        raise
    except Exception as exc:  # the scheduler or every worker lost: nothing is written
        raise InputError(
            f"lost the Dask scheduler or its workers at {address} during the extraction"
            f" ({type(exc).__name__}); run it again, or without --scheduler"
        ) from None
    return np.concatenate(parts)


_POLL = 1.0  # seconds between two questions to the scheduler while a batch runs


def _gather(client, futures, address: str) -> list:
    """The futures' results. Dask waits for ever for workers that have all gone, so
    while the batch runs the scheduler is asked every second how many workers it has:
    none for ``dask_timeout()`` seconds (``SWARMRULES_DASK_TIMEOUT``) ends the
    extraction with an InputError, before anything is written."""
    from distributed import wait

    from swarmrules.experiments.runner import _workers, dask_timeout  # no import cycle

    timeout = dask_timeout()
    idle = time.monotonic()
    while True:
        try:
            wait(futures, timeout=_POLL)
            return client.gather(futures)
        except TimeoutError:
            pass
        workers = _workers(client, _POLL)  # None: the scheduler does not answer
        if workers:
            idle = time.monotonic()
        elif time.monotonic() - idle > timeout:
            if workers is None:
                raise OSError("no answer from the scheduler")  # measure's error line
            raise InputError(
                f"every Dask worker of the scheduler at {address} is gone (none for"
                f" {timeout:g} s) during the extraction; nothing was written: start workers"
                " and run the same command again, or run it without --scheduler"
            )
