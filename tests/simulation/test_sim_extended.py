"""The extended grammar's simulator: the paper's trees move bit for bit as in the paper
kernel; the new leaves on hand-made scenes."""

import math

import numpy as np
import pytest

from swarmrules.config import SimConfig
from swarmrules.simulation import draw_headings, random_initial_positions, simulate
from swarmrules.simulation.extended import (
    reflecting_box,
    simulate_nodes,
    step_headings,
    unit_headings,
)
from swarmrules.trees import encode_batch, random_trees
from swarmrules.trees.extended import from_paper, parse_node

CFG = SimConfig()


def run(trees, initial, heading0, ticks=1, config=CFG, seed=0):
    initial = np.asarray(initial, float)
    heads = draw_headings(seed, ticks, len(initial))
    return simulate_nodes(
        [parse_node(t) for t in trees],
        np.repeat(initial[None], len(trees), 0),
        np.repeat(unit_headings(heading0)[None], len(trees), 0),
        np.repeat(heads[None], len(trees), 0),
        config,
    )


@pytest.mark.parametrize(
    "config",
    [
        SimConfig(),
        SimConfig(perception_range=2.0, sensing=0.8),
        SimConfig(boundary="periodic", arena=(10.0, 10.0)),
    ],
    ids=["walls", "perception", "periodic"],
)
def test_paper_trees_move_bit_for_bit_as_in_the_paper_kernel(config):
    count = 24
    trees = random_trees(7, count, 1, cancelling_rule=False)
    trees += random_trees(8, count, 3, cancelling_rule=False)
    trees += random_trees(9, count, 6, cancelling_rule=False)
    agents = [1, 2, 5, 20]
    for size in agents:
        init = np.stack([random_initial_positions(i, size, config) for i in range(len(trees))])
        heads = np.stack([draw_headings(50 + i, 40, size) for i in range(len(trees))])
        paper = simulate(encode_batch(trees), init, heads, config)
        ours = simulate_nodes(
            [from_paper(t) for t in trees], init, np.zeros((len(trees), size, 2)), heads, config
        )
        assert np.array_equal(paper, ours)


def test_batch_equals_loop_and_runs_are_deterministic():
    texts = [
        "fallback(sequence(near_wall[1], avoid_walls[1]), sequence(alignment[2], random))",
        "sequence(misaligned[45,2], alignment[4], keep_heading, limit_turn[45])",
        "fallback(neighbours_at_least[3,2], cohesion[4]), separation_within[1], random",
    ]
    init = random_initial_positions(1, 15, CFG)
    h0 = np.random.default_rng(2).random(15) * 2 * np.pi
    batch = run(texts, init, h0, ticks=30)
    again = run(texts, init, h0, ticks=30)
    assert np.array_equal(batch, again)
    for k, text in enumerate(texts):
        assert np.array_equal(batch[k], run([text], init, h0, ticks=30)[0])


def test_keep_heading_stop_and_a_bounded_turn():
    init = [[2.0, 2.0]]
    out = run(["keep_heading", "stop", "sequence(north_east, limit_turn[45])"], init, [0.0], 2)
    assert out[0, 1, 0] == pytest.approx([3.0, 2.0]) and out[0, 2, 0] == pytest.approx([4.0, 2.0])
    assert np.array_equal(out[1, 2, 0], [2.0, 2.0])
    # north-east from a heading of 0 is 45 degrees away: allowed at once
    assert out[2, 1, 0] == pytest.approx([2 + math.sqrt(0.5), 2 + math.sqrt(0.5)])
    turned = run(["sequence(north_west, limit_turn[45])"], init, [0.0], 2)
    # north-west is 135 degrees away: the first tick turns 45 degrees, the second 90 in all
    assert turned[0, 1, 0] == pytest.approx([2 + math.sqrt(0.5), 2 + math.sqrt(0.5)])
    assert turned[0, 2, 0] == pytest.approx([2 + math.sqrt(0.5), 3 + math.sqrt(0.5)])


def test_alignment_takes_the_mean_heading_of_the_agents_within_range():
    init = [[2.0, 2.0], [3.0, 2.0], [7.0, 7.0]]
    # agent 0 heads north, agent 1 east, agent 2 (far) west
    out = run(["alignment[2]"], init, [math.pi / 2, 0.0, math.pi], 1)
    s = math.sqrt(0.5)
    assert out[0, 1, 0] == pytest.approx([2 + s, 2 + s])
    assert out[0, 1, 1] == pytest.approx([3 + s, 2 + s])
    assert out[0, 1, 2] == pytest.approx([6.0, 7.0])  # alone: its own heading


def test_conditions_choose_the_branch_per_agent():
    # agent 0 near the west wall, agent 1 in the middle and alone
    init = [[0.5, 4.0], [4.0, 4.0]]
    tree = "fallback(sequence(near_wall[1], avoid_walls[1]), sequence(alone[2], north_east))"
    out = run([tree], init, [0.0, 0.0], 1)
    assert out[0, 1, 0] == pytest.approx([1.5, 4.0])
    s = math.sqrt(0.5)
    assert out[0, 1, 1] == pytest.approx([4 + s, 4 + s])
    # at least two neighbours within 2: only the middle agent of three in a row
    init3 = [[2.0, 4.0], [3.0, 4.0], [4.5, 4.0]]
    out3 = run(["sequence(neighbours_at_least[2,2], south_east)"], init3, [0, 0, 0], 1)
    assert np.array_equal(out3[0, 1, 0], init3[0]) and np.array_equal(out3[0, 1, 2], init3[2])
    assert out3[0, 1, 1] == pytest.approx([3 + s, 4 - s])


def test_misaligned_and_cohesion():
    init = [[2.0, 2.0], [3.0, 2.0]]
    # headings 90 degrees apart: misaligned[45] holds, misaligned[90] does not
    trees = [f"fallback(sequence(misaligned[{a},2], stop), keep_heading)" for a in (45, 90)]
    out = run(trees, init, [0.0, math.pi / 2], 1)
    assert np.array_equal(out[0, 1], init)
    assert not np.array_equal(out[1, 1], init)
    coh = run(["cohesion[2]"], [[2.0, 2.0], [4.0, 2.0], [7.0, 7.0]], [0, 0, 0], 1)
    # both move towards each other along x; agent 1 moves first (front first), so agent 0
    # stops on touching it: 1 m apart - 2 x 1 m of travel leaves it at contact, 0.5 m
    assert coh[0, 1, 1] == pytest.approx([3.0, 2.0])
    assert coh[0, 1, 0] == pytest.approx([2.5, 2.0])
    assert np.array_equal(coh[0, 1, 2], [7.0, 7.0])  # nobody within 2: stays


def test_noise_turns_the_direction_by_its_share_of_the_width():
    # keep_heading east, noise[60]: the random stream's h in [0, 2 pi) turns the motion by
    # (h / 2 pi - 1/2) x 60 degrees, i.e. uniformly within [-30, 30) degrees
    tree = [parse_node("sequence(keep_heading, noise[60])")]
    init = np.array([[[2.0, 2.0], [5.0, 5.0], [2.0, 6.0]]])
    heads = np.array([[[0.0, math.pi, 1.5 * math.pi]]])
    out = simulate_nodes(tree, init, unit_headings(np.zeros((1, 3))), heads, CFG)
    for agent, turn in enumerate((-30.0, 0.0, 15.0)):
        a = math.radians(turn)
        expected = init[0, agent] + [math.cos(a), math.sin(a)]
        assert out[0, 1, agent] == pytest.approx(expected, abs=1e-12)
    # the widest noise executed wins; a second copy changes nothing
    twice = parse_node("sequence(keep_heading, noise[15], noise[60], noise[60])")
    again = simulate_nodes([twice], init, unit_headings(np.zeros((1, 3))), heads, CFG)
    assert np.array_equal(again, out)
    assert parse_node("sequence(north_east, noise[15])").stochastic


def test_distances_count_steps_of_speed_times_tick():
    # the neighbour 1.5 m away is within alignment[2] at 1 m per tick (2 m) but not at
    # 0.5 m per tick (1 m): then agent 0 keeps its own heading
    init = [[2.0, 2.0], [3.5, 2.0]]
    fast = run(["alignment[2]"], init, [math.pi / 2, 0.0], 1)
    slow = run(["alignment[2]"], init, [math.pi / 2, 0.0], 1, config=SimConfig(speed=0.5))
    s = math.sqrt(0.5)
    assert fast[0, 1, 0] == pytest.approx([2 + s, 2 + s])
    assert slow[0, 1, 0] == pytest.approx([2.0, 2.5])


def test_inertia_keeps_a_share_of_the_last_step():
    # heading east at 1 m per tick; north-east with inertia[0.5]: half the last step plus
    # half a full step north-east; alone, inertia coasts, and stop stops it
    s = math.sqrt(0.5)
    init = [[2.0, 2.0]]
    trees = ["sequence(north_east, inertia[0.5])", "inertia[0.5]", "sequence(stop, inertia[0.9])"]
    out = run(trees, init, [0.0], 2)
    first = np.array([0.5 + 0.5 * s, 0.5 * s])
    assert out[0, 1, 0] == pytest.approx(init[0] + first)
    assert out[0, 2, 0] == pytest.approx(init[0] + first + 0.5 * first + [0.5 * s, 0.5 * s])
    assert out[1, 1, 0] == pytest.approx([2.5, 2.0]) and out[1, 2, 0] == pytest.approx([2.75, 2.0])
    assert np.array_equal(out[2, 2, 0], init[0])


REFLECT = SimConfig(walls="reflect")


def test_a_reflecting_wall_folds_the_step_and_flips_the_normal_heading():
    # heading (0.8, 0.6) at 1 m per tick from x = 7, 0.75 from the centres' line x = 7.75:
    # the step to 7.8 folds back to 7.7 (length kept), the heading becomes (-0.8, 0.6),
    # and keep_heading carries it on; with sliding walls it stops at 7.75 and slides
    init = [[7.0, 4.0]]
    h0 = [math.atan2(0.6, 0.8)]
    out = run(["keep_heading"], init, h0, 3, config=REFLECT)[0, :, 0]
    assert out[1] == pytest.approx([7.7, 4.6])
    assert out[2] == pytest.approx([6.9, 5.2]) and out[3] == pytest.approx([6.1, 5.8])
    slid = run(["keep_heading"], init, h0, 2)[0, :, 0]
    assert slid[1] == pytest.approx([7.75, 4.6]) and slid[2, 0] == 7.75
    # into a corner: both components flip, the agent leaves the way it came
    corner = run(["keep_heading"], [[7.5, 7.5]], [math.pi / 4], 2, config=REFLECT)[0, :, 0]
    s = math.sqrt(0.5)
    assert corner[1] == pytest.approx([8.0 - s, 8.0 - s])  # 2 x 7.75 - (7.5 + s)
    assert corner[2] == pytest.approx([8.0 - 2 * s, 8.0 - 2 * s])


def test_reflecting_walls_change_nothing_away_from_the_walls_and_inertia_keeps_the_bounce():
    texts = [
        "sequence(alignment[4], noise[60])",
        "fallback(neighbour_within[2], separation_within[2])",
    ]
    init = [[3.0, 3.0], [4.0, 4.2], [5.0, 3.5]]
    h0 = [0.3, 1.0, 2.0]
    assert np.array_equal(run(texts, init, h0, 2), run(texts, init, h0, 2, config=REFLECT))
    # inertia's last step is the folded step's flipped one: it coasts away from the wall
    out = run(["inertia[0.5]"], [[7.4, 4.0]], [0.0], 2, config=REFLECT)[0, :, 0]
    assert out[1] == pytest.approx([7.6, 4.0])  # half a step to 7.9, folded back at 7.75
    assert out[2] == pytest.approx([7.35, 4.0])  # half of the last step, -0.5


def test_step_headings_unfold_a_bounce_as_the_simulator_sets_it():
    box = reflecting_box(REFLECT)
    assert box == (0.25, 7.75, 7.75) and reflecting_box(CFG) is None
    prev, cur = np.array([[7.0, 4.0]]), np.array([[7.7, 4.6]])
    chord, _ = step_headings(prev, cur, 1.0)
    assert chord[0] == pytest.approx(np.array([0.7, 0.6]) / math.hypot(0.7, 0.6))
    assert step_headings(prev, cur, 1.0, None, box)[0][0] == pytest.approx([-0.8, 0.6])
    # one agent bouncing about for 40 ticks: each frame's heading, unfolded when it
    # bounced, is the direction of the next step wherever that step is not folded
    out = run(["keep_heading"], [[4.0, 3.0]], [0.7], 40, config=REFLECT)[0, :, 0]
    steps = np.diff(out, axis=0)
    for t in range(1, 40):
        heading, _ = step_headings(out[t - 1 : t], out[t : t + 1], 1.0, None, box)
        if np.hypot(*steps[t]) > 1 - 1e-9:
            assert heading[0] == pytest.approx(steps[t], abs=1e-9)
