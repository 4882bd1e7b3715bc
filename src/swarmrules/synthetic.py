"""Synthetic observations: a known tree simulated into a Trajectory, for tests and demos."""

from __future__ import annotations

import numpy as np

from swarmrules.config import SimConfig
from swarmrules.observation import Trajectory
from swarmrules.simulation import draw_headings, random_initial_positions, simulate
from swarmrules.trees import Tree, encode_batch

__all__ = ["observe", "world_settings"]


def world_settings(config: SimConfig) -> dict:
    """The world settings of ``config`` as a swarmrules .npz stores them."""
    out = {"tick": config.tick, "speed": config.speed, "radius": config.radius}
    out["sensing"] = config.sensing
    out["boundary"] = getattr(config, "boundary", "walls")
    return out


def observe(tree: Tree, config: SimConfig, seed: int) -> Trajectory:
    """Simulate `tree` on every agent from a random initial state drawn from `seed`."""
    init_seq, head_seq = np.random.SeedSequence(seed).spawn(2)
    initial = random_initial_positions(np.random.default_rng(init_seq), config.agents, config)
    headings = draw_headings(np.random.default_rng(head_seq), config.ticks, config.agents)
    positions = simulate(encode_batch([tree]), initial[None], headings[None], config)[0]
    return Trajectory(
        positions=positions,
        dt=config.tick,
        arena=tuple(config.arena),
        tree=tree.text,
        seed=seed,
        world=world_settings(config),
    )
