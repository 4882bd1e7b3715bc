"""Extraction over the extended grammar (issue 12; docs/model.md, "Searching the extended
grammar"): genetic programming seeded with every short paper tree, scored like the paper
path (energy score, normaliser fixed by the first batch), cached by canonical form, and a
parsimonious answer: the smallest tree whose score lies within the seed noise of the best.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.special import ndtr, ndtri  # the normal tails; scipy.stats takes a second to import

from swarmrules.config import SearchConfig, SimConfig, config_dict
from swarmrules.errors import InputError
from swarmrules.fitness import Normaliser
from swarmrules.metrics.motion import STILL, check_channels, measure
from swarmrules.observation import Trajectory
from swarmrules.search.evaluator import Evaluator
from swarmrules.search.extract import _streams, candidate_config, prepare_observation
from swarmrules.search.gp import GeneticProgram, GPConfig, leaf_options, local_search, prune
from swarmrules.search.memory import check_extraction
from swarmrules.simulation import draw_headings, random_initial_positions
from swarmrules.simulation.extended import (
    reflecting_box,
    simulate_rows,
    step_headings,
    unit_headings,
)
from swarmrules.trees import ACTIONS
from swarmrules.trees.extended import (
    _CHOICES,
    ACTION_PARAMS,
    CONDITION_PARAMS,
    Node,
    canonical,
    from_paper,
    parse_node,
    sequence,
)
from swarmrules.trees.tree import Tree

__all__ = [
    "ExtEvaluator",
    "ExtendedResult",
    "extract_extended",
    "extended_start",
    "start_headings",
    "paper_seeds",
    "small_seeds",
    "parsimonious",
    "choose",
    "width",
    "outscores",
    "fresh_scores",
]

NOISE_SETS = 4  # fresh seed sets that measure the best tree's seed noise
NOISE_WIDTH = 2.0  # "within seed noise": at most this many standard errors worse
SMALL = 4  # the polish also starts from the best tree of each size (nodes + parameters) to this
RESCORED = 10  # best trees re-scored on fresh seed sets before the answer is chosen
# the looks of the sequential choice (seed sets): the pairs still undecided after
# NOISE_SETS get their trees re-scored on sets up to the next look
FRESH_LOOKS = (NOISE_SETS, 16)
# the leaves that read an agent's heading or last step (all the others read positions)
HEADING_READERS = ("alignment", "keep_heading", "limit_turn", "inertia", "misaligned")
WINDOW = 3  # ticks per window of the observed protocol (multiple shooting)
# draws of the hidden frame-0 headings per replicate in the first tick's own score: the
# first tick is the only one they change, so its score is a draw over them; 4 draws
# (the replicates) left its Monte Carlo error larger than the gaps it must rank
FIRST_DRAWS = 16
# the first tick is scored on the share of agents that move in it, which the hidden
# headings do not change for most leaves (they turn which way an agent moves, not
# whether): on every channel, or on the mean speed, trees that differ from the truth
# only in tick 0 -> 1 fit its one draw of the headings (planted 24, 36; 19), and on
# which agents move a truth whose conditions read them pays 1 per agent (47)


class ExtEvaluator(Evaluator):
    """The paper's evaluator (energy score, first-batch normaliser, cache) for extended
    trees: each tree is simulated in its canonical form, the cache keyed by its text.

    A run is S windows of W ticks (multiple shooting, docs/model.md): initial (I, S, N, 2),
    heading0 (I, S, N, 2) and last0 (I, S, N, 2) (the last step, inertia's state; None: a
    full step along heading0) the windows' starts (I = 1, or one per replicate),
    headings (k, S, W, N); a run's metrics are its windows' series end to end,
    (S (W + 1), C); ``starts`` the windows' first frames in the observation. ``first``:
    None, or the first tick's own evaluator (``first_tick``), whose score each tree's
    score adds, normalised alike."""

    def __init__(self, observed, initial, heading0, headings, config, channels, last0=None, **kw):
        super().__init__(observed, initial, headings[:, 0], config, **kw)
        self.heading0 = heading0
        self.last0 = last0
        self.window_headings = headings
        self.channels = channels
        self.trees: dict[str, Node] = {}
        self.starts = list(range(initial.shape[1]))
        # replicates that differ only in drawn headings (and the last steps along them)
        # move alike under a tree that reads neither
        self.moved_starts = len(initial) > 1 and not (initial == initial[:1]).all()
        self.first: ExtEvaluator | None = None

    def window_runs(self, tree: Node) -> int:
        """Runs of ``tree`` over the windows: one if nothing random differs in them."""
        drawn = len(self.initial) > 1 and (self.moved_starts or reads_headings(tree))
        return len(self.window_headings) if tree.stochastic or drawn else 1

    def replicates(self, tree: Node) -> int:
        """Runs ``tree`` needs (the most of the windows' and the first tick's): one if
        nothing random differs between them, so a fresh seed set cannot change its
        score."""
        first = 1 if self.first is None else self.first.replicates(tree)
        return max(self.window_runs(tree), first)

    def simulate_metrics(self, trees: Sequence[Node]) -> list[np.ndarray]:
        counts = [self.window_runs(t) for t in trees]
        windows = self.initial.shape[1]
        chunk = max(1, self.max_runs // windows)
        which = np.repeat(np.arange(len(trees)), counts)  # each run's tree
        reps = np.concatenate([np.arange(c) for c in counts])
        out = []
        for s in range(0, len(which), chunk):
            r = reps[s : s + chunk]
            w = which[s : s + chunk]
            starts = r % len(self.initial)
            last0 = None if self.last0 is None else self.last0[starts]
            pos = simulate_rows(  # each tree of the chunk encoded once for its windows
                trees[w[0] : w[-1] + 1],
                np.repeat(w - w[0], windows),
                self.initial[starts].reshape(-1, *self.initial.shape[2:]),
                self.heading0[starts].reshape(-1, *self.heading0.shape[2:]),
                self.window_headings[r].reshape(-1, *self.window_headings.shape[2:]),
                self.config,
                None if last0 is None else last0.reshape(-1, *last0.shape[2:]),
            )
            m = self.measure(pos)
            out.append(m.reshape(len(r), -1, m.shape[-1]))
        self.runs += len(which)
        return np.split(np.concatenate(out), np.cumsum(counts)[:-1])

    def scores_and_metrics(self, trees: Sequence[Node]) -> tuple[np.ndarray, list[np.ndarray]]:
        """The trees' scores (the windows' and the first tick's) and the windows'
        metrics of their runs."""
        scores, metrics = super().scores_and_metrics(trees)
        if self.first is not None:
            runs = self.first.runs
            scores = scores + [self.first.score_runs(m) for m in self.first.simulate_metrics(trees)]
            self.runs += self.first.runs - runs
        return scores, metrics

    def measure(self, pos: np.ndarray) -> np.ndarray:
        """The windows' metrics (runs, W + 1, C) of their positions (runs, W + 1, N, 2)."""
        return measure(
            pos, self.channels, sensing_distance=self.metric_sensing, period=self.config.period
        )

    def __call__(self, trees: Sequence[Node]) -> np.ndarray:
        forms = [canonical(t) for t in trees]
        for f in forms:
            self.trees.setdefault(f.canonical, f)
        return super().__call__(forms)

    def ranking(self, top: int | None = None) -> list[tuple[Node, float]]:
        items = sorted(self.cache.items(), key=lambda kv: (kv[1], kv[0]))
        return [(self.trees[k], f) for k, f in items[:top]]


def reads_headings(tree: Node) -> bool:
    """Whether ``tree``'s motion depends on the agents' start headings or last steps."""
    return any(n.name in HEADING_READERS for n in tree.nodes())


@dataclass
class ExtendedResult:
    tree: Node  # the parsimonious answer
    fitness: float
    best: Node  # the best-scoring tree
    best_fitness: float
    noise: float  # standard deviation of the best tree's score over fresh seed sets
    by_size: list[dict]  # the best score at each complexity: fit against complexity
    ranking: list[tuple[Node, float]]
    evaluations: int
    runs: int
    seconds: float
    history: list[dict]
    channels: tuple[str, ...]
    search: SearchConfig
    gp: GPConfig
    sim: SimConfig
    normaliser: Normaliser | None = None
    warnings: list[str] = field(default_factory=list)
    window: int | None = WINDOW  # ticks per window of the scoring runs (None: one run)
    # the sequential choice: candidates, the answer after NOISE_SETS, the re-scorings
    fresh_sets: dict = field(default_factory=dict)

    @property
    def paper_tree(self) -> Tree | None:
        from swarmrules.trees.extended import paper_tree

        return paper_tree(self.tree)

    def to_dict(self, top: int = 10) -> dict:
        return {
            "grammar": "extended",
            "tree": self.tree.text,
            "fitness": self.fitness,
            "size": self.tree.size,
            "best_tree": self.best.text,
            "best_fitness": self.best_fitness,
            "seed_noise": self.noise,
            "fit_by_size": self.by_size,
            "ranking": [{"tree": t.text, "fitness": f} for t, f in self.ranking[:top]],
            "evaluations": self.evaluations,
            "runs": self.runs,
            "seconds": self.seconds,
            "channels": list(self.channels),
            "window": self.window,
            "actions": list(self.gp.actions),
            "conditions": list(self.gp.conditions),
            "search": config_dict(self.search),
            "gp": {k: v for k, v in asdict(self.gp).items() if k not in ("actions", "conditions")},
            "sim": config_dict(self.sim),
            "history": self.history,
            "normaliser": self.normaliser.to_dict() if self.normaliser else None,
            "warnings": self.warnings,
            "fresh_sets": self.fresh_sets,
        }


def paper_seeds(actions: Sequence[str], leaves: int) -> list[Node]:
    """Every Sequence of 1..leaves of the library's paper actions (multisets), so that a
    swarm that follows the paper's grammar has its tree evaluated."""
    codes = [ACTIONS.index(a) for a in actions if a in ACTIONS]
    out = []
    for k in range(1, leaves + 1):
        for combo in itertools.combinations_with_replacement(codes, k):
            out.append(from_paper(Tree(combo)))
    return out


def small_seeds(actions: Sequence[str]) -> list[Node]:
    """Every Sequence of one or two of the library's actions, every parameter value
    included (a run of actions is a multiset in canonical form): the short trees a GP
    population of random trees often misses."""
    leaves = leaf_options(tuple(actions))
    pairs = itertools.combinations_with_replacement(leaves, 2)
    return [sequence(a) for a in leaves] + [sequence(a, b) for a, b in pairs]


def extended_start(obs: Trajectory, frame: int, drawn: np.ndarray, sim):
    """The observed state at ``frame``: positions; each agent's heading the direction of
    its last step (long enough to set one) up to it, computed as the simulator sets it
    (an agent's heading is the direction of its last move, docs/model.md), where it never
    moved enough its heading at frame 0 (``start_headings``: the tracker's, else drawn
    per replicate), which it still holds; and its last step (inertia's state), the
    observed displacement frame - 1 -> frame, at frame 0 a full step along the heading
    as the simulator starts a swarm. drawn (I, N, 2): each replicate's frame-0 headings.
    Returns (initial (I', N, 2), heading0 (I', N, 2), last0 (I', N, 2)), I' = 1 when no
    heading is drawn, else I."""
    pos = obs.positions
    step, box = sim.speed * sim.tick, reflecting_box(sim)
    if frame == 0:
        known = _tracked(obs, 0)
        rows = drawn[:1] if known.all() else drawn
        return np.repeat(pos[:1], len(rows), 0), rows, rows * (float(sim.speed) * float(sim.tick))
    heading, known, last = step_headings(
        pos[frame - 1], pos[frame], step, sim.period, box, steps=True
    )
    for f in range(frame - 1, 0, -1):  # an agent that stood still keeps its last move's
        if known.all():
            break
        earlier, moved = step_headings(pos[f - 1], pos[f], step, sim.period, box)
        fill = moved & ~known
        heading[fill] = earlier[fill]
        known |= fill
    if obs.headings is not None:  # the tracker's where it never moved, as at frame 0
        measured = obs.headings[frame]
        use = ~known & np.isfinite(measured)
        heading[use] = unit_headings(measured[use])
        known = known | use
    rows = np.repeat(heading[None], 1 if known.all() else len(drawn), 0)
    rows[:, ~known] = drawn[: len(rows), ~known]
    first = np.ascontiguousarray(pos[frame], dtype=np.float64)[None]
    return np.repeat(first, len(rows), 0), rows, np.repeat(last[None], len(rows), 0)


def _tracked(obs: Trajectory, frame: int) -> np.ndarray:
    """Which agents the tracker gives a heading at ``frame``."""
    if obs.headings is None:
        return np.zeros(obs.agents, dtype=bool)
    return np.isfinite(obs.headings[frame])


def start_headings(obs: Trajectory, rng: np.random.Generator, runs: int) -> np.ndarray:
    """Each replicate's headings at frame 0 (runs, N, 2): the tracker's where it has one,
    else a uniform draw; one draw per agent and replicate, which every window shares, so
    an agent that has not moved yet holds the same heading in each (as in the
    simulator)."""
    rows = unit_headings(np.stack([r.random(obs.agents) * 2 * math.pi for r in rng.spawn(runs)]))
    known = _tracked(obs, 0)
    if known.any():
        rows[:, known] = unit_headings(obs.headings[0][known])
    return rows


def _windows(frames: int, window: int | None, from_zero: bool = False) -> tuple[list[int], int]:
    """Start frames and length (ticks) of the windows: end to end over frames 1 ..
    frames - 1, and, ``from_zero`` (every heading at frame 0 known), first one from frame
    0 so that the first tick is scored too; None or a window as long as that: one run
    from frame 1."""
    ticks = frames - 2
    if window is None or window >= ticks:
        return [1], ticks
    return [0] * from_zero + list(range(1, frames - window, window)), window


def _observation_start(obs, search, sim, rng, runs, window):
    """(start frames (S,), observed series (S, W + 1, N, 2), initial (I, S, N, 2),
    heading0 (I, S, N, 2), last0 (I, S, N, 2) or None: a full step along heading0)."""
    if search.protocol == "paper":
        initial = np.stack([random_initial_positions(r, sim.agents, sim) for r in rng.spawn(runs)])
        heading0 = unit_headings([r.random(sim.agents) * 2 * math.pi for r in rng.spawn(runs)])
        return [0], obs.positions[None], initial[:, None], heading0[:, None], None
    if obs.frames < 3:
        raise InputError(
            "the extended grammar needs at least 3 frames (headings from the first step)"
        )
    starts, ticks = _windows(obs.frames, window, bool(_tracked(obs, 0).all()))
    first = start_headings(obs, rng, runs)
    parts = [extended_start(obs, f, first, sim) for f in starts]
    drawn = max(len(p[0]) for p in parts)
    initial, heading0, last0 = (
        np.stack([np.repeat(p[k], drawn // len(p[k]), 0) for p in parts], axis=1) for k in range(3)
    )
    if search.start_noise > 0:
        noise = search.start_noise
        base = np.repeat(initial[:1], runs, 0)
        initial = np.stack(
            [b + r.normal(0, noise, b.shape) for b, r in zip(base, rng.spawn(runs), strict=True)]
        )
        heading0 = np.repeat(heading0, runs // len(heading0), 0)
        last0 = np.repeat(last0, runs // len(last0), 0)
    observed = np.stack([obs.positions[f : f + ticks + 1] for f in starts])
    return starts, observed, initial, heading0, last0


def _evaluator(observed_pos, initial, heading0, last0, head_rngs, search, sim, channels, runs):
    """The evaluator of windows that start from (initial, heading0, last0), observed
    over observed_pos (S, W + 1, N, 2), each replicate's heading streams from head_rngs."""
    windows, ticks = observed_pos.shape[0], observed_pos.shape[1] - 1
    headings = np.stack(
        [
            draw_headings(r, windows * ticks, sim.agents).reshape(windows, ticks, -1)
            for r in head_rngs
        ]
    )
    observed = measure(
        observed_pos, channels, sensing_distance=sim.sensing_distance, period=sim.period
    ).reshape(-1, len(channels))
    return ExtEvaluator(
        observed, initial, heading0, headings, sim, channels, score=search.score,
        max_runs=runs, last0=last0,
    )  # fmt: skip


class FirstTick(ExtEvaluator):
    """The first tick's evaluator: its metric is the share of agents that move in it,
    (runs, 1, 1), unnormalised (a share is already on the normalised channels' scale)."""

    def measure(self, pos: np.ndarray) -> np.ndarray:
        return moved(pos)


def moved(pos: np.ndarray) -> np.ndarray:
    """(runs, 1, 1): the share of agents whose first step (pos (runs, 2, N, 2)) is long
    enough to set a heading."""
    step = np.linalg.norm(pos[:, 1] - pos[:, 0], axis=-1)
    return (step > STILL).mean(axis=-1)[:, None, None]


def first_tick(obs, search, sim, rng, max_runs, replicates) -> FirstTick:
    """The first tick (frame 0 -> 1), which the windows from frame 1 leave out, scored on
    the share of agents that move in it: ``FIRST_DRAWS`` draws per replicate of the headings the
    tracker does not give at frame 0 (``start_headings``), each with its own heading
    stream and start noise, so a tree that reads them is scored over them (a proper
    score under the uniform hidden headings) and one that does not is deterministic."""
    draws = FIRST_DRAWS * replicates
    drawn = start_headings(obs, rng, draws)
    initial, heading0, last0 = extended_start(obs, 0, drawn, sim)  # one row if none drawn
    if search.start_noise > 0:
        noise = [r.normal(0, search.start_noise, initial.shape[1:]) for r in rng.spawn(draws)]
        initial = initial + np.stack(noise)
        heading0, last0 = (np.repeat(a, draws // len(a), 0) for a in (heading0, last0))
    headings = np.stack([draw_headings(r, 1, sim.agents)[None] for r in rng.spawn(draws)])
    ev = FirstTick(
        moved(obs.positions[None, :2])[0], initial[:, None], heading0[:, None], headings, sim,
        (), score=search.score, max_runs=max_runs, last0=last0[:, None],
    )  # fmt: skip
    ev.norm = Normaliser(np.zeros(1), np.ones(1))
    ev.starts = [0]
    return ev


def build_ext_evaluator(obs, search, sim, rngs, channels, window=None) -> ExtEvaluator:
    """The windows' evaluator, and in the observed protocol, where the windows start at
    frame 1, the first tick's (``first_tick``)."""
    _, init_rng, head_rngs = rngs
    starts, observed_pos, initial, heading0, last0 = _observation_start(
        obs, search, sim, init_rng, len(head_rngs), window
    )
    max_runs = check_extraction(obs.frames, obs.agents, search.replicates, 300)
    ev = _evaluator(
        observed_pos, initial, heading0, last0, head_rngs, search, sim, channels, max_runs
    )
    ev.starts = starts
    if search.protocol != "paper" and starts[0] == 1:
        ev.first = first_tick(obs, search, sim, init_rng, max_runs, len(head_rngs))
    return ev


def complexity(tree: Node) -> int:
    """A description length: one per node, plus for each parameter the bits that name its
    value among its choices (a fixed-length code: 2 for one of 4 noises, 3 for one of 6
    distances). A paper action (no parameter) is simpler than a parameterised one, and a
    finer parameter set costs more, so a parameterised stand-in does not tie with a
    paper tree of one more leaf (``sequence(clustering, noise[60])`` is 5, the paper's
    ``sequence(clustering, clustering, random)`` 4)."""
    return sum(1 + _param_bits(n) for n in tree.nodes())


def nodes_and_params(tree: Node) -> int:
    """A tree's size counting each parameter once, whatever its choices: how far from
    short a tree is for the polish (``polish_starts``), not for parsimony."""
    return sum(1 + len(n.params) for n in tree.nodes())


def _param_bits(node: Node) -> int:
    kinds = CONDITION_PARAMS.get(node.name) or ACTION_PARAMS.get(node.name, ())
    return sum(math.ceil(math.log2(len(_CHOICES[k]))) for k in kinds)


def parsimonious(ranking: list[tuple[Node, float]], tolerance: float) -> tuple[Node, float]:
    """The simplest tree (lowest ``complexity``; then the better score) scoring within
    ``tolerance`` of the best."""
    best = ranking[0][1]
    fits = [(complexity(t), f, t.text, t) for t, f in ranking if f <= best + tolerance]
    _, f, _, tree = min(fits)
    return tree, f


def _by_size(ranking: list[tuple[Node, float]]) -> list[dict]:
    best: dict[int, tuple[float, str]] = {}
    for t, f in ranking:
        c = complexity(t)
        if c not in best or f < best[c][0]:
            best[c] = (f, t.text)
    return [{"complexity": c, "fitness": f, "tree": txt} for c, (f, txt) in sorted(best.items())]


def polish_starts(ranking: list[tuple[Node, float]], polish: int) -> list[tuple[Node, float]]:
    """Where the steepest descent starts: the ``polish`` best trees, the ``polish`` best
    without `random` (the energy score credits a noisy tree's spread, so near a
    deterministic truth the best-ranked trees are often noisy ones), and the best tree of
    each size up to ``SMALL`` (a short truth is often one edit from the best short
    tree, e.g. an action that a condition guards). None when ``polish`` is 0.

    Once a tree fits exactly (``exact``) only the short starts and the trees that score
    0 or less are kept: no tree's expected energy score is below 0 (E|X - y| >= E|X - X'| / 2 by the
    triangle inequality), so a descent from a worse tree toward a better score than the
    best's could only find seed noise (``choose`` re-scores it away), and it walked up
    to ``sweeps`` sweeps of noisy neighbours."""
    if polish <= 0:
        return []
    small: dict[int, tuple[Node, float]] = {}
    for t, f in ranking:
        small.setdefault(nodes_and_params(t), (t, f))
    shorts = [small[c] for c in sorted(small) if c <= SMALL]
    top = [(t, f) for t, f in ranking if f <= 0.0] if exact(ranking) else ranking
    plain = [(t, f) for t, f in top if not t.stochastic]
    starts = {t.text: (t, f) for t, f in top[:polish] + plain[:polish] + shorts}
    return list(starts.values())


def exact(ranking: list[tuple[Node, float]]) -> bool:
    """Whether a tree whose runs nothing random changes scores 0: it reproduces every
    observed window's metrics, the least score any tree can expect."""
    return any(f == 0.0 and not t.stochastic for t, f in ranking)


def fresh_scores(
    obs, search, sim, channels, trees, scores, norm, window=None, sets=range(NOISE_SETS)
) -> np.ndarray:
    """The trees' scores on the fresh seed sets ``sets`` (new heading streams, draws of
    unknown headings and start noise; set k is seeded ``search.seed + 1 + k``) with the
    search's normaliser: (len(sets), trees). A tree whose runs nothing random changes
    keeps its search score ``scores``."""
    out = np.tile(np.asarray(scores, dtype=float), (len(sets), 1))
    for row, k in enumerate(sets):
        rngs = _streams(search.seed + 1 + k, search.replicates)
        ev = build_ext_evaluator(obs, search, sim, rngs, channels, window)
        ev.norm = norm
        moving = [i for i, t in enumerate(trees) if ev.replicates(t) > 1 or len(ev.heading0) > 1]
        if not moving:
            break
        out[row, moving] = ev([trees[i] for i in moving])
    return out


def seed_noise(obs, search, sim, channels, tree: Node, norm: Normaliser, window=None) -> float:
    """Standard deviation of ``tree``'s score over ``NOISE_SETS`` fresh seed sets; 0 for a
    tree whose runs nothing random changes."""
    fresh = fresh_scores(obs, search, sim, channels, [tree], [0.0], norm, window)[:, 0]
    return float(np.std(fresh, ddof=1))


def candidates(ranking: list[tuple[Node, float]], top: int = RESCORED) -> list[int]:
    """Indices into ``ranking`` of the trees the answer is chosen from: the ``top`` best,
    and the best tree of each complexity below the best's."""
    chosen = list(range(min(top, len(ranking))))
    limit = complexity(ranking[0][0])
    seen: set[int] = set()
    for i, (t, _) in enumerate(ranking):
        c = complexity(t)
        if c < limit and c not in seen:
            seen.add(c)
            if i not in chosen:
                chosen.append(i)
    return chosen


def width(extra_bits: int) -> float:
    """How many standard errors of the difference a tree ``extra_bits`` more complex
    must score better by to set a simpler tree aside: ``NOISE_WIDTH`` (a one-sided tail
    of 2.3%) shared among the 2**extra_bits trees its description length can name (a
    Bonferroni bound). The search looked at about that many more trees at that size, and
    the best of many more has a luckier score: 2 at no extra bit, 2.28 at one, 5.10 at
    17."""
    tail = ndtr(-NOISE_WIDTH) / 2.0 ** max(extra_bits, 0)
    return float(-ndtri(tail))


def outscores(gap, se, extra_bits):
    """Whether a rival ``extra_bits`` more complex (negative: simpler) sets a tree aside
    by scoring ``gap`` better, ``se`` the standard error of that difference: by more than
    ``width(extra_bits)`` standard errors (with no spread, by anything). The rule of
    ``choose`` and of the report's rivals (``report.confidence``). Broadcasts."""
    return np.asarray(gap) > np.vectorize(width, otypes=[float])(extra_bits) * np.asarray(se)


def _pair_stats(scores: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(mean, gap [i, j] = mean_i - mean_j, se [i, j] of that gap, each tree's own
    spread over its own sets) of per-candidate fresh scores."""
    mean = np.array([s.mean() for s in scores])
    var_n = np.array([s.var(ddof=1) / len(s) for s in scores])
    return mean, mean[:, None] - mean[None, :], np.sqrt(var_n[:, None] + var_n[None, :])


def _open_pairs(state: np.ndarray, size: np.ndarray, mean: np.ndarray) -> np.ndarray:
    """The undecided pairs [i, j] on which the answer can still turn: i not set aside,
    and no more complex than the simplest tree (then the lower mean) whose every pair
    is decided and none sets it aside (no tree more complex than it can be the answer)."""
    aside = (state == 1).any(axis=1)
    limit = np.inf
    for i in sorted(range(len(size)), key=lambda i: (size[i], mean[i])):
        if not aside[i] and not (state[i] == 0).any():
            limit = size[i]
            break
    rows = ~aside & (size <= limit)
    return (state == 0) & rows[:, None]


def choose(ranking, fresh, more=None) -> tuple[int, int, float]:
    """(reference, answer, noise): the reference is the candidate whose mean fresh score
    is lowest (fresh seeds, so free of the search's winner's curse), the noise the
    standard deviation of its fresh scores, the answer the simplest candidate (then the
    better mean) that no candidate sets aside (``outscores``: by more than ``width(extra
    bits)`` standard errors of the difference of the two means, each tree's own spread
    over its sets; the sets are common to all candidates, but their correlation is not
    relied on): a more complex tree must buy each extra bit. A pair whose runs nothing
    random changes has no spread: the simpler tree must then score as well.

    ``ranking``: the candidates, (tree, search score); fresh (sets, candidates). With
    ``more`` the choice is sequential (``FRESH_LOOKS``): a pair is decided at the first
    look where the rival sets the tree aside, or where the tree scores no worse than
    the rival on the means (the rival has nothing to buy); the pairs still undecided on
    which the answer can turn (``_open_pairs``) get their trees ``more(indices, first
    set, end set)`` -> (sets, indices) more fresh scores, and at the last look (at once
    without ``more``) a pair not set aside is kept."""
    fresh = np.asarray(fresh, dtype=float)
    scores = [fresh[:, i] for i in range(fresh.shape[1])]
    size = np.array([complexity(t) for t, _ in ranking])
    bits = size[None, :] - size[:, None]  # [i, j]: how much more complex the rival j is
    state = np.zeros((len(scores), len(scores)), dtype=int)  # 1 aside, -1 kept, 0 open
    np.fill_diagonal(state, -1)
    looks = [n for n in FRESH_LOOKS if n > len(fresh)] if more is not None else []
    while True:
        mean, gap, se = _pair_stats(scores)
        open_ = state == 0
        state[open_ & outscores(gap, se, bits)] = 1
        kept = gap <= 0.0 if looks else np.ones_like(open_)  # no worse: nothing to buy
        state[(state == 0) & kept] = -1
        pairs = _open_pairs(state, size, mean)
        if not pairs.any():
            break
        trees = np.flatnonzero(pairs.any(axis=0) | pairs.any(axis=1))
        start, stop = len(scores[trees[0]]), looks.pop(0)
        extra = more(trees.tolist(), start, stop)
        for col, i in enumerate(trees):
            scores[i] = np.concatenate([scores[i], extra[:, col]])
    mean = np.array([s.mean() for s in scores])
    ref = int(np.argmin(mean))
    noise = float(scores[ref].std(ddof=1))
    aside = (state == 1).any(axis=1)
    fits = [(size[i], mean[i], i) for i in range(len(ranking)) if not aside[i]]
    return ref, min(fits)[2], noise


def extract_extended(
    obs: Trajectory,
    search: SearchConfig,
    sim: SimConfig | None = None,
    gp: GPConfig | None = None,
    channels=None,
    *,
    paper_leaves: int = 3,
    polish: int = 3,
    window: int | None = WINDOW,
    paper_only: bool = False,
    progress=None,
) -> ExtendedResult:
    """Search the extended grammar for the tree that reproduces ``obs``. ``paper_only``:
    score only the paper's Sequences of 1..``paper_leaves`` leaves (the nine-action
    answer under the same score, for comparison)."""
    start = time.perf_counter()
    sim = sim or SimConfig()
    gp = gp or GPConfig()
    channels = check_channels(channels)
    obs, warnings = prepare_observation(obs, sim)
    sim = candidate_config(obs, sim)
    rngs = _streams(search.seed, search.replicates)
    evaluator = build_ext_evaluator(obs, search, sim, rngs, channels, window)
    seeds = paper_seeds(gp.actions, paper_leaves)
    seeds += [] if paper_only else small_seeds(gp.actions)
    program = GeneticProgram(gp, rngs[0])
    first = seeds + ([] if paper_only else program.ask())
    scores = evaluator(first)  # the first batch fixes the normaliser
    order = np.argsort(scores, kind="stable")[: gp.population]
    program.population = [first[i] for i in order]
    program.seen |= {canonical(t).text for t in seeds}
    program.tell(scores[order])
    while not (program.done or paper_only):
        program.tell(evaluator(program.ask()))
        if progress:
            progress(program.generation, gp.generations, program.history[-1]["best"])
    polish = 0 if paper_only else polish
    for tree0, f0 in polish_starts(evaluator.ranking(), polish):
        local_search(evaluator, tree0, f0, gp)
    if not paper_only:
        prune(evaluator, [t for t, _ in evaluator.ranking(RESCORED)], gp)
    ranking = evaluator.ranking()
    best, best_f = ranking[0]
    pool = [ranking[i] for i in candidates(ranking)]
    fresh = fresh_scores(
        obs, search, sim, channels, [t for t, _ in pool], [f for _, f in pool], evaluator.norm,
        window,
    )  # fmt: skip
    rescored: list[dict] = []

    def more(which: list[int], first: int, end: int) -> np.ndarray:
        cpu = time.process_time()
        out = fresh_scores(
            obs, search, sim, channels, [pool[i][0] for i in which],
            [pool[i][1] for i in which], evaluator.norm, window, range(first, end),
        )  # fmt: skip
        cpu = time.process_time() - cpu
        rescored.append({"sets": [first, end], "trees": len(which), "cpu_seconds": cpu})
        return out

    first_look = pool[choose(pool, fresh)[1]][0].text
    _, answer, noise = choose(pool, fresh, more)
    tree, fit = pool[answer]
    fresh_sets = {"candidates": len(pool), "answer_at_first_look": first_look}
    return ExtendedResult(
        tree=tree,
        fitness=fit,
        best=best,
        best_fitness=best_f,
        noise=noise,
        by_size=_by_size(ranking),
        ranking=ranking,
        evaluations=evaluator.evaluations,
        runs=evaluator.runs,
        seconds=time.perf_counter() - start,
        history=program.history,
        channels=channels,
        search=search,
        gp=gp,
        sim=sim,
        normaliser=evaluator.norm,
        warnings=warnings,
        window=window,
        fresh_sets=fresh_sets | {"rescored": rescored},
    )


def parse_library(actions: str | None, conditions: str | None) -> tuple[tuple, tuple]:
    """``--actions`` / ``--conditions``: comma lists, ``all``, ``paper`` (actions) or
    ``none`` (conditions)."""
    from swarmrules.trees.extended import CONDITIONS, EXT_ACTIONS

    def names(text, every, extra):
        if text is None or text.strip().lower() == "all":
            return every
        word = text.strip().lower()
        if word in extra:
            return extra[word]
        out = []
        for w in (x.strip().lower().replace("-", "_") for x in text.split(",") if x.strip()):
            node = parse_node(w) if w not in every else None
            out.append(w if node is None else node.children[0].name)
        return tuple(dict.fromkeys(out))

    acts = names(actions, EXT_ACTIONS, {"paper": ACTIONS})
    conds = names(conditions, CONDITIONS, {"none": ()})
    return acts, conds
