"""Batched, cached fitness of candidate trees against one observation.

Within one run every candidate shares the initial state(s) and the random heading
streams (common random numbers), so a tree's fitness depends only on its multiset of
leaves and each multiset is simulated once. The first batch evaluated fixes the
normalisation (SPEC §4).

Scores (docs/model.md, "Scoring a stochastic tree"):
- ``distance``: the paper's distance, averaged over the k replicate runs;
- ``energy``: the energy score, mean_j d(O, A_j) − ½ mean_{j<l} d(A_j, A_l). It is a
  proper scoring rule: in expectation the true tree scores best even when its runs are
  noisy, whereas a plain distance favours deterministic look-alikes of a noisy tree.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from swarmrules.config import SimConfig
from swarmrules.fitness import Normaliser, fitness
from swarmrules.search.cluster import measure
from swarmrules.search.memory import extraction_floor, runs_per_batch
from swarmrules.trees import ACTIONS, Tree, encode_batch

__all__ = ["Evaluator"]

_RANDOM = ACTIONS.index("random")


def _slices(n: int, size: int) -> list[slice]:
    return [slice(i, min(i + size, n)) for i in range(0, n, size)]


class Evaluator:
    """Fitness of trees: simulate every needed replicate in one call, measure, compare.

    observed: (frames, 9) metrics of the observation; initial: (I, agents, 2) with I = 1
    (shared start) or I = k (one start per replicate); headings: (k, ticks, agents).
    max_runs: runs simulated at once (default: what the memory budget leaves, see
    ``search.memory``); any value gives the same fitness bit for bit. metric_sensing: the
    centre distance of the local-density channel (default: the config's sensing distance;
    fixed apart from it when the sensing range is fitted).
    """

    def __init__(
        self,
        observed,
        initial,
        headings,
        config: SimConfig,
        score="energy",
        max_runs=None,
        metric_sensing=None,
    ):
        self.metric_sensing = (
            config.sensing_distance if metric_sensing is None else float(metric_sensing)
        )
        self.observed = observed
        self.initial = initial
        self.headings = headings
        self.config = config
        self.score = score
        self.norm: Normaliser | None = None
        self.cache: dict[tuple[int, ...], float] = {}
        self.hits = 0
        self.runs = 0  # simulations run, replicates included
        if max_runs is None:
            k, ticks, agents = headings.shape
            floor = extraction_floor(ticks + 1, agents, k, first_batch=50)
            max_runs = runs_per_batch(ticks + 1, agents, floor)
        self.max_runs = int(max_runs)

    @property
    def evaluations(self) -> int:
        """Distinct trees simulated so far."""
        return len(self.cache)

    def replicates(self, tree: Tree) -> int:
        """Runs a tree needs: one if nothing random differs between its replicates."""
        stochastic = _RANDOM in tree.leaves or len(self.initial) > 1
        return len(self.headings) if stochastic else 1

    def run_rows(self, trees: Sequence[Tree]) -> tuple[np.ndarray, np.ndarray, list[int]]:
        """(encoded tree (runs, leaves), replicate (runs,), runs per tree) of the runs
        the trees need: replicate r starts from ``initial[r % I]`` under ``headings[r]``."""
        counts = [self.replicates(t) for t in trees]
        rows = np.repeat(encode_batch(trees), counts, axis=0)
        reps = np.concatenate([np.arange(c) for c in counts])
        return rows, reps, counts

    def simulate_metrics(self, trees: Sequence[Tree]) -> list[np.ndarray]:
        """Metrics of each tree's replicate runs: a list of (runs, frames, 9)."""
        rows, reps, counts = self.run_rows(trees)
        init = self.initial[reps % len(self.initial)]
        m = np.concatenate(
            [self._batch(rows[s], init[s], reps[s]) for s in _slices(len(rows), self.max_runs)]
        )
        self.runs += len(rows)
        return np.split(m, np.cumsum(counts)[:-1])

    def _batch(self, rows: np.ndarray, init: np.ndarray, reps: np.ndarray) -> np.ndarray:
        """Metrics (runs, frames, 9) of one batch, here or on the cluster of
        ``cluster.on_cluster``; its positions are freed on return."""
        return measure(rows, init, self.headings[reps], self.config, self.metric_sensing)

    def score_runs(self, runs: np.ndarray) -> float:
        """The score of one tree from the metrics of its runs (runs, frames, 9)."""
        return self._score(runs)

    def _score(self, runs: np.ndarray) -> float:
        d = fitness(self.observed, runs, self.norm)
        if self.score == "distance" or len(runs) == 1:
            return float(d.mean())
        z = self.norm.apply(runs)
        i, j = np.triu_indices(len(runs), 1)
        spread = np.sqrt(((z[i] - z[j]) ** 2).sum(axis=(1, 2)))
        return float(d.mean() - 0.5 * spread.mean())

    def scores_and_metrics(self, trees: Sequence[Tree]) -> tuple[np.ndarray, list[np.ndarray]]:
        """Fitness of each tree and the metrics of its runs, from one simulation of each
        (uncached; the scores are those ``__call__`` gives)."""
        metrics = self.simulate_metrics(trees)
        if self.norm is None:
            self.norm = Normaliser.fit(np.concatenate(metrics))
        return np.array([self._score(runs) for runs in metrics]), metrics

    def __call__(self, trees: Sequence[Tree]) -> np.ndarray:
        """Fitness of each tree (lower is better), (len(trees),)."""
        fresh = list({t.canonical: t for t in trees if t.canonical not in self.cache}.values())
        self.hits += len(trees) - len(fresh)
        if fresh:
            scores, _ = self.scores_and_metrics(fresh)
            self.cache.update(zip((t.canonical for t in fresh), scores.tolist(), strict=True))
        return np.array([self.cache[t.canonical] for t in trees])

    def ranking(self, top: int | None = None) -> list[tuple[Tree, float]]:
        """Distinct trees evaluated so far, best first (ties in canonical order)."""
        items = sorted(self.cache.items(), key=lambda kv: (kv[1], kv[0]))
        return [(Tree(k), f) for k, f in items[:top]]
