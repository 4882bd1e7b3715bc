"""A small extraction and its assessment, shared by the report tests (built once)."""

import pytest

from swarmrules.config import SearchConfig, SimConfig
from swarmrules.report import assess
from swarmrules.search import extract
from swarmrules.synthetic import observe
from swarmrules.trees import parse_tree

SMALL = SimConfig(agents=10, ticks=30)


def small_case(tree: str, seed: int = 7, **search):
    """(observation, extraction result, assessment) of a planted tree in a small world."""
    obs = observe(parse_tree(tree), SMALL, seed=seed)
    cfg = SearchConfig(**({"population": 20, "generations": 6, "seed": 3} | search))
    result = extract(obs, cfg)
    return obs, result, assess(result, obs, seeds=8)


@pytest.fixture(scope="session")
def stochastic_case():
    """A stochastic target (it holds `random`), searched exhaustively: the exact optimum."""
    return small_case("A NE R", method="exhaustive")


@pytest.fixture(scope="session")
def record(stochastic_case):
    """The result.json record of the stochastic case, as the CLI builds it."""
    obs, result, judged = stochastic_case
    return (
        result.to_dict()
        | {"input": "obs.npz", "true_tree": obs.tree, "versions": {}}
        | judged.confidence.to_dict()
    )
