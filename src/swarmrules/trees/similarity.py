"""How close an extracted tree is to the true one (SPEC §1)."""

from __future__ import annotations

from swarmrules.trees.tree import Tree

__all__ = ["set_jaccard", "multiset_exact", "multiset_jaccard", "similarity_group", "GROUPS"]

GROUPS = ("exact", "high", "low", "zero")


def set_jaccard(a: Tree, b: Tree) -> float:
    """The paper's measure: |A ∩ B| / |A ∪ B| over the sets of leaf types."""
    sa, sb = set(a.leaves), set(b.leaves)
    return len(sa & sb) / len(sa | sb)


def multiset_exact(a: Tree, b: Tree) -> bool:
    """Same leaves with the same counts (order ignored)."""
    return a.canonical == b.canonical


def multiset_jaccard(a: Tree, b: Tree) -> float:
    """Σ min(count) / Σ max(count) over leaf types."""
    ca, cb = a.counts, b.counts
    keys = set(ca) | set(cb)
    return sum(min(ca[k], cb[k]) for k in keys) / sum(max(ca[k], cb[k]) for k in keys)


def similarity_group(jaccard: float) -> str:
    """The paper's groups: exact (J = 1), high (J >= 0.5), low (J > 0), zero."""
    if jaccard >= 1.0:
        return "exact"
    if jaccard >= 0.5:
        return "high"
    return "low" if jaccard > 0.0 else "zero"
