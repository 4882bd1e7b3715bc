"""Trees that move alike by construction: their leaf vectors are proportional.

Velocity is the normalised sum of the leaf vectors, so two trees whose sums are positive
multiples of each other for every input steer every agent identically. Aggregation and
dispersion, north-east and south-west, north-west and south-east cancel exactly;
separation, clustering and random are independent of everything else. Such trees can
only be told apart by float rounding, which collisions amplify into differences that
look real: they are recognised here by algebra, not by simulation.
"""

from __future__ import annotations

import math
from collections import Counter

from swarmrules.trees import FAILING_LEAF, Tree

__all__ = ["equivalent_trees", "motion_signature"]


def motion_signature(tree: Tree) -> tuple:
    """A key equal for two trees exactly when their leaf vectors are proportional.

    A and D, NE and SW, NW and SE cancel; S, C and R are independent of everything
    else; a positive common factor does not change the heading (velocity is normalised).
    """
    if FAILING_LEAF in tree.leaves:  # order matters after a failing leaf: no equivalence
        return ("ordered", *tree.leaves)
    n = Counter(tree.names)
    vec = (
        n["aggregation"] - n["dispersion"],
        n["north_east"] - n["south_west"],
        n["north_west"] - n["south_east"],
        n["separation"],
        n["clustering"],
        n["random"],
    )
    g = math.gcd(*vec)
    return tuple(v // g for v in vec) if g else vec


def _pair_splits(total: int):
    """Every (p, q, u) >= 0 with p + q + u = total: how many A-D, NE-SW, NW-SE pairs."""
    for p in range(total + 1):
        for q in range(total - p + 1):
            yield p, q, total - p - q


def equivalent_trees(tree: Tree) -> list[Tree]:
    """The other multisets of the same length with the same motion, canonical order.

    Built, not searched: k times the signature, padded with cancelling pairs, for every
    k >= 1 that fits in the tree's length (a search over all C(L+8, 8) trees is slow
    for long trees)."""
    key, length = motion_signature(tree), len(tree.leaves)
    if key[0] == "ordered":
        return []
    c, a, b, sep, clu, rnd = key
    base = abs(c) + abs(a) + abs(b) + sep + clu + rnd
    found = set()
    for k in range(1, length + 1) if base else (1,):
        rest = length - k * base
        if rest < 0 or rest % 2:
            continue
        for p, q, u in _pair_splits(rest // 2):
            counts = (
                max(k * c, 0) + p, max(-k * c, 0) + p, k * sep, k * clu, k * rnd,
                max(k * a, 0) + q, max(k * b, 0) + u, max(-k * b, 0) + u, max(-k * a, 0) + q,
            )  # fmt: skip
            found.add(sum(((i,) * n for i, n in enumerate(counts)), ()))
    found.discard(tree.canonical)
    return [Tree(t) for t in sorted(found)]
