"""The sensing range fitted jointly with the tree (docs/model.md, "The world from the
observation"). Only `separation` senses at a range, so during the search every tree
holding it is scored at a grid of ranges and keeps its best; the best such trees then
have their range refined, and the finalists are scored again on fresh random streams,
which the search's choice among so many (tree, range) pairs cannot have been tuned to.
Everything is in model units (radius 0.25)."""

from __future__ import annotations

import dataclasses

import numpy as np

from swarmrules.config import SimConfig
from swarmrules.errors import InputError
from swarmrules.observation import Trajectory
from swarmrules.search import ExtractionResult, build_evaluator
from swarmrules.search.evaluator import Evaluator
from swarmrules.trees import ACTIONS, Tree

__all__ = [
    "RangedEvaluator",
    "SensingFit",
    "fit_sensing",
    "SENSING_GRID",
    "ranges_allowed",
    "tied_span",
]

# ranges tried during the search, edge to edge, in body lengths, besides the searched
# one (one body length): a ratio of 1.59 between neighbours over the benchmark's 0.2-3
SENSING_GRID = tuple(np.geomspace(0.2, 3.2, 7))
TREES = 2  # best trees holding `separation` whose range is refined
REFINE = (6, 4)  # ranges tried between the best range's neighbours, then around the best
VALIDATION_REPLICATES = 16  # fresh runs per finalist
# the finalists' runs start from the observed first frame moved by this much (a share of
# the radius): in an inferred world no run replays the observation exactly, so a
# deterministic tree is scored by the spread of its runs too, as a stochastic one is
VALIDATION_START_NOISE = 1e-3
FINALISTS = 3  # best trees of the search validated, besides those below
RANGES = 3  # a finalist holding `separation` is validated at its best ranges in the search
# a finalist replaces the search's best tree only when it scores this much better on the
# fresh streams: among several finalists one can still beat the true tree by chance
MARGIN = 0.05
# scores within 5% of the best (and 1e-9) count as equally good: neighbouring ranges on
# the fresh streams differ by 3-5% by chance where the score is flat (bench_world.py)
_TIE = 0.05
_SEPARATION = ACTIONS.index("separation")
_RANDOM = ACTIONS.index("random")


def ranges_allowed(sim: SimConfig, ranges) -> list[float]:
    """The ranges (edge to edge) the world admits: on a torus, sensing distances below
    half its smaller side (``SimConfig`` refuses the others)."""
    out = []
    for s in ranges:
        try:
            dataclasses.replace(sim, sensing=float(s))
        except InputError:
            continue
        out.append(float(s))
    return out


class RangedEvaluator:
    """The search's evaluator, except that a tree holding `separation` is scored at every
    range of ``ranges`` as well as the searched one and keeps its best score (and range).

    All share the search's starts, headings, observed metrics (the local-density
    channel stays measured at the searched range) and normaliser, so their scores are
    comparable; the search itself does not change for trees without `separation`."""

    def __init__(self, base: Evaluator, ranges) -> None:
        self.base = base
        self.scores: dict[tuple[int, ...], tuple[float, float]] = {}  # -> (score, range)
        self.tried: dict[tuple[int, ...], dict[float, float]] = {}  # -> {range: score}
        self._at: dict[float, Evaluator] = {}
        self.ranges = [s for s in ranges_allowed(base.config, ranges) if s != base.config.sensing]
        self.hits = 0

    @property
    def norm(self):
        return self.base.norm

    @property
    def evaluations(self) -> int:
        return len(self.scores)

    @property
    def runs(self) -> int:
        return self.base.runs + sum(ev.runs for ev in self._at.values())

    def at(self, sensing: float) -> Evaluator:
        """The evaluator at one range (made on first use, sharing the normaliser)."""
        ev = self._at.get(sensing)
        if ev is None:
            b = self.base
            cfg = dataclasses.replace(b.config, sensing=float(sensing))
            args = (b.observed, b.initial, b.headings, cfg, b.score, b.max_runs)
            ev = Evaluator(*args, metric_sensing=b.metric_sensing)
            self._at[sensing] = ev
        ev.norm = self.base.norm
        return ev

    def score_at(self, trees: list[Tree], ranges) -> None:
        """Score trees holding `separation` at more ranges, keeping each one's best."""
        for s in ranges_allowed(self.base.config, ranges):
            for t, f in zip(trees, self.at(s)(trees), strict=True):
                self._keep(t, s, float(f))

    def _keep(self, tree: Tree, sensing: float, score: float) -> None:
        self.tried.setdefault(tree.canonical, {})[sensing] = score
        best = self.scores.get(tree.canonical)
        if best is None or score < best[0]:
            self.scores[tree.canonical] = (score, sensing)

    def __call__(self, trees) -> np.ndarray:
        fresh = list({t.canonical: t for t in trees if t.canonical not in self.scores}.values())
        self.hits += len(trees) - len(fresh)
        if fresh:
            searched = self.base.config.sensing
            for t, f in zip(fresh, self.base(fresh), strict=True):
                self._keep(t, searched, float(f))
            sensing = [t for t in fresh if _SEPARATION in t.leaves]
            if sensing:
                self.score_at(sensing, self.ranges)
        return np.array([self.scores[t.canonical][0] for t in trees])

    def ranking(self, top: int | None = None) -> list[tuple[Tree, float]]:
        items = sorted(self.scores.items(), key=lambda kv: (kv[1][0], kv[0]))
        return [(Tree(k), s) for k, (s, _) in items[:top]]

    def refine(self, tree: Tree) -> None:
        """Narrow one tree's range: between the neighbours of its best grid range, then
        around the best of those (the score can change sixfold within 10% of range)."""
        for count in REFINE:
            tried = sorted(self.tried[tree.canonical])
            best = self.scores[tree.canonical][1]
            i = tried.index(best)
            lo = tried[i - 1] if i > 0 else best / 1.6
            hi = tried[i + 1] if i + 1 < len(tried) else best * 1.6
            self.score_at([tree], np.geomspace(lo, hi, count + 2)[1:-1])


@dataclasses.dataclass(frozen=True)
class SensingFit:
    """tree, sensing: the chosen tree and its range (edge to edge, model units; the
    searched range when the tree has no `separation`); fitness: its search score;
    low/high: the ranges scoring within the tie of its best on fresh streams;
    validation: the fresh scores of the finalists (tree text -> score); tried: ranges
    scored for the tree on fresh streams."""

    tree: Tree
    sensing: float
    fitness: float
    low: float
    high: float
    validation: dict
    tried: int

    @property
    def senses(self) -> bool:
        return _SEPARATION in self.tree.leaves


def _finalists(ranged: RangedEvaluator) -> list[Tree]:
    """The FINALISTS best trees, the FINALISTS best without `random` (scored on one run
    in the search, so without the spread a stochastic tree is credited with) and the
    TREES best holding `separation`."""
    ranking = [t for t, _ in ranged.ranking()]
    fixed = [t for t in ranking if _RANDOM not in t.leaves][:FINALISTS]
    sensing = [t for t in ranking if _SEPARATION in t.leaves][:TREES]
    out: dict[tuple, Tree] = {}
    for t in ranking[:FINALISTS] + fixed + sensing:
        out.setdefault(t.canonical, t)
    return list(out.values())


def _validator(result: ExtractionResult, obs: Trajectory, ranged) -> RangedEvaluator:
    """Scores on fresh streams (the search's seed + 1), VALIDATION_REPLICATES runs per
    tree from starts around the observed first frame, with the search's normaliser."""
    search = dataclasses.replace(
        result.search,
        seed=result.search.seed + 1,
        replicates=max(VALIDATION_REPLICATES, result.search.replicates),
        start_noise=max(result.search.start_noise, VALIDATION_START_NOISE * result.sim.radius),
    )
    base = build_evaluator(
        obs, search, ranged.base.config, metric_sensing=ranged.base.metric_sensing
    )
    base.norm = result.normaliser
    return RangedEvaluator(base, ranged.ranges)


def fit_sensing(result: ExtractionResult, obs: Trajectory, ranged: RangedEvaluator) -> SensingFit:
    """After a search through ``ranged``: refine the best trees' ranges, score the
    finalists on fresh streams at their ranges and keep the best there; if it holds
    `separation`, fit its range again on those streams (their scores are smooth in the
    range, one run's are not when the swarm is chaotic)."""
    ranking = [t for t, _ in ranged.ranking()]
    for t in [t for t in ranking if _SEPARATION in t.leaves][:TREES]:
        ranged.refine(t)
    finalists = _finalists(ranged)
    val = _validator(result, obs, ranged)
    fresh = {}
    for t in finalists:
        if _SEPARATION in t.leaves:  # its RANGES best ranges in the search
            tried = ranged.tried[t.canonical]
            val.score_at([t], sorted(tried, key=tried.get)[:RANGES])
            fresh[t.canonical] = val.scores[t.canonical][0]
        else:
            fresh[t.canonical] = float(val([t])[0])
    tree = min(finalists, key=lambda t: (fresh[t.canonical], t.canonical))
    first = finalists[0]  # the search's best: replaced only by a clearly better one
    if fresh[tree.canonical] > (1 - MARGIN) * fresh[first.canonical]:
        tree = first
    validation = {t.text: fresh[t.canonical] for t in finalists}
    score, sensing = ranged.scores[tree.canonical]
    if _SEPARATION not in tree.leaves:
        return SensingFit(tree, sensing, score, sensing, sensing, validation, 0)
    val.score_at([tree], [ranged.base.config.sensing, *ranged.ranges])
    val.refine(tree)
    best, sensing = val.scores[tree.canonical]
    tried = val.tried[tree.canonical]
    low, high = tied_span(tried)
    return SensingFit(tree, sensing, score, low, high, validation, len(tried))


def tied_span(tried: dict[float, float]) -> tuple[float, float]:
    """(lowest, highest) range whose score ({range: score}) ties with the best."""
    best = min(tried.values())
    tied = [s for s, f in tried.items() if f <= best + max(1e-9, _TIE * abs(best))]
    return min(tied), max(tied)
