"""The verdict pooled against one seed set at a time (issue 13), on one big swarm.

A planted tree is observed (``--agents`` at the paper's density, ``--ticks`` ticks),
searched briefly (``--generations``; the verdict's cost does not depend on how well),
then judged three times in the same process with the report's defaults: sequential
and pooled (the default: alternatives settled at the looks), pooled on every seed set
(``PooledRuns``, the tree without `random` simulated once) and one seed set at a
time, as before. Prints each one's wall and CPU seconds and runs, whether the last two
are equal bit for bit (every score, the fidelity's runs and the animation's positions)
and whether the sequential one equals them on the seed sets it scores.

    nice -n 10 .venv/bin/python benchmarks/bench_verdict_pool.py [--agents 1000]
        [--ticks 100] [--tree "A S R"] [--generations 3] [--seed 3]
"""

from __future__ import annotations

import argparse
import math
import time
from unittest import mock

import numpy as np

from swarmrules.config import SearchConfig, SimConfig
from swarmrules.report import assess, confidence
from swarmrules.search import extract
from swarmrules.search.evaluator import Evaluator
from swarmrules.synthetic import observe
from swarmrules.trees import parse_tree


def timed(result, obs, pooled: bool, sequential: bool = False):
    """(assessment, wall s, CPU s, runs simulated) of the report's verdict."""
    runs = []
    original = Evaluator.__init__

    def counted(self, *args, **kw):
        original(self, *args, **kw)
        runs.append(self)

    poolable = confidence._poolable if pooled else (lambda _e: False)
    with (
        mock.patch.object(Evaluator, "__init__", counted),
        mock.patch.object(confidence, "_poolable", poolable),
    ):
        wall, cpu = time.perf_counter(), time.process_time()
        judged = assess(result, obs, sequential=sequential)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    return judged, wall, cpu, sum(e.runs for e in runs) + (0 if pooled else 1)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--agents", type=int, default=1000)
    p.add_argument("--ticks", type=int, default=100)
    p.add_argument("--tree", default="A S R")
    p.add_argument("--generations", type=int, default=3)
    p.add_argument("--seed", type=int, default=3)
    args = p.parse_args()
    side = 8.0 * math.sqrt(args.agents / 20)  # the paper's density: 20 agents in 8 x 8 m
    sim = SimConfig(agents=args.agents, ticks=args.ticks, arena=(side, side))
    obs = observe(parse_tree(args.tree), sim, seed=args.seed)
    result = extract(obs, SearchConfig(generations=args.generations, seed=args.seed), sim)
    print(f"{args.agents} agents x {args.ticks} ticks, {args.tree}: found {result.tree.text}")
    out = {}
    for name, pooled, sequential in (("sequential", True, True), ("pooled", True, False)):
        out[name] = report(name, *timed(result, obs, pooled, sequential))
    out["alone"] = report("alone", *timed(result, obs, False))
    a, b, s = out["pooled"], out["alone"], out["sequential"]
    same = (
        all(
            np.array_equal(x.scores, y.scores)
            for x, y in zip(a.confidence.alternatives, b.confidence.alternatives, strict=True)
        )
        and np.array_equal(a.run_metrics, b.run_metrics)
        and np.array_equal(a.run_positions, b.run_positions)
        and a.confidence.to_dict() == b.confidence.to_dict()
    )
    print(f"verdict {a.confidence.verdict!r}; pooled == alone bit for bit: {same}")
    prefix = all(
        np.array_equal(x.scores, y.scores[: len(x.scores)])
        and (len(x.scores) < len(y.scores) or x.to_dict() == y.to_dict())
        for x, y in zip(s.confidence.alternatives, a.confidence.alternatives, strict=True)
    ) and np.array_equal(s.run_metrics, a.run_metrics)
    settled = [len(x.scores) for x in s.confidence.alternatives]
    print(
        f"sequential verdict {s.confidence.verdict!r}, seed sets per tree {settled}; "
        f"equal to pooled on the seed sets it scores: {prefix}"
    )


def report(name: str, judged, wall: float, cpu: float, runs: int):
    print(f"{name:10s}  wall {wall:6.1f} s  CPU {cpu:6.1f} s  runs {runs}")
    return judged


if __name__ == "__main__":
    main()
