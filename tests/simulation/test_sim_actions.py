"""The per-tick output of a tree (``desired_vectors``) on hand-made neighbourhoods."""

import math

import numpy as np
import pytest

from swarmrules.config import SimConfig
from swarmrules.simulation import desired_vectors, kernels
from swarmrules.trees import ACTIONS, FAILING_LEAF, Status, action_index, tick_sequence

CFG = SimConfig()
S2 = 1 / math.sqrt(2)


def vectors(tree, positions, headings=None, config=CFG):
    """Summed leaf vectors of every agent for a tree given as short codes ('A NE')."""
    leaves = np.array([action_index(w) for w in tree.split()], dtype=np.int64)
    positions = np.asarray(positions, dtype=float)
    if headings is None:
        headings = np.zeros(len(positions))
    vec, ok = desired_vectors(leaves, positions, np.asarray(headings, dtype=float), config)
    assert ok.all()
    return vec


def test_kernel_codes_follow_the_action_table():
    names = [
        "AGGREGATION",
        "DISPERSION",
        "SEPARATION",
        "CLUSTERING",
        "RANDOM",
        "NORTH_EAST",
        "NORTH_WEST",
        "SOUTH_EAST",
        "SOUTH_WEST",
    ]
    assert [getattr(kernels, n) for n in names] == list(range(len(ACTIONS)))
    assert [n.lower() for n in names] == list(ACTIONS)
    assert kernels.FAILING == FAILING_LEAF
    assert len(ACTIONS) == kernels.N_ACTIONS


def test_aggregation_points_to_the_centroid_of_the_others():
    pos = [(1.0, 1.0), (3.0, 1.0), (1.0, 3.0)]
    v = vectors("A", pos)
    # agent 0: others' centroid (2, 2) -> (1, 1)/sqrt 2
    np.testing.assert_allclose(v[0], [S2, S2], atol=1e-15)
    # agent 1: others' centroid (1, 2): direction (-2, 1)/sqrt 5
    np.testing.assert_allclose(v[1], np.array([-2.0, 1.0]) / math.sqrt(5), atol=1e-15)
    np.testing.assert_allclose(v[2], np.array([1.0, -2.0]) / math.sqrt(5), atol=1e-15)


def test_aggregation_at_the_centroid_and_alone_is_zero():
    # agent 0 sits exactly on the centroid of the other two
    v = vectors("A", [(2.0, 2.0), (1.0, 2.0), (3.0, 2.0)])
    assert np.array_equal(v[0], [0.0, 0.0])
    assert np.array_equal(vectors("A D C S", [(4.0, 4.0)]), [[0.0, 0.0]])


def test_dispersion_is_exactly_minus_aggregation():
    rng = np.random.default_rng(3)
    pos = rng.uniform(0.25, 7.75, size=(12, 2))
    for config in (CFG, SimConfig(perception_range=2.5)):
        a = vectors("A", pos, config=config)
        d = vectors("D", pos, config=config)
        assert np.array_equal(d, -a)
        assert np.any(a != 0)


def test_separation_sums_unit_vectors_of_sensed_neighbours():
    pos = [(2.0, 2.0), (2.5, 2.0), (2.0, 2.75), (5.0, 5.0)]
    v = vectors("S", pos)
    # agent 0 senses 1 (east, 0.5 m) and 2 (north, 0.75 m): (-1, 0) + (0, -1), normalised
    np.testing.assert_allclose(v[0], [-S2, -S2], atol=1e-15)
    # agent 1 senses 0 (west) and 2 (0.9 m away): (1, 0) + (0.5, -0.75)/0.9014
    s = np.array([1.0, 0.0]) + np.array([0.5, -0.75]) / math.hypot(0.5, 0.75)
    np.testing.assert_allclose(v[1], s / np.linalg.norm(s), atol=1e-15)
    # agent 3 senses nobody: zero
    assert np.array_equal(v[3], [0.0, 0.0])


def test_separation_boundary_is_inclusive_at_one_metre():
    assert CFG.sensing_distance == 1.0
    inside = vectors("S", [(2.0, 2.0), (3.0, 2.0)])
    np.testing.assert_array_equal(inside[0], [-1.0, 0.0])
    np.testing.assert_array_equal(inside[1], [1.0, 0.0])
    outside = vectors("S", [(2.0, 2.0), (3.0001, 2.0)])
    np.testing.assert_array_equal(outside, np.zeros((2, 2)))


def test_separation_cancelling_neighbours_and_coincident_agents_give_zero():
    ring = [(2.0, 2.0), (1.5, 2.0), (2.5, 2.0), (2.0, 1.5), (2.0, 2.5)]
    assert np.array_equal(vectors("S", ring)[0], [0.0, 0.0])
    # agent 1 is on top of agent 0 (skipped), agent 2 is 0.6 m east
    v = vectors("S", [(1.0, 1.0), (1.0, 1.0), (1.6, 1.0)])
    np.testing.assert_array_equal(v[0], [-1.0, 0.0])
    np.testing.assert_array_equal(v[1], [-1.0, 0.0])


def test_clustering_points_to_the_nearest_other_lowest_index_on_ties():
    pos = [(4.0, 4.0), (5.0, 4.0), (4.0, 5.0), (0.5, 0.5)]
    v = vectors("C", pos)
    np.testing.assert_array_equal(v[0], [1.0, 0.0])  # 1 and 2 tie at 1 m: index 1 wins
    np.testing.assert_array_equal(v[1], [-1.0, 0.0])
    np.testing.assert_array_equal(v[2], [0.0, -1.0])
    # agent 3's nearest is 0, at any distance
    np.testing.assert_allclose(v[3], [S2, S2], atol=1e-15)


def test_clustering_on_a_coincident_agent_is_zero():
    v = vectors("C", [(1.0, 1.0), (1.0, 1.0), (3.0, 1.0)])
    assert np.array_equal(v[0], [0.0, 0.0])
    np.testing.assert_array_equal(v[2], [-1.0, 0.0])


def test_perception_range_limits_aggregation_and_clustering():
    pos = [(1.0, 1.0), (1.0, 2.0), (6.0, 1.0)]
    unlimited = vectors("A", pos)
    np.testing.assert_allclose(unlimited[0], np.array([2.5, 0.5]) / math.hypot(2.5, 0.5))
    near = SimConfig(perception_range=2.0)
    np.testing.assert_allclose(vectors("A", pos, config=near)[0], [0.0, 1.0], atol=1e-15)
    np.testing.assert_allclose(vectors("D", pos, config=near)[0], [0.0, -1.0], atol=1e-15)
    # agent 2 sees nobody within 2 m: zero for aggregation and clustering
    assert np.array_equal(vectors("A", pos, config=near)[2], [0.0, 0.0])
    assert np.array_equal(vectors("C", pos, config=near)[2], [0.0, 0.0])
    np.testing.assert_array_equal(vectors("C", pos)[2], [-1.0, 0.0])  # agent 0, 5 m west
    # the boundary is inclusive: agent 1 exactly 1 m away is seen with a 1 m range
    exact = SimConfig(perception_range=1.0)
    np.testing.assert_array_equal(vectors("C", pos, config=exact)[0], [0.0, 1.0])


def test_compass_actions_and_random():
    pos = [(3.0, 3.0), (5.0, 5.0)]
    for code, expected in {
        "NE": (S2, S2),
        "NW": (-S2, S2),
        "SE": (S2, -S2),
        "SW": (-S2, -S2),
    }.items():
        assert np.array_equal(vectors(code, pos), [expected, expected])
    heads = [0.3, 4.0]
    np.testing.assert_allclose(
        vectors("R", pos, heads),
        [[math.cos(0.3), math.sin(0.3)], [math.cos(4.0), math.sin(4.0)]],
        rtol=0,
        atol=2e-16,
    )
    # one heading per agent per tick: a repeated `random` weighs twice
    np.testing.assert_array_equal(vectors("R R", pos, heads), 2 * vectors("R", pos, heads))


def test_random_unit_vectors_are_cos_and_sin_to_an_ulp():
    rng = np.random.default_rng(0)
    heads = np.concatenate([rng.uniform(0, 2 * math.pi, 5000), [0, math.pi / 2, math.pi]])
    pos = rng.uniform(0, 8, size=(len(heads), 2))
    v = vectors("R", pos, heads)
    np.testing.assert_allclose(v[:, 0], np.cos(heads), rtol=0, atol=2.3e-16)
    np.testing.assert_allclose(v[:, 1], np.sin(heads), rtol=0, atol=2.3e-16)
    # headings outside [0, 2 pi) are taken modulo 2 pi
    wrapped = vectors("R", pos[:50], heads[:50] + 2 * math.pi * rng.integers(-9, 9, 50) * 1e6)
    np.testing.assert_allclose(wrapped, v[:50], rtol=0, atol=1e-8)


def test_cancelling_pairs_sum_to_zero():
    pos = [(3.0, 3.0), (5.0, 4.0)]
    for tree in ("NE SW", "NW SE", "A D"):
        assert np.array_equal(vectors(tree, pos), np.zeros((2, 2)))


def test_leaf_order_does_not_change_the_sum_bit_for_bit():
    rng = np.random.default_rng(11)
    pos = rng.uniform(0.25, 7.75, size=(15, 2))
    heads = rng.uniform(0, 2 * math.pi, 15)
    base = vectors("A S C R NE NE", pos, heads)
    for perm in ("NE C R A NE S", "S NE A NE R C"):
        assert np.array_equal(vectors(perm, pos, heads), base)


def test_failing_leaf_stops_the_sequence():
    pos = np.array([(3.0, 3.0), (5.0, 4.0)])
    leaves = np.array([5, FAILING_LEAF, 8], dtype=np.int64)
    vec, ok = desired_vectors(leaves, pos, np.zeros(2), CFG)
    assert not ok.any()
    np.testing.assert_array_equal(vec, [[S2, S2], [S2, S2]])  # SW after the failure is skipped
    vec, ok = desired_vectors(np.array([FAILING_LEAF, 5]), pos, np.zeros(2), CFG)
    assert not ok.any() and np.array_equal(vec, np.zeros((2, 2)))
    vec, ok = desired_vectors(np.array([5, 8, -1, -1]), pos, np.zeros(2), CFG)
    assert ok.all() and np.array_equal(vec, np.zeros((2, 2)))  # padding ends the tree


# ----------------------------------------------------------------- python reference
def reference_action(action, pos, i, heading, config):
    """The action table of SPEC §1, written independently of the kernels."""
    p = pos[i]
    others = [j for j in range(len(pos)) if j != i]
    dist = {j: float(np.linalg.norm(pos[j] - p)) for j in others}
    seen = [j for j in others if dist[j] <= config.perception_range]

    def unit(v, eps=1e-12):
        n = float(np.linalg.norm(v))
        return np.zeros(2) if n < eps else v / n

    if action in (0, 1):
        v = unit(np.mean(pos[seen], axis=0) - p) if seen else np.zeros(2)
        return v if action == 0 else -v
    if action == 2:
        near = [j for j in others if 1e-12 <= dist[j] <= config.sensing_distance]
        return unit(sum((unit(p - pos[j]) for j in near), np.zeros(2)))
    if action == 3:
        if not seen:
            return np.zeros(2)
        j = min(seen, key=lambda k: (dist[k], k))
        return np.zeros(2) if dist[j] < 1e-12 else unit(pos[j] - p)
    if action == 4:
        return np.array([math.cos(heading), math.sin(heading)])
    sx, sy = {5: (1, 1), 6: (-1, 1), 7: (1, -1), 8: (-1, -1)}[action]
    return np.array([sx, sy]) / math.sqrt(2)


def reference_children(leaves, pos, i, heading, config):
    def child(leaf):
        if leaf == FAILING_LEAF:
            return lambda: (Status.FAILURE, np.zeros(2))
        return lambda: (Status.SUCCESS, reference_action(leaf, pos, i, heading, config))

    return [child(int(leaf)) for leaf in leaves if leaf >= 0]


@pytest.mark.parametrize("config", [CFG, SimConfig(perception_range=2.0)], ids=["inf", "2m"])
def test_desired_vectors_agree_with_tick_sequence(config):
    rng = np.random.default_rng(5)
    for trial in range(40):
        n = int(rng.integers(1, 12))
        # small arenas make close neighbours (sensing, perception) likely
        pos = rng.uniform(0.0, 3.0, size=(n, 2))
        if n > 2 and trial % 4 == 0:
            pos[1] = pos[0]  # a coincident pair
        heads = rng.uniform(0, 2 * math.pi, n)
        length = int(rng.integers(1, 7))
        leaves = rng.integers(0, FAILING_LEAF + 1, size=length)
        if trial % 3 == 0:
            leaves[rng.integers(0, length)] = FAILING_LEAF
        padded = np.concatenate([leaves, [-1, -1]]).astype(np.int64)
        got, ok = desired_vectors(padded, pos, heads, config)
        for i in range(n):
            status, expected = tick_sequence(reference_children(leaves, pos, i, heads[i], config))
            np.testing.assert_allclose(got[i], expected, rtol=0, atol=1e-12)
            assert ok[i] == (status is Status.SUCCESS)


def test_bad_shapes_raise_input_error():
    from swarmrules.errors import InputError

    pos = np.zeros((3, 2))
    with pytest.raises(InputError, match="positions"):
        desired_vectors(np.array([0]), np.zeros((3, 3)), np.zeros(3), CFG)
    with pytest.raises(InputError, match="headings_row"):
        desired_vectors(np.array([0]), pos, np.zeros(4), CFG)
    with pytest.raises(InputError, match="leaves"):
        desired_vectors(np.array([[0]]), pos, np.zeros(3), CFG)
    with pytest.raises(InputError, match="leaf codes"):
        desired_vectors(np.array([12]), pos, np.zeros(3), CFG)
    with pytest.raises(InputError, match="leaves"):
        desired_vectors(np.array([0.5]), pos, np.zeros(3), CFG)
