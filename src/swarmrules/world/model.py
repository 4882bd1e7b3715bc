"""The observation in the model's units, and back (docs/model.md, "The world from the
observation").

The search runs in one fixed system of units whatever the file's: lengths are scaled so
that the agents' radius is the paper's 0.25, and one decision tick is one time unit.
Then the same swarm in m, mm or px (any scale) is the same model problem, and the
simulator's and metrics' absolute constants (overlap tolerance, the mode window) mean
the same thing relative to a body. For the paper's own world the scale is exactly 1, so
the search is bit for bit the one before.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from swarmrules.config import SimConfig
from swarmrules.observation import Trajectory
from swarmrules.world.record import World

__all__ = ["MODEL_RADIUS", "model_scale", "to_model", "given_by_file", "sim_boundary"]

MODEL_RADIUS = 0.25  # the paper's radius: the model's length unit is radius / 0.25


def model_scale(world: World) -> float:
    """Model lengths per observation length."""
    return MODEL_RADIUS / float(world.radius.value)


def sim_boundary() -> bool:
    """Whether this simulator has periodic boundaries (``SimConfig.boundary``)."""
    return "boundary" in {f.name for f in dataclasses.fields(SimConfig)}


def model_config(world: World, agents: int = 20, ticks: int = 100) -> SimConfig:
    """The SimConfig of ``world`` in model units, validated as a whole."""
    s = model_scale(world)
    base = SimConfig()
    extra = {}
    if sim_boundary():
        extra["boundary"] = world.boundary.value
        extra["walls"] = world.walls.value
    w, h = world.arena.value
    return dataclasses.replace(
        base,
        arena=(w * s, h * s),
        radius=MODEL_RADIUS,
        speed=float(world.speed.value) * float(world.tick.value) * s,
        tick=1.0,
        sensing=float(world.sensing.value) * s,
        agents=agents,
        ticks=ticks,
        **extra,
    )


def to_model(world: World, ticked: Trajectory) -> tuple[Trajectory, SimConfig]:
    """(the observation on its ticks in model units, the model's SimConfig)."""
    s = model_scale(world)
    sim = model_config(world, agents=ticked.agents, ticks=ticked.frames - 1)
    pos = (ticked.positions - np.asarray(world.origin)) * s
    if world.boundary.value == "periodic":
        pos = np.mod(pos, np.asarray(sim.arena))
    elif s == 1.0 and world.origin == (0.0, 0.0):
        pos = ticked.positions  # the paper's world: exactly the file's numbers
    obs = dataclasses.replace(ticked, positions=pos, dt=1.0, arena=sim.arena, scale=None)
    return obs, sim


def given_by_file(traj: Trajectory) -> dict:
    """The world values a file fixes: its world settings (a swarmrules .npz) and its
    arena unless that was only the data's bounding box."""
    out = {}
    for name, value in (traj.world or {}).items():
        out[name] = (tuple(value) if isinstance(value, list) else value, "from the file")
    source = traj.meta.get("arena_source", "file")
    if source != "bounding box":
        how = "from the file" if source == "file" else f"given ({source})"
        out["arena"] = (traj.arena, how)
    return out
