"""The batched simulator: motion, walls, hard discs, determinism, validation."""

import math

import numpy as np
import pytest

from swarmrules.config import SimConfig
from swarmrules.errors import InputError
from swarmrules.simulation import (
    draw_headings,
    random_initial_positions,
    simulate,
    simulate_trees,
)
from swarmrules.simulation.kernels import max_overlap
from swarmrules.trees import FAILING_LEAF, Tree, encode_batch, parse_tree, random_trees

CFG = SimConfig()
R = CFG.radius
W, H = CFG.arena


def run(tree, initial, config=CFG, seed=0):
    """Trajectory (T + 1, N, 2) of one tree given as text or a Tree."""
    tree = parse_tree(tree) if isinstance(tree, str) else tree
    return simulate_trees([tree], [np.asarray(initial, dtype=float)], [seed], config)[0]


def worst_overlap(traj, radius=R):
    return max(max_overlap(np.ascontiguousarray(frame), radius) for frame in traj)


def start(n=20, seed=0, config=CFG):
    return random_initial_positions(seed, n, config)


def test_shapes_and_frame_zero():
    init = start()
    traj = run("A NE R", init)
    assert traj.shape == (CFG.ticks + 1, 20, 2) and traj.dtype == np.float64
    assert np.array_equal(traj[0], init)
    assert not np.array_equal(traj[1], init)


def test_a_free_agent_moves_speed_times_tick_per_tick():
    config = SimConfig(speed=0.5, tick=0.5, ticks=4)
    traj = run("NE", [(2.0, 2.0)], config)
    step = 0.5 * 0.5 / math.sqrt(2)
    expected = 2.0 + step * np.arange(5)[:, None] * np.ones(2)
    np.testing.assert_allclose(traj[:, 0], expected, rtol=0, atol=1e-14)


def test_an_agent_driven_north_east_ends_in_the_corner():
    traj = run("NE", [(1.0, 2.0)], SimConfig(ticks=12))
    assert np.array_equal(traj[-1, 0], [W - R, H - R])
    # it slides along the east wall once it reaches it
    assert np.all(np.diff(traj[:, 0, 1]) >= 0)


def test_agents_stay_inside_the_walls():
    for tree in ("SW", "NW R", "D D", "SE S"):
        traj = run(tree, start(30))
        assert traj.min() >= R and traj[..., 0].max() <= W - R and traj[..., 1].max() <= H - R


def test_single_agent_aggregating_or_clustering_stays_still():
    for tree in ("A", "C", "A A D", "S"):
        traj = run(tree, [(3.0, 5.0)])
        assert np.array_equal(traj, np.broadcast_to([3.0, 5.0], traj.shape))


def test_zero_speed_and_cancelling_trees_stay_still():
    init = start()
    for tree, config in (("A NE R", SimConfig(speed=0.0)), ("NE SW", CFG), ("NW SE A D", CFG)):
        traj = run(tree, init, config)
        assert np.array_equal(traj, np.broadcast_to(init, traj.shape))


def test_failing_leaf_moves_like_the_leaves_before_it():
    init = start()
    failing = Tree((5, FAILING_LEAF, 8))
    assert np.array_equal(run(failing, init), run("NE", init))
    assert not np.array_equal(run("NE SW", init), run("NE", init))
    assert np.array_equal(run(Tree((FAILING_LEAF, 0)), init), np.broadcast_to(init, (101, 20, 2)))


def test_leaf_order_does_not_change_the_trajectory():
    init = start()
    base = run("A R NE S", init, seed=4)
    for perm in ("NE S A R", "R S NE A"):
        assert np.array_equal(run(perm, init, seed=4), base)


def test_two_agents_head_on_stop_touching():
    traj = run("C", [(3.0, 4.0), (4.2, 4.0)], SimConfig(ticks=3))
    # each heads for the other: the first to move stops at contact, the other cannot move
    gap = np.linalg.norm(traj[:, 0] - traj[:, 1], axis=1)
    assert gap[0] == pytest.approx(1.2)
    np.testing.assert_allclose(gap[1:], 2 * R, atol=1e-9)


def test_no_overlap_in_a_dense_aggregate():
    traj = run("A", start(20))
    assert worst_overlap(traj) <= 0.05
    # the aggregate is compact: every agent ends within 1.5 m of the centroid
    assert np.linalg.norm(traj[-1] - traj[-1].mean(axis=0), axis=1).max() < 1.5


@pytest.mark.parametrize("tree", ["A", "NE", "C C", "A NE R", "S NE", "D", "NW R R"])
def test_no_overlap_with_sixty_agents(tree):
    traj = run(tree, start(60), SimConfig(agents=60, ticks=40))
    assert worst_overlap(traj) <= 0.05


def test_no_overlap_for_random_trees():
    rng = np.random.default_rng(8)
    trees = random_trees(rng, 40, 3, cancelling_rule=False)
    init = np.stack([start(20, seed=k) for k in range(40)])
    traj = simulate_trees(trees, init, list(range(40)), CFG)
    assert max(worst_overlap(t) for t in traj) <= 1e-9


def test_overlapping_start_is_repaired_by_relaxation():
    init = start(20)
    init[1] = init[0] + [0.1, 0.0]  # 0.4 m overlap
    init[2] = init[3]  # coincident
    traj = run("R", init)
    assert max_overlap(np.ascontiguousarray(traj[0]), R) > 0.3
    assert worst_overlap(traj[1:]) < CFG.overlap_tolerance


def test_a_start_outside_the_walls_is_brought_inside():
    init = start(10)
    init[0] = (-1.0, 4.0)
    init[1] = (4.0, 9.5)
    traj = run("R S", init)
    assert np.array_equal(traj[0], init)
    inner = traj[1:]
    assert inner.min() >= R and inner[..., 0].max() <= W - R and inner[..., 1].max() <= H - R
    assert worst_overlap(traj[1:]) < CFG.overlap_tolerance


def test_same_seed_same_trajectory_and_seeds_matter():
    init = start()
    a = run("A R S", init, seed=3)
    assert np.array_equal(a, run("A R S", init, seed=3))
    assert not np.array_equal(a, run("A R S", init, seed=4))


def test_batch_equals_loop_of_single_runs():
    rng = np.random.default_rng(2)
    trees = random_trees(rng, 12, 3, cancelling_rule=False) + [Tree((5, FAILING_LEAF))]
    leaves = encode_batch(trees)
    init = np.stack([start(15, seed=k) for k in range(len(trees))])
    heads = np.stack([draw_headings(k, CFG.ticks, 15) for k in range(len(trees))])
    batch = simulate(leaves, init, heads, CFG)
    for b in range(len(trees)):
        single = simulate(leaves[b : b + 1], init[b : b + 1], heads[b : b + 1], CFG)[0]
        assert np.array_equal(batch[b], single)
    # ragged trees: a 1-leaf tree padded to 3 columns moves as when encoded alone
    one = simulate(encode_batch([Tree((0,))]), init[:1], heads[:1], CFG)
    padded = simulate(np.array([[0, -1, -1]]), init[:1], heads[:1], CFG)
    assert np.array_equal(one, padded)


def test_simulate_trees_draws_headings_from_each_seed():
    init = start(10)
    tree = parse_tree("R")
    heads = draw_headings(7, CFG.ticks, 10)
    direct = simulate(encode_batch([tree]), init[None], heads[None], CFG)
    assert np.array_equal(simulate_trees([tree], [init], [7], CFG), direct)
    # trees may be given as leaf tuples too
    assert np.array_equal(simulate_trees([(4,)], [init], [7], CFG), direct)


def test_ticks_come_from_the_headings():
    out = simulate(np.array([[5]]), start(5)[None], np.zeros((1, 7, 5)), CFG)
    assert out.shape == (1, 8, 5, 2)
    assert simulate(
        np.zeros((0, 3), dtype=np.int64), np.zeros((0, 5, 2)), np.zeros((0, 7, 5)), CFG
    ).shape == (0, 8, 5, 2)


def test_bad_shapes_raise_input_error():
    leaves = np.array([[0, 5]])
    init = start(5)[None]
    heads = np.zeros((1, 10, 5))
    cases = [
        (np.array([0, 5]), init, heads, "leaves"),
        (np.array([[0.5]]), init, heads, "leaves"),
        (np.array([[0, 11]]), init, heads, "leaf codes"),
        (leaves, start(5), heads, "initial"),
        (leaves, np.zeros((2, 5, 2)), heads, "initial"),
        (leaves, np.zeros((1, 5, 3)), heads, "initial"),
        (leaves, init, np.zeros((1, 10, 4)), "headings"),
        (leaves, init, np.zeros((2, 10, 5)), "headings"),
        (leaves, init, np.zeros((10, 5)), "headings"),
        (leaves, np.full((1, 5, 2), np.nan), heads, "finite"),
    ]
    for lv, ini, hd, word in cases:
        with pytest.raises(InputError, match=word):
            simulate(lv, ini, hd, CFG)
    with pytest.raises(InputError, match="one tree"):
        simulate_trees([parse_tree("A")], [start(5), start(5)], [0, 1], CFG)
    with pytest.raises(InputError, match="share one shape"):
        simulate_trees([parse_tree("A")] * 2, [start(5), start(6)], [0, 1], CFG)
