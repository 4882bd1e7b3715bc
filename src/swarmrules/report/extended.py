"""How much to trust an extraction over the extended grammar (docs/model.md, "Verdict
and fidelity of an extended tree"): the paper path's verdict and fidelity
(``confidence.judge``, ``fidelity.fidelity``) with the extended search's own evaluator.

Each fresh seed set builds the evaluator the search built (``build_ext_evaluator``: the
same windows restarted from the observed states, the same channels, the search's
normaliser), so a fresh score is one more draw of the search's score and the chosen
tree's fresh runs are the fidelity's. Two things differ from the paper's grammar:

- trees move alike when their canonical forms are equal (the search keeps one of each),
  or, for two paper Sequences, when their leaf vectors are proportional;
- parsimony: an alternative more complex than the chosen tree (``complexity``) makes the
  verdict ambiguous only when it scores better by more than the seed noise.

The pictures are a free run of the chosen tree from the observed state at frame 1.
"""

from __future__ import annotations

import itertools

import numpy as np

from swarmrules.observation import Trajectory
from swarmrules.report.confidence import (
    Assessment,
    check_seeds,
    confidence_seeds,
    judge,
    motion_signature,
    replicate_scores,
)
from swarmrules.report.fidelity import Fidelity, fidelity
from swarmrules.search import prepare_observation
from swarmrules.search.extended import (
    ExtendedResult,
    ExtEvaluator,
    build_ext_evaluator,
    complexity,
)
from swarmrules.simulation.extended import simulate_nodes
from swarmrules.trees.extended import Node, paper_tree

__all__ = ["assess_extended", "fresh_evaluator", "free_run", "one_run_fidelity", "signature"]


def signature(node: Node) -> tuple:
    """Equal for two trees that move alike: a paper Sequence's motion signature, else
    the canonical text."""
    paper = paper_tree(node)
    return motion_signature(paper) if paper is not None else ("tree", node.canonical)


def fresh_evaluator(
    obs: Trajectory, result: ExtendedResult, seq: np.random.SeedSequence, window
) -> ExtEvaluator:
    """The search's evaluator on one fresh seed set (its unknown headings, start noise
    and heading streams drawn from ``seq``), without a normaliser yet."""
    init_seq, head_seq = seq.spawn(2)
    heads = [np.random.default_rng(s) for s in head_seq.spawn(result.search.replicates)]
    rngs = (None, np.random.default_rng(init_seq), heads)
    return build_ext_evaluator(obs, result.search, result.sim, rngs, result.channels, window=window)


def free_run(tree: Node, obs: Trajectory, result: ExtendedResult, seq) -> np.ndarray:
    """(frames, agents, 2): ``tree`` run once from the observed state at frame 1 (its
    headings from the first step), after the observed frame 0; in the paper protocol
    from a random start."""
    ev = fresh_evaluator(obs, result, seq, None)
    start = (ev.initial[:1, 0], ev.heading0[:1, 0], ev.window_headings[:1, 0])
    last0 = None if ev.last0 is None else ev.last0[:1, 0]
    pos = simulate_nodes([tree], *start, result.sim, last0)[0]
    if len(pos) < obs.frames:
        pos = np.concatenate([obs.positions[:1], pos])
    return pos


def _metric_frames(ev: ExtEvaluator) -> np.ndarray:
    """The observation's frame of each row of a windowed metric series."""
    ticks = ev.window_headings.shape[2]
    return np.concatenate([s + np.arange(ticks + 1) for s in ev.starts])


def assess_extended(
    result: ExtendedResult,
    traj: Trajectory,
    *,
    window="search",
    alternatives: int = 5,
    seeds: int = 16,
    seed: int | None = None,
    progress=None,
) -> Assessment:
    """Verdict and fidelity of an extended extraction: the top ``alternatives`` trees
    re-scored on ``seeds`` fresh seed sets as the search scored them.

    traj: the observation as given to ``extract_extended``; seed: root of the fresh
    seed sets (default the search seed, under the confidence spawn key); window: ticks
    per window of the fresh runs (default the search's; None: one run from frame 1 to
    the end). ``.confidence.fidelity`` holds the ratio and level ("exact", "faithful",
    "not exact", "not faithful")."""
    check_seeds(seeds)
    window = result.window if window == "search" else window
    obs, _ = prepare_observation(traj, result.sim)
    seqs = confidence_seeds(result.search.seed if seed is None else seed, seeds)
    first = fresh_evaluator(obs, result, seqs[0], window)
    rest = (fresh_evaluator(obs, result, s, window) for s in seqs[1:])
    conf, runs = judge(
        result,
        itertools.chain([first], rest),
        first.observed,
        alternatives=alternatives,
        seeds=seeds,
        channels=result.channels,
        signature=signature,
        complexity=complexity,
        progress=progress,
    )
    positions = free_run(result.tree, obs, result, seqs[0])
    frames = _metric_frames(first)
    return Assessment(
        conf,
        obs,
        result.sim,
        first.observed,
        runs,
        positions,
        result.normaliser,
        result.channels,
        frames,
    )


def one_run_fidelity(
    result: ExtendedResult, traj: Trajectory, *, seeds: int = 16, seed: int | None = None
) -> Fidelity:
    """The chosen tree's fidelity on one run from frame 1 to the end per replicate (no
    windows), on the same fresh seed sets and with the search's normaliser: the measure
    of the paper grammar's observed protocol, to set beside its answers."""
    check_seeds(seeds)
    obs, _ = prepare_observation(traj, result.sim)
    seqs = confidence_seeds(result.search.seed if seed is None else seed, seeds)
    evaluators = [fresh_evaluator(obs, result, s, None) for s in seqs]
    _, runs = replicate_scores([result.tree], evaluators, result.normaliser)
    return fidelity(evaluators[0].observed, runs, result.normaliser, result.channels)
