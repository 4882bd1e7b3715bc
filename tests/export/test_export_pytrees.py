"""The py_trees controller ticks, and its leaves add up to the simulator's own vectors."""

import importlib.util
import math
import subprocess
import sys

import numpy as np
import py_trees
import pytest

from swarmrules.config import SimConfig
from swarmrules.export import LEAF_CLASSES, build_pytrees, to_pytrees_script
from swarmrules.export.pytrees_leaves import NAMESPACE
from swarmrules.simulation import desired_vectors
from swarmrules.trees import ACTIONS, FAILING_LEAF, Tree, parse_tree, random_trees

ATOL = 1e-12  # same arithmetic as the kernel up to the order of a few additions
SUCCESS = py_trees.common.Status.SUCCESS
FAILURE = py_trees.common.Status.FAILURE


def tick_all(controller, positions, headings):
    """Tick the controller once per agent: (vectors (N, 2), success (N,))."""
    vectors, ok = [], []
    for i in range(len(positions)):
        others = np.delete(positions, i, axis=0)
        status, vector = controller.tick_agent(positions[i], others, headings[i])
        vectors.append(vector)
        ok.append(status == SUCCESS)
    return np.array(vectors).reshape(-1, 2), np.array(ok)


def assert_matches_simulator(tree, positions, headings=None, config=None):
    positions = np.asarray(positions, dtype=float)
    config = config or SimConfig()
    if headings is None:
        headings = np.random.default_rng(len(positions)).random(len(positions)) * 2 * math.pi
    expected, status = desired_vectors(np.array(tree.leaves), positions, headings, config)
    got, ok = tick_all(build_pytrees(tree, config), positions, headings)
    np.testing.assert_allclose(got, expected, rtol=0, atol=ATOL)
    np.testing.assert_array_equal(ok, status)
    return got


D = SimConfig().sensing_distance  # 1.0 m centre to centre

# Hand-made neighbourhoods, each aimed at a boundary of one action or another.
NEIGHBOURHOODS = {
    # separation: one neighbour exactly at the sensing distance (sensed), one just
    # beyond (not sensed), one well inside, one far away
    "sensing_edge": [(0.0, 0.0), (D, 0.0), (0.0, D + 1e-9), (-0.3, 0.4), (3.0, 3.0)],
    "just_beyond": [(0.0, 0.0), (0.0, -(D + 1e-12)), (D * 1.0000001, 0.0)],
    # symmetric neighbours cancel: separation and aggregation give the zero vector
    "symmetric_ring": [(2.0, 2.0), (1.5, 2.0), (2.5, 2.0), (2.0, 1.5), (2.0, 2.5)],
    # two agents on the same spot: no direction between them
    "coincident": [(1.0, 1.0), (1.0, 1.0), (1.6, 1.0), (4.0, 5.0)],
    # clustering ties: two nearest at the same distance (the first listed wins)
    "tie": [(0.0, 0.0), (0.0, 2.0), (2.0, 0.0), (-3.0, -3.0)],
    "pair": [(0.5, 0.5), (1.2, 0.5)],
    "alone": [(4.0, 4.0)],
    "crowd": (np.random.default_rng(3).random((20, 2)) * 3.0).tolist(),
    "arena": (np.random.default_rng(4).random((20, 2)) * 8.0).tolist(),
}
SINGLE = [Tree((i,)) for i in range(len(ACTIONS))]
MIXED = [
    Tree(tuple(range(len(ACTIONS)))),
    parse_tree("A NE R"),
    parse_tree("S S S C"),
    parse_tree("A D"),  # a cancelling pair: exactly zero
    parse_tree("NE SW R R"),
] + random_trees(5, 12, 6, cancelling_rule=False)


@pytest.mark.parametrize("name", NEIGHBOURHOODS)
@pytest.mark.parametrize("tree", SINGLE, ids=lambda t: t.codes)
def test_every_action_matches_simulator(tree, name):
    got = assert_matches_simulator(tree, NEIGHBOURHOODS[name])
    norms = np.linalg.norm(got, axis=1)
    assert np.all((np.abs(norms - 1) < 1e-12) | (norms == 0))  # a unit or zero vector


@pytest.mark.parametrize("name", NEIGHBOURHOODS)
@pytest.mark.parametrize("tree", MIXED, ids=lambda t: t.codes)
def test_mixed_trees_match_simulator(tree, name):
    assert_matches_simulator(tree, NEIGHBOURHOODS[name])


@pytest.mark.parametrize(
    "config",
    [
        SimConfig(sensing=0.2),  # sensing distance 0.7 m
        SimConfig(sensing=0.0, radius=0.1),  # touching only
        SimConfig(perception_range=1.5),  # A, D, C limited too
        SimConfig(perception_range=D),
    ],
    ids=["sensing0.7", "sensing0.2", "perception1.5", "perception1.0"],
)
@pytest.mark.parametrize("tree", [*SINGLE[:4], MIXED[0]], ids=lambda t: t.codes)
def test_other_sensing_ranges_match_simulator(tree, config):
    d, p = config.sensing_distance, min(config.perception_range, 5.0)
    edge = [(0.0, 0.0), (d, 0.0), (0.0, -d), (0.0, d + 1e-9), (p, 0.0), (0.0, p + 1e-9)]
    assert_matches_simulator(tree, edge, config=config)
    assert_matches_simulator(tree, NEIGHBOURHOODS["crowd"], config=config)


def test_separation_boundary_by_hand():
    controller = build_pytrees(parse_tree("S"))
    _, at_edge = controller.tick_agent((0.0, 0.0), [(1.0, 0.0)], 0.0)
    _, beyond = controller.tick_agent((0.0, 0.0), [(1.0 + 1e-9, 0.0)], 0.0)
    assert at_edge == (-1.0, 0.0) and beyond == (0.0, 0.0)


def test_random_follows_heading():
    controller = build_pytrees(parse_tree("R"))
    _, (x, y) = controller.tick_agent((0.0, 0.0), [], math.pi / 2)
    assert (x, y) == pytest.approx((0.0, 1.0), abs=1e-15)


def test_random_without_heading_draws_one_from_the_seed():
    def draws(seed):
        controller = build_pytrees(parse_tree("R"), seed=seed)
        return [controller.tick_agent((0.0, 0.0), [])[1] for _ in range(5)]

    first = draws(7)
    assert first == draws(7) and first != draws(8)
    assert all(math.isclose(math.hypot(*v), 1.0) for v in first)


@pytest.mark.parametrize("leaves", [(0, FAILING_LEAF, 5), (FAILING_LEAF,), (3, 4, FAILING_LEAF)])
def test_failing_leaf_stops_the_sequence(leaves):
    tree = Tree(leaves)
    assert_matches_simulator(tree, NEIGHBOURHOODS["crowd"])
    controller = build_pytrees(tree)
    status, _ = controller.tick_agent((0.0, 0.0), [(1.0, 1.0)], 0.0)
    assert status == FAILURE and controller.status == FAILURE
    stop = leaves.index(FAILING_LEAF)
    after = controller.children[stop + 1 :]  # never ticked
    assert all(c.status == py_trees.common.Status.INVALID for c in after)


def test_controller_is_a_py_trees_sequence_of_leaves():
    tree = parse_tree("A NE R A")
    controller = build_pytrees(tree)
    assert isinstance(controller, py_trees.composites.Sequence)
    assert controller.memory is False
    assert [type(c) for c in controller.children] == [LEAF_CLASSES[n] for n in tree.names]
    assert [type(c).__name__ for c in controller.children] == [
        "Aggregation",
        "NorthEast",
        "Random",
        "Aggregation",
    ]
    assert all(isinstance(c, py_trees.behaviour.Behaviour) for c in controller.children)


def test_ticked_through_the_blackboard_and_behaviour_tree():
    """The plain py_trees way: write the neighbourhood, tick a BehaviourTree, read back."""
    tree = parse_tree("A NE C")
    controller = build_pytrees(tree, namespace="/robot7")
    host = py_trees.blackboard.Client(name="host", namespace="/robot7")
    for key in ("position", "others", "heading", "desired"):
        host.register_key(key=key, access=py_trees.common.Access.WRITE)
    positions = np.array([(1.0, 1.0), (2.0, 1.0), (1.0, 3.0)])
    expected, _ = desired_vectors(np.array(tree.leaves), positions, np.zeros(3), SimConfig())
    bt = py_trees.trees.BehaviourTree(controller)
    for _ in range(3):  # repeated ticks do not accumulate: desired restarts at zero
        host.position, host.others, host.heading = tuple(positions[0]), positions[1:], 0.0
        bt.tick()
        assert controller.status == SUCCESS
        np.testing.assert_allclose(host.desired, expected[0], rtol=0, atol=ATOL)


def test_controllers_in_separate_namespaces_do_not_interfere():
    a = build_pytrees(parse_tree("NE"), namespace="/a")
    b = build_pytrees(parse_tree("SW"), namespace="/b")
    a.tick_agent((0.0, 0.0), [], 0.0)
    b.tick_agent((0.0, 0.0), [], 0.0)
    assert a.blackboard.desired == pytest.approx((2**-0.5, 2**-0.5))
    assert b.blackboard.desired == pytest.approx((-(2**-0.5), -(2**-0.5)))


# -------------------------------------------------------------------------- the script
def load_script(path):
    spec = importlib.util.spec_from_file_location("exported_controller", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_script_runs_standalone(tmp_path):
    path = tmp_path / "controller.py"
    path.write_text(to_pytrees_script(parse_tree("A NE R S")))
    result = subprocess.run(
        [sys.executable, "-I", str(path)], capture_output=True, text=True, cwd=tmp_path
    )
    assert result.returncode == 0, result.stderr
    assert "SwarmController" in result.stdout and "SUCCESS" in result.stdout


def test_script_does_not_import_swarmrules():
    script = to_pytrees_script(parse_tree("A R"))
    imports = [ln for ln in script.splitlines() if ln.startswith(("import ", "from "))]
    assert imports == [
        "from __future__ import annotations",
        "import math",
        "import random",
        "import py_trees",
    ]


@pytest.mark.parametrize("config", [SimConfig(), SimConfig(sensing=0.2, perception_range=2.0)])
def test_script_controller_matches_simulator(tmp_path, config):
    tree = Tree(tuple(range(len(ACTIONS))))
    path = tmp_path / "controller.py"
    path.write_text(to_pytrees_script(tree, config))
    module = load_script(path)
    written = (module.TREE, module.SENSING, module.PERCEPTION)
    assert written == (tree.names, config.sensing_distance, config.perception_range)
    positions = np.asarray(NEIGHBOURHOODS["crowd"])
    headings = np.linspace(0, 6, len(positions))
    expected, _ = desired_vectors(np.array(tree.leaves), positions, headings, config)
    got, ok = tick_all(module.build(namespace="/script"), positions, headings)
    np.testing.assert_allclose(got, expected, rtol=0, atol=ATOL)
    assert ok.all()


def test_default_namespace():
    controller = build_pytrees(parse_tree("NE"))
    controller.tick_agent((0.0, 0.0), [], 0.0)
    reader = py_trees.blackboard.Client(name="reader", namespace=NAMESPACE)
    reader.register_key(key="desired", access=py_trees.common.Access.READ)
    assert reader.desired == pytest.approx((2**-0.5, 2**-0.5))
