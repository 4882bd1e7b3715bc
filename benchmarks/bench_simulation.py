"""Benchmark of the batched simulator: swarms simulated per second per core.

Run with one thread to get the per-core figure (SPEC §7)::

    NUMBA_NUM_THREADS=1 .venv/bin/python benchmarks/bench_simulation.py

Not a test. Compilation (or loading the on-disk cache) is timed separately, first. Then a
batch of random 3-leaf trees (leaves uniform with replacement, as in the search's first
generation) is simulated from random initial states, 20 agents, 100 ticks.

Two figures are printed: the wall time of the whole batch (best of ``--repeats``), and
the CPU time of the batch simulated in chunks of ``--chunk`` swarms, each chunk's best of
``--repeats`` summed: on a machine shared with other work the second is the steadier
estimate of what one core does.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=2000)
    parser.add_argument("--chunk", type=int, default=50)
    parser.add_argument("--agents", type=int, default=20)
    parser.add_argument("--ticks", type=int, default=100)
    parser.add_argument("--leaves", type=int, default=3)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--tree", default=None, help="one tree for every row, e.g. 'A,A,A'")
    parser.add_argument("--boundary", default="walls", choices=("walls", "periodic"))
    args = parser.parse_args()

    t0 = time.perf_counter()
    from swarmrules.config import SimConfig
    from swarmrules.simulation import random_initial_positions, simulate, simulate_trees
    from swarmrules.trees import Tree, as_generator, encode_batch, parse_tree, random_trees

    small = SimConfig(agents=3, ticks=2)
    start = [random_initial_positions(0, 3, small)]
    small = SimConfig(agents=3, ticks=2, boundary=args.boundary)
    simulate_trees([Tree((0, 4, 2))], start, [0], small)  # compiles, or loads the cache
    compile_s = time.perf_counter() - t0

    config = SimConfig(agents=args.agents, ticks=args.ticks, boundary=args.boundary)
    rng = as_generator(args.seed)
    if args.tree:
        trees = [parse_tree(args.tree)] * args.batch
    else:
        trees = random_trees(rng, args.batch, args.leaves, cancelling_rule=False)
    leaves = encode_batch(trees)
    initial = np.stack(
        [random_initial_positions(rng, args.agents, config) for _ in range(args.batch)]
    )
    headings = rng.random((args.batch, args.ticks, args.agents)) * (2 * np.pi)

    simulate(leaves[:10], initial[:10], headings[:10], config)  # warm-up
    wall = np.inf
    for _ in range(args.repeats):
        t = time.perf_counter()
        simulate(leaves, initial, headings, config)
        wall = min(wall, time.perf_counter() - t)
    chunks = [slice(k, min(k + args.chunk, args.batch)) for k in range(0, args.batch, args.chunk)]
    best = np.full(len(chunks), np.inf)
    for _ in range(args.repeats):
        for c, rows in enumerate(chunks):
            t = time.process_time()
            simulate(leaves[rows], initial[rows], headings[rows], config)
            best[c] = min(best[c], time.process_time() - t)
    cpu = best.sum()

    threads = os.environ.get("NUMBA_NUM_THREADS", "default")
    what = args.tree or f"random {args.leaves}-leaf trees"
    print(f"import + compile/cache load: {compile_s:.2f} s")
    print(
        f"{args.batch} swarms ({what}) x {args.agents} agents x {args.ticks} ticks, "
        f"{args.boundary}, "
        f"NUMBA_NUM_THREADS={threads}"
    )
    print(f"wall, best of {args.repeats}: {args.batch / wall:,.0f} swarms/s")
    print(
        f"CPU, chunks of {args.chunk}, best of {args.repeats} each: "
        f"{args.batch / cpu:,.0f} swarms/s ({1e6 * cpu / args.batch:.1f} us per swarm)"
    )


if __name__ == "__main__":
    main()
