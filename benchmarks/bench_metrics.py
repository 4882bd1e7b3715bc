"""Benchmark of the swarm metrics: trajectories measured per second.

Run with one thread to get the per-core figure (SPEC §7)::

    NUMBA_NUM_THREADS=1 .venv/bin/python benchmarks/bench_metrics.py

Not a test. Compilation (or loading the on-disk cache) is timed separately, first.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np


def _random_walks(batch: int, frames: int, agents: int, seed: int) -> np.ndarray:
    """Bounded random walks in an 8 m arena, 1 m steps: stands in for simulator output."""
    rng = np.random.default_rng(seed)
    start = rng.uniform(0.25, 7.75, size=(batch, 1, agents, 2))
    angle = rng.uniform(0.0, 2 * np.pi, size=(batch, frames - 1, agents))
    steps = np.stack([np.cos(angle), np.sin(angle)], axis=-1)
    pos = np.concatenate([start, start + np.cumsum(steps, axis=1)], axis=1)
    return np.clip(pos, 0.25, 7.75)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=2000)
    parser.add_argument("--frames", type=int, default=101)
    parser.add_argument("--agents", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()

    t0 = time.perf_counter()
    from swarmrules.metrics import compute_metrics

    compute_metrics(_random_walks(2, 3, 3, 0))
    compile_s = time.perf_counter() - t0

    pos = _random_walks(args.batch, args.frames, args.agents, 1)
    compute_metrics(pos)  # warm-up
    best = np.inf
    for _ in range(args.repeats):
        t = time.perf_counter()
        compute_metrics(pos)
        best = min(best, time.perf_counter() - t)
    rate = args.batch / best
    threads = os.environ.get("NUMBA_NUM_THREADS", "default")
    print(f"import + compile/cache load: {compile_s:.2f} s")
    print(
        f"{args.batch} trajectories x {args.frames} frames x {args.agents} agents, "
        f"NUMBA_NUM_THREADS={threads}: best of {args.repeats} {best * 1e3:.1f} ms"
    )
    print(f"{rate:,.0f} trajectories/s ({1e6 / rate:.1f} us per trajectory)")


if __name__ == "__main__":
    main()
