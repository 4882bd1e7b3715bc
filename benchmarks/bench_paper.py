"""Timing of the paper's whole evaluation (SPEC §7): 100 targets, GA defaults.

Not a test. Runs, each in a fresh temporary folder, the benchmark as the command line does
(compute, summary, figures), and prints the wall seconds of each part::

    .venv/bin/python benchmarks/bench_paper.py              # 3 leaves, then 6 leaves
    .venv/bin/python benchmarks/bench_paper.py --leaves 3 --protocol paper --score distance

First, one small extraction loads the numba cache (or compiles it), timed apart. The
workers are forked from a fork server that preloads the worker module, so their start-up
is part of the timed run. The load average is printed too: on a shared machine other
processes take cores, and the wall time grows accordingly.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time


def warm_up() -> float:
    """Load (or compile) every kernel an extraction uses; seconds taken."""
    t0 = time.perf_counter()
    from swarmrules.config import SearchConfig, SimConfig
    from swarmrules.search import extract
    from swarmrules.synthetic import observe
    from swarmrules.trees import parse_tree

    sim = SimConfig(agents=5, ticks=5)
    extract(observe(parse_tree("A R S"), sim, 0), SearchConfig(population=4, generations=2), sim)
    return time.perf_counter() - t0


def timed_run(args, leaves: int) -> dict:
    from swarmrules.cli.benchmark_cmd import write_outputs
    from swarmrules.config import SearchConfig
    from swarmrules.experiments.runner import run_benchmark
    from swarmrules.experiments.targets import BenchmarkConfig

    replicates = args.replicates or (4 if args.score == "energy" else 1)
    config = BenchmarkConfig(
        targets=args.targets,
        seed=args.seed,
        search=SearchConfig(
            leaves=leaves,
            protocol=args.protocol,
            score=args.score,
            replicates=replicates,
            novelty=not args.no_novelty,
        ),
    )
    with tempfile.TemporaryDirectory(prefix="bench-paper-") as tmp:
        t0 = time.perf_counter()
        report = run_benchmark(config, tmp, workers=args.workers, batch=args.batch)
        t1 = time.perf_counter()
        summary = write_outputs(report)
        t2 = time.perf_counter()
    return {
        "leaves": leaves,
        "compute_s": t1 - t0,
        "outputs_s": t2 - t1,
        "total_s": t2 - t0,
        "target_cpu_s": summary["target_seconds"],
        "exact": summary["exact"],
        "mean_jaccard": summary["mean_jaccard"],
        "multiset_exact": summary["multiset_exact"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--leaves", type=int, nargs="+", default=[3, 6])
    parser.add_argument("--targets", type=int, default=100)
    parser.add_argument("--protocol", default="observed", choices=("observed", "paper"))
    parser.add_argument("--score", default="energy", choices=("energy", "distance"))
    parser.add_argument("--replicates", type=int, default=None)
    parser.add_argument("--no-novelty", action="store_true", help="the paper's GA")
    parser.add_argument("--workers", type=int, default=None, help="default: one per core")
    parser.add_argument("--batch", type=int, default=None, help="targets per task")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    print(f"cores: {len(os.sched_getaffinity(0))}, load average: {os.getloadavg()[0]:.2f}")
    print(f"numba cache load / compilation: {warm_up():.2f} s")
    for leaves in args.leaves:
        r = timed_run(args, leaves)
        print(
            f"{args.targets} targets, {leaves} leaves, {args.protocol}/{args.score}: "
            f"compute {r['compute_s']:.2f} s + summary and figures {r['outputs_s']:.2f} s = "
            f"{r['total_s']:.2f} s wall (per-target sum {r['target_cpu_s']:.1f} s); "
            f"exact {r['exact']}, mean J {r['mean_jaccard']:.3f}, "
            f"multiset exact {r['multiset_exact']}; load {os.getloadavg()[0]:.2f}"
        )


if __name__ == "__main__":
    main()
