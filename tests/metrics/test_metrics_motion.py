"""Motion channels on hand-made trajectories."""

import math

import numpy as np
import pytest

from swarmrules.errors import InputError
from swarmrules.metrics import compute_metrics
from swarmrules.metrics.motion import ALL_CHANNELS, check_channels, measure, motion_metrics


def test_a_flock_moving_as_one_is_polarised_and_persistent():
    start = np.array([[1.0, 1.0], [2.0, 1.0], [1.0, 3.0]])
    pos = np.stack([start + [0.5 * t, 0.0] for t in range(4)])
    m = motion_metrics(pos)
    assert m.shape == (4, 4)
    assert np.array_equal(m[0], [0, 0, 0, 0])
    assert m[1:, 0] == pytest.approx([1, 1, 1])  # polarisation
    assert m[1:, 2] == pytest.approx([0.5, 0.5, 0.5])  # mean speed
    assert m[1, 3] == 0 and m[2:, 3] == pytest.approx([1, 1])  # persistence


def test_a_mill_has_milling_one_and_polarisation_zero():
    angles = np.arange(4) * math.pi / 2
    frames = []
    for t in range(3):
        a = angles + t * 0.1
        frames.append(np.stack([4 + np.cos(a), 4 + np.sin(a)], axis=1))
    m = motion_metrics(np.stack(frames))
    assert m[1:, 0] == pytest.approx([0, 0], abs=1e-12)
    # a chord of 0.1 rad is 0.05 rad off the tangent: milling cos(0.05)
    assert m[1:, 1] == pytest.approx([math.cos(0.05)] * 2)


def test_still_agents_and_the_torus():
    pos = np.zeros((3, 2, 2)) + [[1.0, 1.0], [3.0, 3.0]]
    assert np.array_equal(motion_metrics(pos), np.zeros((3, 4)))
    wrap = np.array([[[9.8, 5.0]], [[0.2, 5.0]]])  # one step of 0.4 east across the seam
    m = motion_metrics(wrap, period=(10.0, 10.0))
    assert m[1, 2] == pytest.approx(0.4) and m[1, 0] == pytest.approx(1.0)


def test_measure_keeps_the_paper_channels_unchanged_and_selects():
    rng = np.random.default_rng(0)
    pos = rng.random((2, 6, 5, 2)) * 8
    both = measure(pos, ALL_CHANNELS)
    assert np.array_equal(both[..., :9], compute_metrics(pos))
    assert np.array_equal(measure(pos, ["milling", "com_x"]), both[..., [10, 0]])
    assert check_channels("paper") == ALL_CHANNELS[:9]
    with pytest.raises(InputError, match="unknown: wobble"):
        check_channels("com_x, wobble")


def _numpy_motion(pos, period=None):
    """The numpy expressions the kernel replaced (before 2026-12-17), kept as its
    reference: the kernel must give them bit for bit."""

    def image(d):
        if period is None:
            return d
        size = np.asarray(period, dtype=float)
        return d - size * np.round(d / size)

    from swarmrules.metrics.motion import STILL, _centre

    batch, frames = pos.shape[:2]
    out = np.zeros((batch, frames, 4))
    step = image(pos[:, 1:] - pos[:, :-1])
    length = np.sqrt((step**2).sum(-1))
    moving = length > STILL
    u = np.where(moving[..., None], step / np.where(moving, length, 1.0)[..., None], 0.0)
    out[:, 1:, 0] = np.sqrt((u.mean(axis=2) ** 2).sum(-1))
    offset = image(pos[:, 1:] - _centre(pos[:, 1:], period)[:, :, None])
    radius = np.sqrt((offset**2).sum(-1))
    away = radius > STILL
    r = np.where(away[..., None], offset / np.where(away, radius, 1.0)[..., None], 0.0)
    out[:, 1:, 1] = np.abs((r[..., 0] * u[..., 1] - r[..., 1] * u[..., 0]).mean(axis=2))
    out[:, 1:, 2] = length.mean(axis=2)
    out[:, 2:, 3] = (u[:, 1:] * u[:, :-1]).sum(-1).mean(axis=2)
    return out


@pytest.mark.parametrize("period", [None, (8.0, 6.0)])
def test_the_kernel_gives_the_numpy_expressions_bit_for_bit(period):
    rng = np.random.default_rng(12)
    for agents in (1, 2, 7, 8, 9, 20, 129, 300, 1100):  # pairwise sums: 8, 128, halves
        pos = rng.random((3, 5, agents, 2)) * [8.0, 6.0]
        pos[:, 1:] = pos[:, :1] + np.cumsum(rng.normal(0, 0.3, (3, 4, agents, 2)), axis=1)
        pos[1, 2:4, : agents // 2] = pos[1, 1, : agents // 2]  # agents standing still
        pos[2, :, 0] = pos[2, 0, 0]  # one that never moves
        if period is not None:
            pos = np.mod(pos, period)
        got = motion_metrics(pos, period)
        assert np.array_equal(got.view(np.int64), _numpy_motion(pos, period).view(np.int64))
