import py_trees
import pytest


@pytest.fixture(autouse=True)
def clean_blackboard():
    """py_trees keeps one global blackboard: start and end every test with it empty."""
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()
