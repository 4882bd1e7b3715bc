"""The sensing range fitted jointly with the tree (docs/model.md, "The world from the
observation"): a short 1-D search over ranges for the best trees that hold `separation`,
the only action that senses at a range. Everything is in model units."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np

from swarmrules.observation import Trajectory
from swarmrules.search import ExtractionResult, build_evaluator
from swarmrules.trees import ACTIONS, Tree

__all__ = ["fit_sensing", "SENSING_GRID", "SensingFit"]

# candidate ranges, edge to edge, in body lengths (the benchmark's worlds span 0.2 to 3)
SENSING_GRID = tuple(np.geomspace(0.15, 4.0, 9))
TREES = 2  # best trees (with `separation`, and turned into it) whose range is fitted
REFINE = 4  # extra ranges tried between the best grid range and its neighbours
_TIE = 0.02  # scores within 2% of the best (and 1e-9) count as equally good
_SEPARATION = ACTIONS.index("separation")


@dataclasses.dataclass(frozen=True)
class SensingFit:
    """sensing: edge to edge (model units); low/high: the ranges scoring within the
    tie of the best; tree/fitness: the best tree at that range; tried: ranges scored."""

    sensing: float
    low: float
    high: float
    tree: Tree
    fitness: float
    tried: int


def _with_separation(tree: Tree) -> list[Tree]:
    """``tree`` with one or two of its leaves (any one of them, for up to 3 leaves any
    subset) turned into `separation`: at a wrong range the search takes `random` or a
    drift for a separation it cannot see."""
    n = len(tree.leaves)
    sizes = range(1, n + 1) if n <= 3 else (1, 2)
    out = []
    for size in sizes:
        for idx in itertools.combinations(range(n), size):
            leaves = tuple(_SEPARATION if i in idx else c for i, c in enumerate(tree.leaves))
            out.append(Tree(leaves))
    return out


def _candidates(result: ExtractionResult) -> list[Tree]:
    """The best trees holding `separation`, and the best trees with leaves turned into
    it, without repeats (by multiset)."""
    seen: dict[tuple, Tree] = {}
    for t in [t for t, _ in result.ranking if _SEPARATION in t.leaves][:TREES]:
        seen.setdefault(t.canonical, t)
    for t, _ in result.ranking[:TREES]:
        for v in _with_separation(t):
            seen.setdefault(v.canonical, v)
    return list(seen.values())


def _scores(result, obs, trees, ranges) -> np.ndarray:
    """(ranges, trees) scores, the search's starts, headings and normalisation."""
    out = np.empty((len(ranges), len(trees)))
    metric = result.sim.sensing_distance  # the observation is measured once, as searched
    for i, s in enumerate(ranges):
        sim = dataclasses.replace(result.sim, sensing=float(s))
        ev = build_evaluator(obs, result.search, sim, metric_sensing=metric)
        ev.norm = result.normaliser
        out[i] = ev(trees)
    return out


def fit_sensing(result: ExtractionResult, obs: Trajectory) -> SensingFit | None:
    """The range that lets the best trees holding `separation` reproduce ``obs`` best;
    None when no tree among the best senses at a range (then it is not identifiable)."""
    trees = _candidates(result)
    if not trees or result.normaliser is None:
        return None
    body = 2 * result.sim.radius
    grid = np.array(SENSING_GRID) * body
    scores = _scores(result, obs, trees, grid)
    i = int(np.argmin(scores.min(axis=1)))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    extra = np.geomspace(lo, hi, REFINE + 2)[1:-1]
    ranges = np.concatenate([grid, extra])
    scores = np.concatenate([scores, _scores(result, obs, trees, extra)])
    best = scores.min(axis=1)
    b = float(best.min())
    tied = ranges[best <= b + max(1e-9, _TIE * abs(b))]
    low, high = float(tied.min()), float(tied.max())
    k = int(np.argmin(best))
    j = int(np.argmin(scores[k]))
    return SensingFit(float(np.sqrt(low * high)), low, high, trees[j], b, len(ranges))
