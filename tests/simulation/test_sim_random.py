"""Random draws of the simulator: initial positions and headings of `random`."""

import math

import numpy as np
import pytest

from swarmrules.config import SimConfig
from swarmrules.errors import InputError
from swarmrules.simulation import draw_headings, random_initial_positions

CFG = SimConfig()


def test_initial_positions_are_inside_and_apart():
    for seed in range(5):
        pos = random_initial_positions(seed, 60, CFG)
        assert pos.shape == (60, 2) and pos.dtype == np.float64
        assert pos.min() >= CFG.radius and pos.max() <= CFG.arena[0] - CFG.radius
        d = np.linalg.norm(pos[:, None] - pos[None], axis=-1) + np.eye(60) * 99
        assert d.min() >= 2 * CFG.radius


def test_initial_positions_fill_the_arena_uniformly():
    pos = np.concatenate([random_initial_positions(s, 20, CFG) for s in range(50)])
    # quadrant counts of 1000 points: each near 250
    counts = np.histogram2d(pos[:, 0], pos[:, 1], bins=2, range=[[0, 8], [0, 8]])[0]
    assert counts.min() > 200 and counts.max() < 300


def test_initial_positions_are_reproducible():
    a = random_initial_positions(42, 20, CFG)
    assert np.array_equal(a, random_initial_positions(42, 20, CFG))
    assert not np.array_equal(a, random_initial_positions(43, 20, CFG))
    rng = np.random.default_rng(1)
    b = random_initial_positions(rng, 20, CFG)
    assert not np.array_equal(b, random_initial_positions(rng, 20, CFG))  # the stream advances


def test_initial_positions_rectangular_arena():
    config = SimConfig(arena=(12.0, 3.0), agents=10)
    pos = random_initial_positions(0, 10, config)
    assert pos[:, 0].max() <= 11.75 and pos[:, 1].max() <= 2.75 and pos.min() >= 0.25


def test_impossible_placement_raises_input_error():
    with pytest.raises(InputError, match="could not place"):
        random_initial_positions(0, 400, CFG)  # 400 discs of 0.5 m do not fit in 8 x 8


def test_headings_shape_range_and_reproducibility():
    h = draw_headings(3, 100, 20)
    assert h.shape == (100, 20) and h.dtype == np.float64
    assert h.min() >= 0.0 and h.max() < 2 * math.pi
    assert np.array_equal(h, draw_headings(3, 100, 20))
    assert not np.array_equal(h, draw_headings(4, 100, 20))
    # uniform on the circle: the mean unit vector is near zero
    many = draw_headings(0, 1000, 20)
    assert abs(np.cos(many).mean()) < 0.02 and abs(np.sin(many).mean()) < 0.02
