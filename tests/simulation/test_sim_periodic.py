"""Periodic boundary: wrapping, minimum-image neighbours and hard discs on a torus."""

import math

import numpy as np
import pytest

from swarmrules.config import SimConfig
from swarmrules.errors import InputError
from swarmrules.simulation import desired_vectors, random_initial_positions, simulate
from swarmrules.simulation.kernels import max_overlap
from swarmrules.trees import encode_batch, parse_tree

TORUS = SimConfig(boundary="periodic", arena=(8.0, 8.0))


def _run(tree, initial, config, ticks=10, seed=0):
    heads = np.random.default_rng(seed).random((1, ticks, len(initial))) * 2 * math.pi
    return simulate(encode_batch([parse_tree(tree)]), np.asarray(initial)[None], heads, config)[0]


def test_a_lone_agent_drifts_across_the_seam_and_wraps():
    out = _run("NE", [[7.5, 7.9]], TORUS, ticks=3)
    step = 1 / math.sqrt(2)
    expect = np.mod(np.array([7.5, 7.9]) + np.arange(4)[:, None] * step, 8.0)
    assert np.allclose(out[:, 0], expect, atol=1e-12)
    assert out.min() >= 0.0 and out.max() < 8.0


def test_neighbours_across_the_seam_are_seen_by_their_minimum_image():
    # two agents 0.6 m apart across x = 0: separation pushes them apart across the seam
    pos = np.array([[0.2, 4.0], [7.6, 4.0]])
    vec, _ = desired_vectors(np.array([2]), pos, np.zeros(2), TORUS)
    assert np.allclose(vec, [[1.0, 0.0], [-1.0, 0.0]])
    walls, _ = desired_vectors(np.array([2]), pos, np.zeros(2), SimConfig())
    assert np.allclose(walls, 0.0)  # 7.4 m apart between walls: not within sensing
    # clustering and aggregation point the short way round
    for code in (3, 0):
        vec, _ = desired_vectors(np.array([code]), pos, np.zeros(2), TORUS)
        assert np.allclose(vec, [[-1.0, 0.0], [1.0, 0.0]])


def test_aggregation_is_towards_the_mean_minimum_image_offset():
    pos = np.array([[0.5, 0.5], [7.5, 0.5], [0.5, 7.5]])
    vec, _ = desired_vectors(np.array([0]), pos, np.zeros(3), TORUS)
    # agent 0 sees offsets (-1, 0) and (0, -1): the mean points south-west
    assert np.allclose(vec[0], [-math.sqrt(0.5), -math.sqrt(0.5)])


def test_discs_meet_across_the_seam_without_overlap():
    # two agents 1 m apart across x = 0 cluster towards each other and stop touching, as
    # between walls: the first to move goes 0.5 m, the other is stuck against it
    out = _run("C", [[0.4, 4.0], [7.4, 4.0]], TORUS, ticks=1)
    gap = (out[1, 0, 0] - out[1, 1, 0]) % 8.0
    assert gap == pytest.approx(0.5, abs=1e-9)  # touching: 2 r
    assert np.allclose(out[1, :, 1], 4.0)


@pytest.mark.parametrize("tree", ["A A A", "C R S", "NE NE D", "R R R", "S C NW"])
def test_no_overlap_and_positions_stay_on_the_torus(tree):
    cfg = SimConfig(boundary="periodic", agents=40)
    initial = random_initial_positions(4, 40, cfg)
    out = _run(tree, initial, cfg, ticks=60, seed=2)
    assert out.min() >= 0.0 and out.max() < 8.0
    worst = max(max_overlap(f, cfg.radius, cfg.period) for f in out)
    assert worst < 1e-9


@pytest.mark.parametrize("tree", ["A", "C", "S", "NE", "S NE"])
def test_a_translated_swarm_moves_the_same(tree):
    # a translation changes the rounding; collisions amplify it (between walls too), so
    # trees whose swarms keep colliding for long diverge after a few ticks
    cfg = SimConfig(boundary="periodic", agents=15)
    initial = random_initial_positions(7, 15, cfg)
    a = _run(tree, initial, cfg, ticks=30)
    shift = np.array([3.25, 5.5])
    b = _run(tree, np.mod(initial + shift, 8.0), cfg, ticks=30)
    diff = (b - a - shift + 4.0) % 8.0 - 4.0
    assert np.abs(diff).max() < 1e-9


def test_random_starts_use_the_whole_torus_without_overlap():
    pos = random_initial_positions(0, 60, TORUS)
    assert pos.min() >= 0.0 and pos.max() < 8.0
    assert max_overlap(pos, 0.25, TORUS.period) <= 0.0


def test_a_torus_too_small_for_the_sensing_range_is_refused():
    with pytest.raises(InputError, match="periodic arena needs"):
        SimConfig(boundary="periodic", arena=(1.8, 8.0), agents=2)
