"""The batched swarm simulator (SPEC §2): behaviour trees copied onto every agent."""

from swarmrules.simulation.simulate import (
    desired_vectors,
    draw_headings,
    random_initial_positions,
    simulate,
    simulate_trees,
    wrap_positions,
)

__all__ = [
    "desired_vectors",
    "draw_headings",
    "random_initial_positions",
    "simulate",
    "simulate_trees",
    "wrap_positions",
]
