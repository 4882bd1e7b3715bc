"""Shared fixtures: short simulated swarms, their videos, and an in-process CLI."""

import pytest

from swarmrules.config import SimConfig
from swarmrules.observation import Trajectory
from swarmrules.synthetic import observe
from swarmrules.trees import parse_tree


def _assert_one_error(code, err, *, match=""):
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith("error:"), err
    assert match.lower() in lines[0].lower(), lines[0]


@pytest.fixture
def one_error():
    """assert_one_error(code, err, match=...): exit 2 and a single `error:` line."""
    return _assert_one_error


def simulated(tree: str, *, ticks: int = 20, agents: int = 20, seed: int = 3) -> Trajectory:
    return observe(parse_tree(tree), SimConfig(agents=agents, ticks=ticks), seed)


@pytest.fixture
def sim():
    """sim(tree, ticks=20, agents=20, seed=3): a simulated trajectory."""
    return simulated


@pytest.fixture(scope="session")
def spread_swarm() -> Trajectory:
    """20 agents that keep apart (separation + random): 20 ticks, 201 frames at 10 fps."""
    return simulated("S S R", ticks=20)
