"""Which score finds a noisy target? (the study behind docs/model.md, "Scoring a
stochastic tree").

    .venv/bin/python benchmarks/study_scoring.py [--replicates 4] [--targets 60]

Not a test. For random 3-leaf targets holding `random` (seed 77, observation seeds
5000 + i), every one of the 165 trees is simulated k times from the observed first
frame, and the best tree under each score is compared with the target: one run, the
distance averaged over k runs (SPEC's replicates), the energy score over k runs, and the
distance to the mean metrics of the k runs.
"""

from __future__ import annotations

import argparse

import numpy as np

from swarmrules.config import SimConfig
from swarmrules.fitness import Normaliser, fitness
from swarmrules.metrics import compute_metrics
from swarmrules.simulation import draw_headings, simulate
from swarmrules.synthetic import observe
from swarmrules.trees import ACTIONS, all_trees, encode_batch, random_trees

RANDOM = ACTIONS.index("random")


def scores(target, seed: int, k: int, cfg: SimConfig) -> dict[str, bool]:
    obs = observe(target, cfg, seed=seed)
    observed = compute_metrics(obs.positions)
    trees = all_trees(3)
    heads = np.stack(
        [draw_headings(np.random.default_rng(s), cfg.ticks, cfg.agents) for s in range(k)]
    )
    leaves = np.repeat(encode_batch(trees), k, axis=0)
    init = np.broadcast_to(obs.positions[0], (len(leaves), cfg.agents, 2)).copy()
    pos = simulate(leaves, init, np.tile(heads, (len(trees), 1, 1)), cfg)
    m = compute_metrics(pos).reshape(len(trees), k, *observed.shape)
    norm = Normaliser.fit(m[:, 0])
    d = fitness(observed, m.reshape(-1, *observed.shape), norm).reshape(len(trees), k)
    z = norm.apply(m)
    i, j = np.triu_indices(k, 1)
    spread = np.sqrt(((z[:, i] - z[:, j]) ** 2).sum(axis=(2, 3))).mean(axis=1)
    found = {
        "one run": d[:, 0],
        "distance averaged": d.mean(axis=1),
        "energy score": d.mean(axis=1) - 0.5 * spread,
        "distance to mean metrics": fitness(observed, m.mean(axis=1), norm),
    }
    return {
        name: trees[int(np.argmin(f))].canonical == target.canonical for name, f in found.items()
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--replicates", type=int, default=4)
    parser.add_argument("--targets", type=int, default=60)
    args = parser.parse_args()
    cfg = SimConfig()
    noisy = [
        (i, t) for i, t in enumerate(random_trees(77, 10 * args.targets, 3)) if RANDOM in t.leaves
    ][: args.targets]
    totals: dict[str, int] = {}
    for i, target in noisy:
        for name, ok in scores(target, 5000 + i, args.replicates, cfg).items():
            totals[name] = totals.get(name, 0) + ok
    print(f"{len(noisy)} targets holding random, k = {args.replicates} runs per tree")
    for name, ok in totals.items():
        print(f"  {name:<26} {ok}/{len(noisy)} true tree best")


if __name__ == "__main__":
    main()
