"""Genetic programming over extended-grammar trees (issue 12), ask/tell like the GA.

Elitism and tournaments as in the paper's GA; subtree crossover; node-type-respecting
mutation (an action becomes another action, a condition another condition, a composite
the other composite; or a subtree is replaced, a child inserted or removed); every child
within the size and depth limits; children that repeat a canonical form already asked
for are mutated again (novelty, as in the GA).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from swarmrules.config import _check
from swarmrules.errors import InputError, excerpt
from swarmrules.trees.extended import (
    _CHOICES,
    ACT,
    ACTION_PARAMS,
    COND,
    CONDITION_PARAMS,
    CONDITIONS,
    EXT_ACTIONS,
    FB,
    SEQ,
    Node,
    _random_leaf,
    canonical,
    leaf,
    random_node,
)

__all__ = [
    "GPConfig",
    "GeneticProgram",
    "leaf_options",
    "local_search",
    "mutate_node",
    "neighbours",
    "prune",
    "removals",
    "replace_at",
    "subtree_crossover",
]


@dataclass(frozen=True, kw_only=True)
class GPConfig:
    population: int = 60
    generations: int = 25
    elitism: int = 3
    tournament: int = 3
    crossover: float = 0.6
    mutation: float = 0.5
    max_size: int = 8  # nodes, composites included
    max_depth: int = 2
    actions: tuple[str, ...] = EXT_ACTIONS
    conditions: tuple[str, ...] = CONDITIONS

    def __post_init__(self) -> None:
        if not self.actions:
            raise InputError("the node library needs at least one action")
        for name in self.actions:
            if name not in EXT_ACTIONS:
                raise InputError(
                    f"unknown action {excerpt(name)}; actions: {', '.join(EXT_ACTIONS)}"
                )
        for name in self.conditions:
            if name not in CONDITIONS:
                raise InputError(
                    f"unknown condition {excerpt(name)}; conditions: {', '.join(CONDITIONS)}"
                )
        _check("population", self.population, 2, 100_000)
        _check("generations", self.generations, 1, 100_000)
        _check("elitism", self.elitism, 0, self.population - 1)
        _check("tournament", self.tournament, 1, self.population)
        _check("max_size", self.max_size, 2, 64)
        _check("max_depth", self.max_depth, 1, 16)


def replace_at(node: Node, index: int, new: Node) -> Node:
    """``node`` with its preorder node ``index`` replaced by ``new``."""
    if index == 0:
        return new
    at = 1
    children = list(node.children)
    for k, child in enumerate(children):
        if index < at + child.size:
            children[k] = replace_at(child, index - at, new)
            return Node(node.kind, node.name, node.params, tuple(children))
        at += child.size
    raise IndexError(index)


def _fits(node: Node, cfg: GPConfig) -> bool:
    return node.kind in (SEQ, FB) and node.size <= cfg.max_size and node.depth <= cfg.max_depth


def subtree_crossover(rng: np.random.Generator, a: Node, b: Node, cfg: GPConfig):
    """Swap a random non-root subtree of ``a`` with one of ``b``; parents unchanged when
    no swap within the limits is found in a few tries."""
    for _ in range(8):
        if a.size < 2 or b.size < 2:
            break
        i = int(rng.integers(1, a.size))
        j = int(rng.integers(1, b.size))
        sa, sb = a.nodes()[i], b.nodes()[j]
        ca, cb = replace_at(a, i, sb), replace_at(b, j, sa)
        if _fits(ca, cfg) and _fits(cb, cfg):
            return ca, cb
    return a, b


def _edit(rng: np.random.Generator, node: Node, cfg: GPConfig) -> Node:
    """One random edit, respecting node types."""
    nodes = node.nodes()
    i = int(rng.integers(len(nodes)))
    target = nodes[i]
    move = rng.random()
    if target.kind in (ACT, COND) and move < 0.6:
        want_condition = target.kind == COND
        return replace_at(node, i, _random_leaf(rng, cfg.actions, cfg.conditions, want_condition))
    if target.kind in (SEQ, FB) and move < 0.3:
        flipped = Node(FB if target.kind == SEQ else SEQ, children=target.children)
        return replace_at(node, i, flipped)
    if target.kind in (SEQ, FB) and move < 0.65:  # insert a leaf
        k = int(rng.integers(len(target.children) + 1))
        new = _random_leaf(rng, cfg.actions, cfg.conditions, rng.random() < 0.35)
        kids = target.children[:k] + (new,) + target.children[k:]
        return replace_at(node, i, Node(target.kind, children=kids))
    if target.kind in (SEQ, FB) and len(target.children) > 1 and move < 0.85:  # remove one
        k = int(rng.integers(len(target.children)))
        kids = target.children[:k] + target.children[k + 1 :]
        return replace_at(node, i, Node(target.kind, children=kids))
    sub = random_node(rng, cfg.actions, cfg.conditions, max_depth=1, max_size=3)
    return replace_at(node, i, sub if i == 0 or rng.random() < 0.5 else sub.children[0])


def mutate_node(rng: np.random.Generator, node: Node, cfg: GPConfig, tries: int = 8) -> Node:
    """A random edit whose result is within the limits (``node`` itself if none is)."""
    for _ in range(tries):
        out = _edit(rng, node, cfg)
        if _fits(out, cfg):
            return out
    return node


class GeneticProgram:
    """ask() a generation of trees, tell() their fitness (lower is better)."""

    def __init__(self, cfg: GPConfig, rng: np.random.Generator, start: list[Node] | None = None):
        self.cfg = cfg
        self.rng = rng
        pop = list(start or [])
        while len(pop) < cfg.population:
            pop.append(self._random())
        self.population = pop[: cfg.population]
        self.seen = {t.canonical for t in self.population}
        self.generation = 1
        self.history: list[dict] = []
        self.fitness: np.ndarray | None = None

    def _random(self) -> Node:
        cfg = self.cfg
        return random_node(
            self.rng, cfg.actions, cfg.conditions, max_depth=cfg.max_depth, max_size=cfg.max_size
        )

    @property
    def done(self) -> bool:
        return self.fitness is not None and self.generation >= self.cfg.generations

    def ask(self) -> list[Node]:
        return self.population

    def tell(self, fitness: np.ndarray) -> None:
        self.fitness = np.asarray(fitness, dtype=float)
        order = np.argsort(self.fitness, kind="stable")
        best = self.population[order[0]]
        self.history.append(
            {
                "generation": self.generation,
                "best": float(self.fitness[order[0]]),
                "mean": float(self.fitness.mean()),
                "best_tree": canonical(best).text,
            }
        )
        if not self.done:
            self._breed(order)

    def _pick(self) -> Node:
        entrants = self.rng.choice(len(self.population), self.cfg.tournament, replace=False)
        return self.population[entrants[np.argmin(self.fitness[entrants])]]

    def _breed(self, order: np.ndarray) -> None:
        cfg = self.cfg
        children = [self.population[i] for i in order[: cfg.elitism]]
        while len(children) < cfg.population:
            a, b = self._pick(), self._pick()
            if self.rng.random() < cfg.crossover:
                a, b = subtree_crossover(self.rng, a, b, cfg)
            for child in (a, b):
                if self.rng.random() < cfg.mutation:
                    child = mutate_node(self.rng, child, cfg)
                for _ in range(20):  # novelty: a repeat costs a slot, so try something new
                    if child.canonical not in self.seen:
                        break
                    child = mutate_node(self.rng, child, cfg)
                self.seen.add(child.canonical)
                if len(children) < cfg.population:
                    children.append(child)
        self.population = children
        self.generation += 1
        self.fitness = None


def leaf_options(names: tuple[str, ...]) -> list[Node]:
    """Every leaf of the named actions or conditions, with every parameter value."""
    out = []
    for name in names:
        kinds = CONDITION_PARAMS.get(name) or ACTION_PARAMS.get(name, ())
        for params in itertools.product(*(_CHOICES[k] for k in kinds)):
            out.append(leaf(name, *params))
    return out


def neighbours(node: Node, cfg: GPConfig) -> list[Node]:
    """Trees one edit away, within the limits: a leaf replaced by any leaf of its type, a
    composite flipped, a child removed, an action appended to a composite, or a condition
    inserted anywhere in one (a condition guards what follows it)."""
    actions = leaf_options(cfg.actions)
    conditions = leaf_options(cfg.conditions)
    out = []
    for i, target in enumerate(node.nodes()):
        if target.kind in (ACT, COND):
            for new in actions if target.kind == ACT else conditions:
                if new != target:
                    out.append(replace_at(node, i, new))
            continue
        out.append(
            replace_at(node, i, Node(FB if target.kind == SEQ else SEQ, children=target.children))
        )
        out += _removed(node, i, target)
        kids = target.children
        for new in actions:
            out.append(replace_at(node, i, Node(target.kind, children=kids + (new,))))
        for k, new in itertools.product(range(len(kids) + 1), conditions):
            grown = kids[:k] + (new,) + kids[k:]
            out.append(replace_at(node, i, Node(target.kind, children=grown)))
    return [t for t in out if _fits(t, cfg)]


def _removed(node: Node, i: int, target: Node) -> list[Node]:
    """``node`` with one child of its preorder node ``i`` (``target``) removed, each
    child in turn; none when ``target`` has a single child."""
    if len(target.children) < 2:
        return []
    kids = target.children
    return [
        replace_at(node, i, Node(target.kind, children=kids[:k] + kids[k + 1 :]))
        for k in range(len(kids))
    ]


def removals(node: Node) -> list[Node]:
    """Trees one child removal away from ``node`` (any composite, any child)."""
    return [t for i, n in enumerate(node.nodes()) if n.children for t in _removed(node, i, n)]


def prune(evaluate, trees: list[Node], cfg: GPConfig) -> int:
    """Score every tree that removing children from ``trees`` reaches (breadth first,
    one batch per level); returns how many. A descent moves only to a strictly better
    neighbour, so a tree that a redundant child (e.g. a condition that never fires on
    the observation) makes score a rounding error better than the tree without it is
    never left, and the simpler tree is never scored; this puts it in the ranking, for
    the parsimonious choice to weigh on fresh seed sets."""
    seen = {canonical(t).canonical for t in trees}
    level, count = list(trees), 0
    while level:
        level = [
            t
            for parent in level
            for t in map(canonical, removals(parent))
            if _fits(t, cfg) and not (t.canonical in seen or seen.add(t.canonical))
        ]
        if level:
            evaluate(level)
            count += len(level)
    return count


def local_search(evaluate, start: Node, score: float, cfg: GPConfig, sweeps: int = 10):
    """Steepest descent from ``start`` over ``neighbours`` (evaluated in one batch per
    sweep); stops when no neighbour is better. Returns (tree, score)."""
    for _ in range(sweeps):
        cands = neighbours(start, cfg)
        if not cands:
            break
        scores = evaluate(cands)
        k = int(np.argmin(scores))
        if not scores[k] < score:
            break
        start, score = cands[k], float(scores[k])
    return start, score
