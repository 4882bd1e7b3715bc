import py_trees
import pytest


@pytest.fixture(autouse=True)
def clean_blackboard():
    """py_trees keeps one global blackboard: start and end every test with it empty."""
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


@pytest.fixture(scope="session")
def robot():
    """An observed world's robot settings, as result.json holds them."""
    return {
        "speed": 0.3,
        "speed_unit": "m/s",
        "tick": 0.5,
        "tick_unit": "s",
        "sensing": 0.1,
        "radius": 0.05,
        "length_unit": "m",
    }
