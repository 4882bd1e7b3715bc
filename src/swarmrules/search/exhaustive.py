"""Exhaustive search: every multiset of L leaves, evaluated in one batch."""

from __future__ import annotations

import numpy as np

from swarmrules.search.ga import Evaluate, Progress
from swarmrules.trees import Tree, all_trees

__all__ = ["exhaustive_search"]


def exhaustive_search(
    evaluate: Evaluate, leaves: int, progress: Progress | None = None
) -> tuple[Tree, float, list[dict]]:
    """The exact optimum (first in canonical order among ties), and a one-step history.

    Normalisation (in the evaluator) is fixed by this single batch: all candidates."""
    trees = all_trees(leaves)
    fit = np.asarray(evaluate(trees))
    i = int(np.argmin(fit))
    if progress:
        progress(1, 1, float(fit[i]))
    step = {
        "generation": 1,
        "best": float(fit[i]),
        "mean": float(fit.mean()),
        "best_tree": trees[i].text,
    }
    return trees[i], float(fit[i]), [step]
