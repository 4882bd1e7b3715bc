"""Random trees and the enumeration of every tree of L leaves."""

from __future__ import annotations

import itertools

import numpy as np

from swarmrules.trees.actions import CANCELLING_PAIRS, N_ACTIONS
from swarmrules.trees.tree import Tree

__all__ = ["random_tree", "random_trees", "has_cancelling_pair", "all_trees", "as_generator"]


def as_generator(seed: int | np.random.Generator | None) -> np.random.Generator:
    """One rule for randomness: ints and None become a PCG64 Generator via SeedSequence."""
    if isinstance(seed, np.random.Generator):
        return seed
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed)))


def has_cancelling_pair(tree: Tree) -> bool:
    present = set(tree.leaves)
    return any(pair <= present for pair in CANCELLING_PAIRS)


def random_tree(
    seed: int | np.random.Generator | None, leaves: int = 3, *, cancelling_rule: bool = True
) -> Tree:
    """Leaves uniform over the nine actions with replacement; with the cancelling rule a
    tree holding a cancelling pair is redrawn (the paper's target trees)."""
    rng = as_generator(seed)
    while True:
        tree = Tree(tuple(int(x) for x in rng.integers(0, N_ACTIONS, size=leaves)))
        if not (cancelling_rule and has_cancelling_pair(tree)):
            return tree


def random_trees(
    seed: int | np.random.Generator | None,
    count: int,
    leaves: int = 3,
    *,
    cancelling_rule: bool = True,
) -> list[Tree]:
    rng = as_generator(seed)
    return [random_tree(rng, leaves, cancelling_rule=cancelling_rule) for _ in range(count)]


def all_trees(leaves: int) -> list[Tree]:
    """Every multiset of `leaves` actions, in canonical order: C(L + 8, 8) trees."""
    combos = itertools.combinations_with_replacement(range(N_ACTIONS), leaves)
    return [Tree(c) for c in combos]
