"""Metrics on a torus: minimum-image distances, a circular centre of mass."""

import numpy as np
import pytest

from swarmrules.config import SimConfig
from swarmrules.errors import InputError
from swarmrules.metrics import CHANNELS, compute_metrics
from swarmrules.synthetic import observe
from swarmrules.trees import parse_tree

P = (8.0, 8.0)


def _channel(m, name):
    return m[..., CHANNELS.index(name)]


def test_two_agents_either_side_of_the_seam_are_close():
    pos = np.array([[[0.1, 4.0], [7.9, 4.0]], [[0.2, 4.0], [7.8, 4.0]]])
    m = compute_metrics(pos, sensing_distance=1.0, period=P)
    assert np.allclose(_channel(m, "nn_distance"), [0.2, 0.4])
    assert np.allclose(_channel(m, "local_density"), [1.0, 1.0])
    assert np.allclose(_channel(m, "max_radius"), [0.1, 0.2])
    # the centre of mass is on the seam (x = 0 or 8, the same point), y = 4
    assert np.allclose(np.minimum(_channel(m, "com_x"), 8 - _channel(m, "com_x")), 0, atol=1e-12)
    assert np.allclose(_channel(m, "com_y"), 4.0)
    walls = compute_metrics(pos, sensing_distance=1.0)
    assert np.allclose(_channel(walls, "nn_distance"), [7.8, 7.6])


def test_a_step_across_the_seam_is_short():
    pos = np.array([[[7.9, 1.0]], [[0.3, 1.0]], [[0.7, 1.0]]])
    m = compute_metrics(pos, period=P)
    assert np.allclose(_channel(m, "max_shift"), [0.0, 0.4, 0.4])
    assert np.allclose(_channel(m, "longest_path"), [0.0, 0.4, 0.8])
    # the centre of mass moves on continuously: 7.9, 8.3, 8.7 (not back to 0.3)
    assert np.allclose(_channel(m, "com_x"), [7.9, 8.3, 8.7])


def test_a_translated_periodic_swarm_gives_the_same_values():
    obs = observe(parse_tree("A C R"), SimConfig(boundary="periodic", ticks=40), seed=3)
    shift = np.array([3.3, 5.1])
    a = compute_metrics(obs.positions, period=P)
    b = compute_metrics(np.mod(obs.positions + shift, 8.0), period=P)
    for name in CHANNELS:
        if name in ("com_x", "com_y"):  # the centre moves with the swarm
            axis = CHANNELS.index(name) - CHANNELS.index("com_x")
            d = (_channel(b, name) - _channel(a, name) - shift[axis] + 4.0) % 8.0 - 4.0
            assert np.abs(d).max() < 1e-9, name
        else:
            assert np.abs(_channel(b, name) - _channel(a, name)).max() < 1e-9, name


def test_periodic_metrics_of_a_swarm_far_from_the_seam_are_the_walls_ones():
    rng = np.random.default_rng(0)
    pos = 3.0 + rng.random((5, 6, 2))  # within [3, 4]: no image is nearer than itself
    a = compute_metrics(pos, period=P)
    b = compute_metrics(pos)
    distances = [CHANNELS.index(c) for c in ("max_shift", "longest_path", "nn_distance")]
    counts = [CHANNELS.index(c) for c in ("local_density", "beta_index")]
    assert np.allclose(a[:, distances], b[:, distances], atol=1e-12)
    assert np.array_equal(a[:, counts], b[:, counts])
    # the circular mean of a tight swarm is close to (not equal to) the arithmetic mean
    assert np.abs(a[:, :2] - b[:, :2]).max() < 0.01


@pytest.mark.parametrize("bad", [(0.0, 8.0), (8.0,), "8x8", (8.0, float("inf"))])
def test_bad_period_is_an_input_error(bad):
    with pytest.raises(InputError):
        compute_metrics(np.zeros((2, 2, 2)), period=bad)
