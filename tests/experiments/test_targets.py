"""Targets and seeds: functions of (seed, index), drawn with the cancelling rule."""

import math

import pytest

from swarmrules.config import SearchConfig, SimConfig
from swarmrules.errors import InputError
from swarmrules.experiments.targets import BenchmarkConfig, target_spec, target_specs
from swarmrules.trees import has_cancelling_pair


def test_targets_are_a_function_of_seed_and_index():
    big = target_specs(BenchmarkConfig(targets=40, seed=3))
    small = target_specs(BenchmarkConfig(targets=10, seed=3))
    assert big[:10] == small  # the first k targets of n are the k targets of k
    assert target_spec(3, 25, 3) == big[25]
    assert target_specs(BenchmarkConfig(targets=10, seed=4)) != small
    assert len({s.observation_seed for s in big}) == 40
    assert not any(has_cancelling_pair(s.tree) for s in big)
    assert all(len(s.tree.leaves) == 3 for s in big)


def test_config_round_trip_and_search_seed_ignored():
    cfg = BenchmarkConfig(
        targets=7,
        seed=5,
        search=SearchConfig(leaves=4, score="distance", replicates=1, seed=99),
        sim=SimConfig(agents=9, perception_range=math.inf),
    )
    again = BenchmarkConfig.from_dict(cfg.to_dict())
    assert again == cfg and again.to_dict() == cfg.to_dict()
    assert cfg.search.seed == 0  # per-target seeds: the template's seed is not part of it


@pytest.mark.parametrize("bad", [{"targets": 0}, {"source": "camera"}, {"seed": -1}])
def test_bad_config_is_an_input_error(bad):
    with pytest.raises(InputError):
        BenchmarkConfig(**bad)


def test_from_dict_refuses_garbage():
    with pytest.raises(InputError):
        BenchmarkConfig.from_dict({"targets": 3})
