"""Memory before the work: what an extraction holds at its peak, and a budget for it.

A search keeps, for the whole run, the observation (a few copies: as read, cleaned,
resampled), the heading streams of its replicates, and the metrics of its first batch
(they fix the normalisation); while scoring a tree it holds the replicates' metrics and
the energy score's pairwise differences; the verdict keeps one tree's runs on every
fresh seed set. Those are the floor. On top of it the simulator's positions, by far the
largest array, scale with how many runs are simulated at once, so the Evaluator sizes
its batches to the budget that is left (``runs_per_batch``): a batch split in two gives
the same numbers bit for bit (batch equals loop). What does not fit even one run at a
time is refused before anything is computed, with the estimate in the message.

The budget is ``swarmrules.resources.budget_bytes()`` (``SWARMRULES_MEMORY_GB``, 3 GB).
"""

from __future__ import annotations

from swarmrules.errors import InputError
from swarmrules.resources import budget_bytes, gigabytes

__all__ = [
    "extraction_floor",
    "run_bytes",
    "runs_per_batch",
    "check_extraction",
    "check_trajectory",
]

_F8 = 8  # bytes of a float64
_CHANNELS = 9
_OBS_COPIES = 4  # as read, cleaned, resampled, and a contiguous copy for the metrics
_BASE = 300 * 2**20  # the interpreter, numpy, numba and their compiled code


def run_bytes(frames: int, agents: int) -> int:
    """One simulated run: its positions (frames, agents, 2) and metrics (frames, 9), and
    what a batch copies per run: its heading stream (ticks, agents), gathered from the
    replicates', with the simulator's finiteness mask of it (a byte each), and two copies
    of its start (agents, 2). The heading copy is half the positions' size: left out, a
    batch of 10,000 agents overran the 3 GB budget (3.3 GB)."""
    ticks = max(frames - 1, 0)
    start = 2 * agents * 2 * _F8
    return frames * (agents * 2 + _CHANNELS) * _F8 + ticks * agents * (_F8 + 1) + start


def extraction_floor(
    frames: int,
    agents: int,
    replicates: int,
    first_batch: int,
    *,
    alternatives: int = 5,
    seeds: int = 16,
) -> int:
    """Bytes an extraction holds whatever its batch size (see the module doc).

    first_batch: trees in the first batch (the population, or every tree for the
    exhaustive search); alternatives and seeds: the verdict's (0 to leave it out)."""
    k = replicates
    metrics = frames * _CHANNELS * _F8
    observation = _OBS_COPIES * frames * agents * 2 * _F8 + metrics
    headings = k * frames * agents * _F8
    first = 2 * first_batch * k * metrics  # the runs' metrics, and their concatenation
    scoring = (k * (k - 1) // 2 + 3 * k) * metrics  # pairwise differences, temporaries
    verdict = (seeds * k + 2 * alternatives * k) * metrics if alternatives else 0
    return _BASE + observation + headings + max(first, verdict) + scoring


def runs_per_batch(frames: int, agents: int, floor: int, budget: int | None = None) -> int:
    """Runs simulated at once so that the floor and one batch fit the budget (>= 1)."""
    left = (budget_bytes() if budget is None else budget) - floor
    return max(1, left // run_bytes(frames, agents))


def check_extraction(
    frames: int,
    agents: int,
    replicates: int,
    first_batch: int,
    *,
    what="this extraction",
    **verdict: int,
) -> int:
    """Raise InputError, naming the estimate, unless an extraction fits the budget; else
    the runs per batch it will use. ``verdict``: alternatives and seeds, as for the floor."""
    floor = extraction_floor(frames, agents, replicates, first_batch, **verdict)
    need, budget = floor + run_bytes(frames, agents), budget_bytes()
    if need > budget:
        raise InputError(
            f"{what} needs about {gigabytes(need)} of memory ({frames:,} frames x {agents}"
            f" agents, {first_batch} trees x {replicates} runs in the first batch), more than"
            f" the {gigabytes(budget)} budget; shorten the trajectory (or resample it onto a"
            " longer --tick), lower --population or --replicates, or raise"
            " SWARMRULES_MEMORY_GB"
        )
    return runs_per_batch(frames, agents, floor, budget)


def check_trajectory(frames: int, agents: int, copies: int, what: str) -> None:
    """Raise InputError unless ``copies`` trajectories of this size, and their metrics,
    fit the budget (for the commands that hold one trajectory: simulate, metrics)."""
    need = _BASE + copies * run_bytes(frames, agents)
    budget = budget_bytes()
    if need > budget:
        raise InputError(
            f"{what} needs about {gigabytes(need)} of memory ({frames:,} frames x {agents}"
            f" agents), more than the {gigabytes(budget)} budget; raise SWARMRULES_MEMORY_GB"
        )
