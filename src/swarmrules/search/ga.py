"""The paper's genetic algorithm over fixed-length Sequence trees, ask/tell style.

The GA never simulates anything: `ask()` hands out a generation, `tell()` takes its
fitness (lower is better), so one generation is one batched evaluation anywhere.
A population is an int array (population, leaves) of action indices; every operator
works on a whole generation at once.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from swarmrules.config import SearchConfig
from swarmrules.trees import N_ACTIONS, Tree

__all__ = ["GeneticAlgorithm", "genetic_search", "tournaments", "crossover", "mutate"]

Evaluate = Callable[[list[Tree]], np.ndarray]  # trees -> fitness, lower is better
Progress = Callable[[int, int, float], None]  # (step, total, best fitness so far)


def tournaments(rng: np.random.Generator, fitness: np.ndarray, size: int, count: int):
    """Winners of `count` tournaments, each among `size` distinct random entrants."""
    keys = rng.random((count, len(fitness)))
    entrants = np.argpartition(keys, size - 1, axis=1)[:, :size]  # a random subset
    return entrants[np.arange(count), np.argmin(fitness[entrants], axis=1)]


def crossover(rng: np.random.Generator, a: np.ndarray, b: np.ndarray, rate: float):
    """One-point crossover of parent pairs (pairs, leaves): with probability `rate` a
    pair swaps its tails after a cut in 1..L-1. Returns the two children arrays."""
    a, b = a.copy(), b.copy()
    pairs, leaves = a.shape
    if leaves < 2:
        return a, b
    swap = (rng.random(pairs) < rate)[:, None] & (
        np.arange(leaves)[None, :] >= rng.integers(1, leaves, pairs)[:, None]
    )
    a[swap], b[swap] = b[swap], a[swap]  # boolean indexing copies
    return a, b


def mutate(rng: np.random.Generator, children: np.ndarray, rate: float) -> np.ndarray:
    """With probability `rate` a child has one random leaf changed to another action."""
    out = children.copy()
    rows = np.flatnonzero(rng.random(len(out)) < rate)
    pos = rng.integers(out.shape[1], size=len(rows))
    new = rng.integers(N_ACTIONS - 1, size=len(rows))
    old = out[rows, pos]
    out[rows, pos] = new + (new >= old)  # skip the current action: uniform over the others
    return out


def mutate_one(rng: np.random.Generator, child: np.ndarray) -> None:
    """``mutate(rng, child[None], 1.0)`` in place, drawing the same numbers from ``rng``
    (scalar draws give the values of size-1 draws), at a third of the cost: the novelty
    loop calls it thousands of times a search, where numpy's per-call overhead dominated."""
    rng.random()  # the rate draw: always below 1.0, kept so the stream stays the same
    pos = rng.integers(len(child))
    new = rng.integers(N_ACTIONS - 1)
    child[pos] = new + (new >= child[pos])


class GeneticAlgorithm:
    """Elitism, tournament selection, one-point crossover, one-leaf mutation."""

    def __init__(self, config: SearchConfig, seed: int | np.random.Generator) -> None:
        self.config = config
        self.rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        shape = (config.population, config.leaves)
        self.population = self.rng.integers(0, N_ACTIONS, shape)
        self.generation = 1
        self.history: list[dict] = []
        self.seen = {tuple(sorted(row)) for row in self.population.tolist()}
        self.space = math.comb(config.leaves + N_ACTIONS - 1, config.leaves)  # trees of L leaves
        self._told = False

    @property
    def done(self) -> bool:
        return self._told and self.generation >= self.config.generations

    def ask(self) -> list[Tree]:
        return [Tree(tuple(row)) for row in self.population]

    def tell(self, fitness: np.ndarray) -> None:
        fitness = np.asarray(fitness, dtype=float)
        if fitness.shape != (len(self.population),):
            raise ValueError(f"expected {len(self.population)} fitness values")
        if self._told:
            raise RuntimeError("this generation was already told its fitness")
        self.fitness = fitness
        order = np.argsort(fitness, kind="stable")  # ties: earlier position first
        self.history.append(
            {
                "generation": self.generation,
                "best": float(fitness[order[0]]),
                "mean": float(fitness.mean()),
                "best_tree": Tree(tuple(self.population[order[0]])).text,
            }
        )
        self._told = True
        if not self.done:
            self._breed(order)

    def _breed(self, order: np.ndarray) -> None:
        cfg = self.config
        pairs = -(-(cfg.population - cfg.elitism) // 2)
        parents = tournaments(self.rng, self.fitness, cfg.tournament, 2 * pairs)
        a, b = crossover(
            self.rng,
            self.population[parents[0::2]],
            self.population[parents[1::2]],
            cfg.crossover,
        )
        children = mutate(self.rng, np.stack([a, b], axis=1).reshape(-1, cfg.leaves), cfg.mutation)
        elites = self.population[order[: cfg.elitism]]
        children = children[: cfg.population - cfg.elitism]
        if cfg.novelty:
            children = self._novel(children)
        self.population = np.concatenate([elites, children])
        self.generation += 1
        self._told = False

    def _novel(self, children: np.ndarray, tries: int = 20) -> np.ndarray:
        """Re-mutate children that repeat a tree already asked for in this run.

        With a fitness cache a repeat costs nothing but wastes a slot of the
        population; spending it on an unseen tree keeps the search exploring."""
        if len(self.seen) >= self.space:
            return children  # every tree has been seen: nothing new to find
        for child in children:
            for _ in range(tries):
                if tuple(sorted(child.tolist())) not in self.seen:
                    break
                mutate_one(self.rng, child)
            self.seen.add(tuple(sorted(child.tolist())))
        return children

    def best(self) -> tuple[Tree, float]:
        """The best tree of the current (after the run: the last) generation."""
        i = int(np.argmin(self.fitness))
        return Tree(tuple(self.population[i])), float(self.fitness[i])


def genetic_search(
    evaluate: Evaluate, config: SearchConfig, rng, progress: Progress | None = None
) -> tuple[Tree, float, list[dict]]:
    """Run the GA to the end: (best tree of the last generation, its fitness, history)."""
    ga = GeneticAlgorithm(config, rng)
    while True:
        ga.tell(evaluate(ga.ask()))
        if progress:
            progress(ga.generation, config.generations, ga.history[-1]["best"])
        if ga.done:
            tree, best = ga.best()
            return tree, best, ga.history
