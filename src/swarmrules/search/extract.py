"""Extraction: the tree whose simulated swarm best matches an observed trajectory."""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

from swarmrules.config import SearchConfig, SimConfig, config_dict
from swarmrules.fitness import Normaliser
from swarmrules.metrics import compute_metrics
from swarmrules.observation import Trajectory, clean, resample
from swarmrules.periodic import unwrap, wrap
from swarmrules.search.evaluator import Evaluator
from swarmrules.search.exhaustive import exhaustive_search
from swarmrules.search.ga import genetic_search
from swarmrules.search.memory import check_extraction
from swarmrules.simulation import draw_headings, random_initial_positions
from swarmrules.trees import N_ACTIONS, Tree

__all__ = [
    "ExtractionResult",
    "build_evaluator",
    "candidate_config",
    "extract",
    "initial_states",
    "prepare_observation",
]


@dataclass
class ExtractionResult:
    tree: Tree
    fitness: float
    evaluations: int  # distinct trees simulated
    cache_hits: int
    runs: int  # simulations, replicates included
    seconds: float
    history: list[dict]  # per generation: best, mean, best_tree
    ranking: list[tuple[Tree, float]]  # distinct trees seen, best first
    search: SearchConfig
    sim: SimConfig
    normaliser: Normaliser | None = None  # lo/hi the search fixed on its first batch
    warnings: list[str] = field(default_factory=list)

    def to_dict(self, top: int = 10) -> dict:
        return {
            "tree": self.tree.text,
            "leaves": self.tree.names,
            "codes": self.tree.codes,
            "fitness": self.fitness,
            "evaluations": self.evaluations,
            "cache_hits": self.cache_hits,
            "runs": self.runs,
            "seconds": self.seconds,
            "search": config_dict(self.search),
            "sim": config_dict(self.sim),
            "ranking": [{"tree": t.text, "fitness": f} for t, f in self.ranking[:top]],
            "history": self.history,
            "normaliser": self.normaliser.to_dict() if self.normaliser else None,
            "warnings": self.warnings,
        }


def prepare_observation(traj: Trajectory, sim: SimConfig) -> tuple[Trajectory, list[str]]:
    """Clean NaN and resample onto the model's tick. On a periodic arena
    (``sim.boundary``) the positions are unwrapped in time first, so that gaps and ticks
    are interpolated the short way round, and wrapped onto the torus after."""
    if sim.boundary == "walls" or not _interpolates(traj, sim.tick):
        cleaned, warnings = clean(traj)
        return resample(cleaned, sim.tick), warnings
    period = tuple(traj.arena)
    flat = dataclasses.replace(traj, positions=unwrap(traj.positions, period))
    cleaned, warnings = clean(flat)
    ticked = resample(cleaned, sim.tick)
    return dataclasses.replace(ticked, positions=wrap(ticked.positions, period)), warnings


def _interpolates(traj: Trajectory, tick: float) -> bool:
    """Whether cleaning or resampling will interpolate between frames (gaps to fill, or
    ticks between frames). When neither does, a periodic observation is used as it is:
    unwrapping and wrapping again would change the last bits of an exact file."""
    ratio = tick / traj.dt
    return traj.has_missing or abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio)


def candidate_config(obs: Trajectory, sim: SimConfig) -> SimConfig:
    """The candidates live in the observation's world: its arena, agents and duration;
    the boundary (walls or periodic) is ``sim.boundary``."""
    return dataclasses.replace(sim, arena=tuple(obs.arena), agents=obs.agents, ticks=obs.frames - 1)


def _streams(seed: int, replicates: int) -> tuple[np.random.Generator, ...]:
    ga, init, heads = np.random.SeedSequence(seed).spawn(3)
    return (
        np.random.default_rng(ga),
        np.random.default_rng(init),
        [np.random.default_rng(s) for s in heads.spawn(replicates)],
    )


def initial_states(
    obs: Trajectory, search: SearchConfig, sim: SimConfig, rng: np.random.Generator, runs: int
) -> np.ndarray:
    """(I, agents, 2) starts of the candidates' runs: I = 1 (the observed first frame,
    shared) or I = runs (one start per replicate; see docs/model.md)."""
    if search.protocol == "paper":  # a fresh start per replicate: part of what is random
        return np.stack([random_initial_positions(r, sim.agents, sim) for r in rng.spawn(runs)])
    first = np.ascontiguousarray(obs.positions[0], dtype=np.float64)
    if search.start_noise == 0:
        return first[None]
    # the first frame is a measurement: each replicate starts from a draw around it
    noise = search.start_noise
    return np.stack([first + r.normal(0.0, noise, first.shape) for r in rng.spawn(runs)])


def first_batch(search: SearchConfig) -> int:
    """Trees in the search's first batch: the population, or every tree."""
    if search.method == "exhaustive":
        return math.comb(search.leaves + N_ACTIONS - 1, N_ACTIONS - 1)
    return search.population


def build_evaluator(
    obs: Trajectory, search: SearchConfig, sim: SimConfig, rngs=None, metric_sensing=None
) -> Evaluator:
    """The search's evaluator; ``rngs`` default to the streams of ``search.seed``, so a
    second evaluator (another sensing range) shares the search's starts and headings."""
    # refused now, with the estimate, if it cannot fit the memory budget
    max_runs = check_extraction(obs.frames, obs.agents, search.replicates, first_batch(search))
    _, init_rng, head_rngs = rngs or _streams(search.seed, search.replicates)
    initial = initial_states(obs, search, sim, init_rng, len(head_rngs))
    headings = np.stack([draw_headings(r, sim.ticks, sim.agents) for r in head_rngs])
    metric = sim.sensing_distance if metric_sensing is None else metric_sensing
    observed = compute_metrics(obs.positions, sensing_distance=metric, period=sim.period)
    return Evaluator(
        observed, initial, headings, sim, search.score, max_runs=max_runs, metric_sensing=metric
    )


def extract(
    obs: Trajectory,
    search: SearchConfig,
    sim: SimConfig | None = None,
    progress=None,
    wrap=None,
) -> ExtractionResult:
    """Search for the tree that reproduces `obs`; it is cleaned and resampled onto the
    model's tick first (a no-op for a trajectory that already is). ``wrap``, if given,
    turns the search's evaluator into the one the search calls (it must offer the same
    ``evaluations``, ``hits``, ``runs``, ``norm`` and ``ranking``), e.g. to score each
    tree holding `separation` at several sensing ranges (``world.sensing``)."""
    start = time.perf_counter()
    sim = sim or SimConfig()
    obs, warnings = prepare_observation(obs, sim)
    sim = candidate_config(obs, sim)
    rngs = _streams(search.seed, search.replicates)
    evaluator = build_evaluator(obs, search, sim, rngs)
    if wrap is not None:
        evaluator = wrap(evaluator)
    if search.method == "exhaustive":
        tree, best, history = exhaustive_search(evaluator, search.leaves, progress)
    else:
        tree, best, history = genetic_search(evaluator, search, rngs[0], progress)
    return ExtractionResult(
        tree=tree,
        fitness=best,
        evaluations=evaluator.evaluations,
        cache_hits=evaluator.hits,
        runs=evaluator.runs,
        seconds=time.perf_counter() - start,
        history=history,
        ranking=evaluator.ranking(),
        search=search,
        sim=sim,
        normaliser=evaluator.norm,
        warnings=warnings,
    )
