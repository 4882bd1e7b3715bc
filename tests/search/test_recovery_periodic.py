"""Extraction on a torus: planted periodic targets recovered; gaps filled the short way."""

import numpy as np
import pytest

from swarmrules.config import SearchConfig, SimConfig
from swarmrules.observation import Trajectory
from swarmrules.search import extract, prepare_observation
from swarmrules.synthetic import observe
from swarmrules.trees import multiset_exact, parse_tree

TORUS = SimConfig(boundary="periodic", agents=15, ticks=60)


@pytest.mark.parametrize("target", ["A NE S", "C C SW", "R NE D"])
def test_a_planted_periodic_target_is_recovered(target):
    obs = observe(parse_tree(target), TORUS, seed=4)
    assert np.abs(np.diff(obs.positions, axis=0)).max() > 4.0  # it does cross the seam
    result = extract(obs, SearchConfig(seed=1), SimConfig(boundary="periodic"))
    assert result.sim.boundary == "periodic"
    assert multiset_exact(result.tree, parse_tree(target)), result.tree.text
    if "R" not in target.split():
        assert result.fitness == 0.0  # replayed bit for bit on the torus


def test_a_gap_across_the_seam_is_filled_the_short_way():
    pos = np.array([[[7.6, 2.0]], [[np.nan, np.nan]], [[0.4, 2.0]], [[0.8, 2.0]]])
    traj = Trajectory(positions=pos, dt=1.0, arena=(8.0, 8.0))
    torus, _ = prepare_observation(traj, SimConfig(boundary="periodic"))
    assert np.allclose(torus.positions[:, 0, 0], [7.6, 0.0, 0.4, 0.8])
    walls, _ = prepare_observation(traj, SimConfig())
    assert np.allclose(walls.positions[1, 0, 0], 4.0)  # between walls: straight across
