"""End to end: planted targets are recovered from their trajectories."""

import pytest

from swarmrules.config import SearchConfig, SimConfig
from swarmrules.search import extract
from swarmrules.synthetic import observe
from swarmrules.trees import ACTIONS, multiset_exact, random_trees

RANDOM = ACTIONS.index("random")
TARGETS = random_trees(31, 8, leaves=3)


@pytest.mark.parametrize("index", range(len(TARGETS)))
def test_ga_defaults_recover_planted_targets(index):
    target = TARGETS[index]
    obs = observe(target, SimConfig(), seed=100 + index)
    result = extract(obs, SearchConfig(seed=index))
    assert multiset_exact(result.tree, target), (target.text, result.tree.text)
    if RANDOM not in target.leaves:
        # deterministic targets are reproduced exactly: the same start, the same motion
        assert result.fitness == 0.0


def test_exhaustive_recovers_a_two_leaf_target():
    target = random_trees(5, 1, leaves=2)[0]
    obs = observe(target, SimConfig(agents=12, ticks=50), seed=8)
    result = extract(obs, SearchConfig(leaves=2, method="exhaustive"))
    assert multiset_exact(result.tree, target)
    assert result.evaluations == 45
