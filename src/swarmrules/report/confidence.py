"""How much to trust an extraction: alternatives on fresh seeds, a verdict, fidelity.

The search scores every tree under one set of random streams (common random numbers),
so its ranking carries seed noise. Here the chosen tree and the next best distinct trees
are re-simulated under ``m`` fresh seed sets that the search never used, each scored
exactly as the search scored it (same normaliser, same score, same replicates), and:

- a runner-up is **distinguishable** when it scores worse than the chosen tree by more
  than the seed noise: the mean of the paired per-seed differences exceeds two standard
  errors of that mean (and a float-rounding floor, ``GAP_FLOOR``). Pairing is sound
  because every tree of one seed set shares its streams, as in the search. The paper
  grammar's verdict is sequential: at a look (``LOOKS``) a runner-up surely
  distinguishable by a much stricter margin is settled and not simulated further;
- two trees with the **same motion** (``motion.py``: proportional leaf vectors) are
  never distinguishable, whatever the simulation says: rounding differences between
  them are amplified by collisions into gaps that look real for deterministic trees;
- the verdict is ``unique`` when every runner-up is distinguishable and no other tree of
  the same length has the same motion, otherwise ``ambiguous between A and B (and …)``;
  it is ``no good fit`` whenever the fidelity (below) says the observation is not a
  typical run of the chosen tree, whatever the alternatives (the explanation keeps
  what they showed); ``verdict_kind`` is the first word(s) alone;
- **fidelity** (``fidelity.py``) compares the distance from the observation to fresh
  runs of the chosen tree with the distances between those runs: an observation that
  the tree explains is just one more run of it.

Everything is a pure function of the extraction result and the observation; the seeds
are derived from the search seed (``confidence_seeds``), so a report is reproducible.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import stdtrit  # the t quantile; scipy.stats takes a second to import

from swarmrules.config import SearchConfig, SimConfig
from swarmrules.errors import InputError
from swarmrules.fitness import Normaliser
from swarmrules.metrics import CHANNELS, compute_metrics
from swarmrules.observation import Trajectory
from swarmrules.report.fidelity import GAP_FLOOR, Fidelity, fidelity
from swarmrules.report.motion import equivalent_trees, motion_signature
from swarmrules.search import Evaluator, prepare_observation
from swarmrules.search.cluster import measure
from swarmrules.search.extended import outscores
from swarmrules.search.extract import ExtractionResult, initial_states
from swarmrules.simulation import draw_headings, simulate
from swarmrules.trees import ACTIONS, Tree, encode_batch

__all__ = [
    "GAP_FLOOR",
    "Alternative",
    "Assessment",
    "Confidence",
    "Fidelity",
    "assess",
    "compare",
    "confidence_seeds",
    "equivalent_trees",
    "fidelity",
    "fresh_inputs",
    "judge",
    "motion_signature",
    "replicate_scores",
    "verdict",
    "verdict_kind",
]

# Spawn key of the confidence streams: the search uses the children 0, 1, 2 of its seed.
CONFIDENCE_KEY = 0xC0F1DE
_RANDOM = ACTIONS.index("random")


@dataclass(frozen=True)
class Alternative:
    """One tree re-simulated on the fresh seed sets, compared with the chosen tree."""

    tree: Tree
    search_fitness: float | None  # its fitness in the search (None: never evaluated)
    scores: np.ndarray  # (seeds,) the search's score on each fresh seed set
    gap: float = 0.0  # mean of (this − chosen) over the seed sets; > 0: worse
    gap_se: float = 0.0  # standard error of that mean
    noise: float = 0.0  # standard deviation of the paired differences (seed noise)
    same_motion: bool = False  # proportional leaf vectors: the same controller
    distinguishable: bool | None = None  # None for the chosen tree itself
    complexity: int | None = None  # extended grammar: nodes plus parameter bits (parsimony)

    @property
    def mean(self) -> float:
        return float(self.scores.mean())

    @property
    def sd(self) -> float:
        return float(self.scores.std(ddof=1)) if len(self.scores) > 1 else 0.0

    def to_dict(self) -> dict:
        return {
            "tree": self.tree.text,
            "codes": getattr(self.tree, "codes", None),
            "search_fitness": self.search_fitness,
            "mean": self.mean,
            "sd": self.sd,
            "scores": self.scores.tolist(),
            "seed_sets": len(self.scores),  # fewer than the chosen tree's: settled early
            "gap": self.gap,
            "gap_se": self.gap_se,
            "noise": self.noise,
            "same_motion": self.same_motion,
            "distinguishable": self.distinguishable,
        } | ({} if self.complexity is None else {"complexity": self.complexity})


@dataclass(frozen=True)
class Confidence:
    """Alternatives (chosen tree first), equivalent trees, verdict, fidelity."""

    alternatives: list[Alternative]
    equivalent: list[Tree]  # other trees of the same length with the same motion
    verdict: str  # "unique", "ambiguous between …", "no good fit" or "untested"
    explanation: str
    fidelity: Fidelity
    seeds: int
    replicates: int
    looks: tuple = ()  # the sequential verdict's looks (seed sets), if any

    @property
    def chosen(self) -> Tree:
        return self.alternatives[0].tree

    @property
    def unique(self) -> bool:
        return self.verdict == "unique"

    def to_dict(self) -> dict:
        """The keys added to result.json and to the ``--json`` object."""
        return {
            "verdict": self.verdict,
            "verdict_kind": verdict_kind(self.verdict),
            "verdict_explanation": self.explanation,
            "alternatives": self._alternatives_dicts(),
            "equivalent_trees": [t.text for t in self.equivalent],
            "fidelity": self.fidelity.to_dict(),
            "confidence": {
                "seeds": self.seeds,
                "replicates": self.replicates,
                "looks": [m for m in self.looks if m < self.seeds],
                "rule": self.rule,
            },
        }

    def _alternatives_dicts(self) -> list[dict]:
        """Each alternative's record; with complexities (the extended grammar) also
        ``set_aside``: more complex than the chosen tree and not clearly better."""
        aside = {id(a) for a in _rivals(self.alternatives)[1]}
        out = [a.to_dict() for a in self.alternatives]
        for a, d in zip(self.alternatives, out, strict=True):
            if a.complexity is not None:
                d["set_aside"] = id(a) in aside
        return out

    @property
    def rule(self) -> str:
        rule = (
            f"distinguishable: mean paired gap > 2 standard errors and > {GAP_FLOOR:g}, "
            "and not the same motion"
        )
        looks = [m for m in self.looks if m < self.seeds]
        if looks:
            margins = " and ".join(f"{interim_margin(m):.1f} after {m}" for m in looks)
            rule += (
                f"; an alternative is settled early (Haybittle-Peto) when its gap exceeds "
                f"{margins} seed sets' standard errors (two-sided p = {INTERIM_P:g}), and is "
                "then not simulated on later seed sets"
            )
        if self.alternatives[0].complexity is None:
            return rule
        return rule + (
            "; a more complex tree (b bits more) counts only when it scores better by more "
            "than width(b) standard errors of the difference of the means (2 shared among "
            "the 2^b trees b bits can name: 2.28 at 1), the search's rule"
        )


@dataclass(frozen=True)
class Assessment:
    """Everything the report draws, computed once."""

    confidence: Confidence
    observation: Trajectory  # cleaned and on the model tick
    sim: SimConfig
    observed_metrics: np.ndarray  # (frames, C)
    run_metrics: np.ndarray  # (runs, frames, C): fresh runs of the chosen tree
    run_positions: np.ndarray  # (frames, agents, 2): the first fresh run of it
    normaliser: Normaliser
    channels: tuple[str, ...] = CHANNELS  # the C metric channels' names
    # the observation's frame of each metric row (None: 0, 1, ...); the extended
    # grammar's series are windows end to end, each restarted from the observation
    metric_frames: np.ndarray | None = None


# --- fresh seeds -------------------------------------------------------------------


def confidence_seeds(seed: int, count: int) -> list[np.random.SeedSequence]:
    """One SeedSequence per fresh seed set, disjoint from the search's streams.

    Children of a fixed spawn key, so asking for more seed sets keeps the first ones."""
    return np.random.SeedSequence(seed, spawn_key=(CONFIDENCE_KEY,)).spawn(count)


def fresh_inputs(
    obs: Trajectory, search: SearchConfig, sim: SimConfig, seq
) -> tuple[np.ndarray, np.ndarray]:
    """(initial (I, agents, 2), headings (replicates, ticks, agents)) for one seed set,
    drawn as the search draws its own (``initial_states``)."""
    init_seq, head_seq = seq.spawn(2)
    rngs = [np.random.default_rng(s) for s in head_seq.spawn(search.replicates)]
    heads = np.stack([draw_headings(r, sim.ticks, sim.agents) for r in rngs])
    initial = initial_states(obs, search, sim, np.random.default_rng(init_seq), search.replicates)
    return initial, heads


def replicate_scores(
    trees: list, evaluators, norm: Normaliser, progress=None, first_run=None, settle=None
) -> tuple[list[np.ndarray], np.ndarray]:
    """Scores (one array per tree: its score on the first seed sets, all of them unless
    ``settle`` dropped it at a look) and the chosen tree's (trees[0]) runs (runs, frames,
    C).

    evaluators: one per fresh seed set (any iterable; built as it is consumed), each the
    search's own kind of evaluator, given the search's normaliser here: its scoring code
    is the search's, so a score here is one more draw of the search's fitness. The
    paper grammar's evaluators are pooled (``PooledRuns``); others score one by one.
    first_run: a list to which the pooled verdict appends the positions (frames, agents,
    2) of the chosen tree's first run on the first seed set (the report's animation).
    settle: the sequential verdict of the pooled path (``settled``): at each look it says
    which alternatives are decided, and those are simulated on no later seed set."""
    columns, runs = [], []
    pool = None
    for evaluator in evaluators:
        evaluator.norm = norm
        if pool is None and _poolable(evaluator):
            pool = PooledRuns(trees, evaluator.max_runs, progress, first_run)
        if pool is not None:
            pool.add(evaluator)
            if settle is not None and pool.added in LOOKS:
                pool.settle(settle)
            continue
        scores, metrics = evaluator.scores_and_metrics(trees)  # (distinct trees)
        columns.append(scores)
        runs.append(metrics[0])  # the chosen tree's runs: the fidelity's, not simulated again
        if progress is not None:
            progress()
    if pool is not None:
        return pool.finish()
    return list(np.stack(columns, axis=1)), np.concatenate(runs)


def _poolable(evaluator) -> bool:
    """Whether an evaluator lays its runs out as ``Evaluator.simulate_metrics`` does."""
    return type(evaluator).simulate_metrics is Evaluator.simulate_metrics


# Runs simulated at once by the pooled verdict (fewer if the memory budget says so): a
# few seed sets' runs, enough to keep every core busy, few enough for a progress bar.
POOLED_RUNS = 64


class PooledRuns:
    """The verdict's runs of every seed set, simulated in batches of ``POOLED_RUNS``
    whole seed sets rather than one seed set at a time (each seed set's runs alone are
    too few to share out evenly between the cores), and each run simulated once:

    - a run depends only on its own tree, start and headings (a batch equals a loop of
      single runs), so the pooled metrics are those of one seed set at a time, bit for
      bit, whatever the batches;
    - a tree without `random` from the one shared start (I = 1) reads no heading stream,
      so its run is the same on every seed set: it is simulated on the first and reused;
    - a tree that ``settle`` drops at a look is simulated on no later seed set (unless
      its run is the shared one above, which costs nothing more).

    ``add`` takes the seed sets' evaluators in order; ``finish`` gives what
    ``replicate_scores`` returns: each tree's scores on the seed sets it was scored on
    (always the first ones) and the chosen tree's runs of every seed set."""

    def __init__(self, trees: list, max_runs: int, progress=None, first_run=None) -> None:
        self.trees, self.progress, self.first_run = trees, progress, first_run
        # half the evaluator's batch: the waiting seed sets' heading streams (at most
        # a batch and one set's) are held beside the batch's own copy of them
        self.batch = max(1, min(POOLED_RUNS, max_runs // 2))
        self.fixed = [_RANDOM not in t.leaves for t in trees]
        self.active = [True] * len(trees)  # still simulated on new seed sets
        self.added = 0  # seed sets added so far
        self.sets: list[tuple] = []  # waiting seed sets: (evaluator, trees, keys, counts)
        self.pending: list[tuple] = []  # runs to simulate: (key, evaluator, row, replicate)
        self.queued: set = set()  # the pending runs' keys
        self.done: dict = {}  # key -> metrics (frames, C) of the runs simulated
        self.shared: dict = {}  # fixed tree's key -> its run's metrics, kept for every set
        self.scores: list[list[float]] = [[] for _ in trees]
        self.chosen: list[np.ndarray] = []

    def add(self, evaluator) -> None:
        rows, reps, counts = evaluator.run_rows(self.trees)
        tree_of = np.repeat(np.arange(len(self.trees)), counts)
        keys, scored = [], [self._scored(evaluator, t) for t in range(len(self.trees))]
        for row, rep, t in zip(rows, reps, tree_of, strict=True):
            if not scored[t]:
                continue
            key = self._shared_key(evaluator, row, t) or (self.added, len(keys))
            if self.first_run is not None and self.added == 0 and not keys:
                self._keep_positions(key, evaluator, row, rep)
            elif key not in self.shared and key not in self.queued:
                self.pending.append((key, evaluator, row, rep))
                self.queued.add(key)
            keys.append(key)
        trees = [t for t in range(len(self.trees)) if scored[t]]
        self.sets.append((evaluator, trees, keys, [counts[t] for t in trees]))
        self.added += 1
        if len(self.pending) >= self.batch:
            self._flush()

    def _scored(self, evaluator, tree: int) -> bool:
        """Whether a tree is scored on this seed set: while active, or for free (its
        run is the shared one, already simulated)."""
        if self.active[tree]:
            return True
        key = self._shared_key(evaluator, evaluator.run_rows([self.trees[tree]])[0][0], tree)
        return key is not None and key in self.shared

    def _shared_key(self, evaluator, row: np.ndarray, tree: int):
        """The key of a run that every seed set shares (None for the others)."""
        if not self.fixed[tree] or len(evaluator.initial) != 1:
            return None
        return ("fixed", row.tobytes(), evaluator.initial.tobytes())

    def _keep_positions(self, key, evaluator, row: np.ndarray, rep: int) -> None:
        """Simulate the first run alone, keeping its positions for ``first_run`` (the
        same metrics as in a batch: a batch equals a loop of single runs)."""
        init = evaluator.initial[rep % len(evaluator.initial)][None]
        pos = simulate(row[None], init, evaluator.headings[rep][None], evaluator.config)
        sensing, period = evaluator.metric_sensing, evaluator.config.period
        metrics = compute_metrics(pos, sensing_distance=sensing, period=period)
        evaluator.runs += 1
        (self.shared if key[0] == "fixed" else self.done)[key] = metrics[0]
        self.first_run.append(pos[0])

    def _flush(self) -> None:
        """Simulate what is pending, then score every seed set that is complete."""
        for s in range(0, len(self.pending), self.batch):
            part = self.pending[s : s + self.batch]
            ev = part[0][1]
            rows = np.stack([p[2] for p in part])
            init = np.stack([p[1].initial[p[3] % len(p[1].initial)] for p in part])
            heads = np.stack([p[1].headings[p[3]] for p in part])
            metrics = measure(rows, init, heads, ev.config, ev.metric_sensing)
            for (key, evaluator, _, _), m in zip(part, metrics, strict=True):
                evaluator.runs += 1
                (self.shared if key[0] == "fixed" else self.done)[key] = m
        self.pending, self.queued = [], set()
        for evaluator, trees, keys, counts in self.sets:
            runs = np.stack([self.shared[k] if k[0] == "fixed" else self.done.pop(k) for k in keys])
            split = np.split(runs, np.cumsum(counts)[:-1])
            for t, r in zip(trees, split, strict=True):
                self.scores[t].append(evaluator.score_runs(r))
            self.chosen.append(split[0])
            if self.progress is not None:
                self.progress()
        self.sets = []

    def settle(self, decided) -> None:
        """A look: score what is pending, then drop the trees ``decided(chosen scores,
        its scores, index)`` says are decided."""
        self._flush()
        first = np.array(self.scores[0])
        for t in range(1, len(self.trees)):
            if self.active[t] and decided(first, np.array(self.scores[t]), t):
                self.active[t] = False

    def finish(self) -> tuple[list[np.ndarray], np.ndarray]:
        if self.sets or self.pending:
            self._flush()
        return [np.array(s) for s in self.scores], np.concatenate(self.chosen)


# The sequential verdict (paper grammar): after LOOKS seed sets an alternative is
# settled early when it is surely distinguishable, by the Haybittle-Peto rule: its
# paired gap exceeds the two-sided t quantile at p = INTERIM_P (12.9 standard errors
# after 4 seed sets, 5.4 after 8) rather than 2. Only that outcome stops early; every
# other alternative is scored on every seed set and judged by the usual rule, on the
# same scores as without looks. The chosen tree always gets every seed set (the
# fidelity's runs).
LOOKS = (4, 8)
INTERIM_P = 0.001


def interim_margin(seeds: int) -> float:
    """Standard errors a paired gap must exceed at a look after ``seeds`` seed sets."""
    return float(stdtrit(seeds - 1, 1.0 - INTERIM_P / 2.0))


def settled(trees: list, signature=None):
    """The ``settle`` rule of ``replicate_scores``: an alternative is decided at a look
    when it moves like the chosen tree (never distinguishable, whatever its scores) or
    when its gap exceeds ``interim_margin`` standard errors and ``GAP_FLOOR``."""
    signature = signature or motion_signature
    key = signature(trees[0])

    def decided(chosen: np.ndarray, other: np.ndarray, index: int) -> bool:
        if signature(trees[index]) == key:
            return True
        gap, se, _, _ = compare(chosen, other)
        return gap > interim_margin(len(other)) * se and gap > GAP_FLOOR

    return decided


# --- comparison and verdict --------------------------------------------------------


def compare(chosen: np.ndarray, other: np.ndarray) -> tuple[float, float, float, bool]:
    """(gap, standard error, noise, distinguishable) of other − chosen, paired by seed
    set: ``other`` may hold fewer seed sets (the first ones), settled at a look."""
    other = np.asarray(other, dtype=float)
    diff = other - np.asarray(chosen, dtype=float)[: len(other)]
    noise = float(diff.std(ddof=1)) if len(diff) > 1 else 0.0
    gap, se = float(diff.mean()), noise / math.sqrt(len(diff))
    return gap, se, noise, bool(gap > 2.0 * se and gap > GAP_FLOOR)


def _alternatives(
    trees: list, fit: list[float | None], scores: np.ndarray, signature=None, complexity=None
) -> list[Alternative]:
    """Each tree compared with trees[0]; ``signature`` (default ``motion_signature``)
    says which move alike, ``complexity`` (extended grammar) how simple each is."""
    signature = signature or motion_signature
    size = complexity or (lambda _t: None)
    key = signature(trees[0])
    out = [Alternative(trees[0], fit[0], scores[0], complexity=size(trees[0]))]
    for tree, f, s in zip(trees[1:], fit[1:], scores[1:], strict=True):
        gap, se, noise, apart = compare(scores[0], s)
        same = signature(tree) == key
        out.append(Alternative(tree, f, s, gap, se, noise, same, apart and not same, size(tree)))
    return out


def _label(tree) -> str:
    """A tree's short name: the paper's codes (A-NE-R), or an extended tree's text."""
    return getattr(tree, "codes", None) or tree.text


def _join(texts: list[str]) -> str:
    return texts[0] if len(texts) == 1 else ", ".join(texts[:-1]) + " and " + texts[-1]


def verdict(
    alternatives: list[Alternative], equivalent: list[Tree], fit: Fidelity | None = None
) -> tuple[str, str]:
    """(verdict, one-sentence explanation) in plain words.

    The verdict compares the trees the search found; a poor fidelity makes it "no good
    fit" (the explanation keeps the comparison and names the channels not reproduced),
    since then a better tree may exist that the search never tried, or none at all."""
    text, why = _verdict(alternatives, equivalent)
    if fit is not None and not fit.good:
        why += (
            "; but the observation is not reproduced well by any of them, so a better "
            "tree may exist that the search did not find"
        )
        if fit.not_reproduced:
            why += f" (channels not reproduced: {', '.join(fit.not_reproduced)})"
        text = NO_GOOD_FIT
    return text, why


NO_GOOD_FIT = "no good fit"
VERDICT_KINDS = ("unique", "ambiguous", NO_GOOD_FIT, "untested")


def verdict_kind(text: str) -> str:
    """The kind of a verdict: "unique", "ambiguous", "no good fit" or "untested"."""
    return next(k for k in VERDICT_KINDS if text.startswith(k))


def _outscores(alt: Alternative, chosen: Alternative) -> bool:
    """Whether a more complex tree fits clearly better than the simpler chosen one: the
    search's own rule (``search.extended.outscores``: by more than ``width(extra bits)``
    standard errors of the difference of the two means, each tree's own spread over its
    fresh sets), and by more than the rounding floor ``GAP_FLOOR``."""
    var_n = chosen.sd**2 / len(chosen.scores) + alt.sd**2 / len(alt.scores)
    bits = alt.complexity - chosen.complexity
    return bool(outscores(-alt.gap, math.sqrt(var_n), bits)) and -alt.gap > GAP_FLOOR


def _rivals(alternatives: list[Alternative]) -> tuple[list[Alternative], list[Alternative]]:
    """(rivals, more complex trees parsimony set aside). Without complexities (the
    paper's grammar, all trees one length) every alternative is a rival."""
    chosen = alternatives[0]
    rivals, complex_ = [], []
    for a in alternatives[1:]:
        simpler = None in (a.complexity, chosen.complexity) or a.complexity <= chosen.complexity
        (rivals if simpler or _outscores(a, chosen) else complex_).append(a)
    return rivals, complex_


def _verdict(alternatives: list[Alternative], equivalent: list) -> tuple[str, str]:
    chosen = alternatives[0].tree
    rivals, complex_ = _rivals(alternatives)
    same = [a.tree for a in rivals if a.same_motion]
    same += [t for t in equivalent if t.canonical not in {s.canonical for s in same}]
    close = [a for a in rivals if not a.distinguishable and not a.same_motion]
    better = [a.tree for a in close if a.gap < -max(2.0 * a.gap_se, GAP_FLOOR)]
    noisy = [a.tree for a in close if a.tree not in better]
    simplest = ""
    if complex_:
        n = len(complex_)
        simplest = (
            f"; {n} more complex tree{'s' if n > 1 else ''} fit{'' if n > 1 else 's'} "
            "no better beyond the seed noise, and the simplest tree is chosen"
        )
    if same or close:
        reasons = []
        if same:
            reasons.append(f"{_join([_label(t) for t in same])} moves exactly like it")
        if noisy:
            reasons.append(
                f"{_join([_label(t) for t in noisy])} scores within the noise between seeds"
            )
        if better:
            reasons.append(f"{_join([_label(t) for t in better])} scores better on fresh seeds")
        text = "ambiguous between " + _join([t.text for t in [chosen, *same, *noisy, *better]])
        return text, f"{_label(chosen)} is not the only fit: " + "; ".join(reasons) + simplest
    if len(alternatives) < 2:
        return "untested", "no alternative tree was re-simulated, so nothing was compared"
    if not rivals:
        return "unique", f"{_label(chosen)} is the simplest of the closest trees" + simplest
    margins = [a.gap / a.gap_se for a in rivals if a.gap_se > 0]
    what = "closest alternatives" if not complex_ else "closest alternatives as simple"
    why = (
        f"each of the {len(rivals)} {what} scores worse than "
        f"{_label(chosen)} by more than the noise between seeds"
    )
    if margins:
        why += f" (the closest call by {min(margins):.1f} standard errors)"
    return "unique", why + simplest


# --- everything --------------------------------------------------------------------


def _candidates(result, k: int) -> tuple[list, list[float | None]]:
    """The chosen tree, then the best other distinct trees of the ranking: k in all."""
    fit = {t.canonical: f for t, f in result.ranking}
    others = [t for t, _ in result.ranking if t.canonical != result.tree.canonical]
    trees = [result.tree, *others[: max(k - 1, 0)]]
    return trees, [fit.get(t.canonical) for t in trees]


def check_seeds(seeds: int) -> None:
    if seeds < 2:
        raise InputError(f"confidence needs at least 2 fresh seed sets, got {seeds}")


def judge(
    result, evaluators, observed: np.ndarray, *, alternatives: int, seeds: int, **kw
) -> tuple[Confidence, np.ndarray]:
    """(Confidence, the chosen tree's fresh runs (runs, frames, C)) of either grammar:
    the top ``alternatives`` trees of ``result`` scored by ``evaluators`` (one per fresh
    seed set, the search's kind), with the search's normaliser. Keywords: ``channels``
    (names of observed's columns), ``equivalent`` (trees moving like the chosen one),
    ``signature`` and ``complexity`` (see ``_alternatives``), ``progress``, ``first_run``
    (see ``replicate_scores``), ``sequential`` (alternatives settled at the looks)."""
    trees, search_fitness = _candidates(result, alternatives)
    norm = result.normaliser  # fixed by the search: fresh scores are comparable
    settle = settled(trees, kw.get("signature")) if kw.get("sequential") else None
    scores, runs = replicate_scores(
        trees, evaluators, norm, kw.get("progress"), kw.get("first_run"), settle
    )
    alts = _alternatives(trees, search_fitness, scores, kw.get("signature"), kw.get("complexity"))
    equivalent = kw.get("equivalent", [])
    fid = fidelity(observed, runs, norm, kw.get("channels", CHANNELS))
    text, why = verdict(alts, equivalent, fid)
    looks = LOOKS if kw.get("sequential") else ()
    conf = Confidence(alts, equivalent, text, why, fid, seeds, result.search.replicates, looks)
    return conf, runs


def assess(
    result: ExtractionResult,
    traj: Trajectory,
    *,
    alternatives: int = 5,
    seeds: int = 16,
    seed: int | None = None,
    progress=None,
    sequential: bool = True,
) -> Assessment:
    """Re-simulate the top `alternatives` trees on `seeds` fresh seed sets and judge.

    traj: the observation as given to ``extract`` (it is prepared the same way); seed:
    root of the fresh seed sets (default: the search seed, under its own spawn key);
    progress: called after each seed set; sequential: alternatives surely
    distinguishable at a look (``LOOKS``) are not simulated on later seed sets (False:
    every tree on every seed set). For the extended grammar see
    ``report.extended.assess_extended``."""
    check_seeds(seeds)
    obs, _ = prepare_observation(traj, result.sim)
    sim, search = result.sim, result.search
    observed = compute_metrics(
        obs.positions, sensing_distance=sim.sensing_distance, period=sim.period
    )
    sets = confidence_seeds(search.seed if seed is None else seed, seeds)
    first = fresh_inputs(obs, search, sim, sets[0])  # kept for the animation's run
    # drawn as they are consumed: 16 seed sets' streams at 10,000 agents are 0.5 GB
    inputs = (first if i == 0 else fresh_inputs(obs, search, sim, s) for i, s in enumerate(sets))
    evaluators = (Evaluator(observed, i, h, sim, score=search.score) for i, h in inputs)
    equivalent = equivalent_trees(result.tree)
    first_run: list = []  # the verdict's first run of the chosen tree, kept whole
    conf, runs = judge(
        result,
        evaluators,
        observed,
        alternatives=alternatives,
        seeds=seeds,
        equivalent=equivalent,
        progress=progress,
        first_run=first_run,
        sequential=sequential,
    )
    if first_run:  # kept by the pooled verdict
        positions = first_run[0]
    else:  # not pooled (benchmarks/bench_verdict_pool.py): the same run again
        initial, heads = first
        positions = simulate(encode_batch([result.tree]), initial[:1], heads[:1], sim)[0]
    return Assessment(conf, obs, sim, observed, runs, positions, result.normaliser)
