"""Shapes, batching, order invariance, validation, and a check against a plain reference."""

from __future__ import annotations

import numpy as np
import pytest

from swarmrules.errors import InputError
from swarmrules.metrics import CHANNELS, compute_metrics
from swarmrules.metrics.kernels import batch_metrics, sq_bound_le, sq_bound_lt


def random_walks(batch: int, frames: int, agents: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    start = rng.uniform(0.25, 7.75, size=(batch, 1, agents, 2))
    angle = rng.uniform(0.0, 2 * np.pi, size=(batch, frames - 1, agents))
    steps = 0.5 * np.stack([np.cos(angle), np.sin(angle)], axis=-1)
    pos = np.concatenate([start, start + np.cumsum(steps, axis=1)], axis=1)
    return np.clip(pos, 0.25, 7.75)


def reference(pos: np.ndarray, sensing: float = 1.0, window: float = 0.1) -> np.ndarray:
    """SPEC §3 written the obvious way with numpy, one trajectory (frames, n, 2)."""
    frames, n, _ = pos.shape
    out = np.zeros((frames, len(CHANNELS)))
    iu = np.triu_indices(n, 1)

    def dist(p):
        return np.sqrt(((p[:, None] - p[None]) ** 2).sum(-1))

    dbar0 = dist(pos[0])[iu].mean() if n > 1 else 0.0
    for t in range(frames):
        p = pos[t]
        com = p.mean(0)
        out[t, 0:2] = com
        out[t, 2] = 0.0 if t == 0 else np.sqrt(((p - pos[t - 1]) ** 2).sum(-1)).max()
        mode = []
        for axis in range(2):
            v = p[:, axis]
            count = (np.abs(v[None] - v[:, None]) < window).sum(1)
            mode.append(v[count == count.max()].min())
        out[t, 3] = np.hypot(mode[0] - com[0], mode[1] - com[1])
        out[t, 4] = np.sqrt(((p - pos[0]) ** 2).sum(-1)).max()
        out[t, 5] = np.sqrt(((p - com) ** 2).sum(-1)).max()
        if n > 1:
            d = dist(p)
            np.fill_diagonal(d, np.inf)
            out[t, 6] = (d <= sensing).sum() / n
            out[t, 7] = d.min(1).mean()
            out[t, 8] = (d[iu] < dbar0).sum() / n
    return out


def test_shapes_single_and_batch():
    pos = random_walks(3, 6, 4, 0)
    assert compute_metrics(pos).shape == (3, 6, 9)
    assert compute_metrics(pos[0]).shape == (6, 9)
    assert compute_metrics(pos[:0]).shape == (0, 6, 9)


def test_matches_reference_on_random_swarms():
    # Includes clustered swarms (small steps from a small square), so that neighbours,
    # mode windows and near ties actually occur.
    pos = np.concatenate([random_walks(4, 12, 20, 1), 3.0 + 0.2 * random_walks(4, 12, 20, 2)])
    m = compute_metrics(pos)
    for b in range(pos.shape[0]):
        np.testing.assert_allclose(m[b], reference(pos[b]), rtol=0, atol=1e-12)
    m = compute_metrics(pos, sensing_distance=2.5, mode_window=0.3)
    for b in range(pos.shape[0]):
        np.testing.assert_allclose(m[b], reference(pos[b], 2.5, 0.3), rtol=0, atol=1e-12)


@pytest.mark.parametrize("agents", [1, 2, 3, 9, 20])
def test_permutation_invariance(agents):
    rng = np.random.default_rng(agents)
    pos = np.concatenate(
        [random_walks(3, 11, agents, agents), 3.0 + 0.1 * random_walks(3, 11, agents, 99)]
    )
    base = compute_metrics(pos)
    for _ in range(3):
        perm = rng.permutation(agents)
        moved = compute_metrics(pos[:, :, perm])
        np.testing.assert_allclose(moved, base, rtol=0, atol=1e-12)
        # Stronger than SPEC asks: agents are summed in a canonical order, so the
        # values are bit-identical (no two agents share a starting point here).
        np.testing.assert_array_equal(moved, base)


def test_batch_equals_loop_exactly():
    pos = random_walks(37, 9, 6, 5)  # more than one prange chunk of 16
    batch = compute_metrics(pos)
    for b in range(pos.shape[0]):
        np.testing.assert_array_equal(batch[b], compute_metrics(pos[b]))


def test_other_dtypes_and_layouts_are_converted():
    pos = random_walks(2, 5, 4, 6)
    expected = compute_metrics(pos)
    compiled = set(batch_metrics.signatures)  # this worker may hold others (the warm-up)
    np.testing.assert_array_equal(compute_metrics(np.asfortranarray(pos)), expected)
    np.testing.assert_array_equal(compute_metrics(pos.tolist()), expected)
    as_int = np.round(pos * 10).astype(np.int64)
    np.testing.assert_array_equal(compute_metrics(as_int), compute_metrics(as_int / 1.0))
    out = compute_metrics(pos.astype(np.float32))
    assert out.dtype == np.float64
    read_only = np.broadcast_to(pos[0], pos.shape)
    np.testing.assert_array_equal(compute_metrics(read_only)[1], expected[0])
    # Everything above went through the batch kernel's signature of the first call.
    assert set(batch_metrics.signatures) == compiled


@pytest.mark.parametrize(
    "bad, words",
    [
        (np.zeros((3, 2)), "shaped"),
        (np.zeros((2, 3, 4, 5, 2)), "shaped"),
        (np.zeros((3, 4, 3)), "shaped"),
        (np.zeros((3, 0, 2)), "at least one agent"),
        (np.zeros((0, 4, 2)), "at least one frame"),
        (np.array([[["a", "b"]]]), "real numbers"),
        (np.ones((2, 2, 2)) * 1j, "real numbers"),
        ([[[0.0, 1.0]], [[1.0]]], "array of numbers"),
        (np.full((2, 3, 2), 1e200), "magnitude"),
    ],
)
def test_bad_input_raises_input_error(bad, words):
    with pytest.raises(InputError, match=words):
        compute_metrics(bad)


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_non_finite_positions_say_where(value):
    pos = random_walks(3, 4, 5, 8)
    pos[1, 2, 3, 0] = value
    with pytest.raises(InputError, match="trajectory 1, frame 2, agent 3"):
        compute_metrics(pos)
    with pytest.raises(InputError, match="frame 2, agent 3"):
        compute_metrics(pos[1])


@pytest.mark.parametrize(
    "kwargs",
    [
        {"sensing_distance": -1.0},
        {"sensing_distance": np.nan},
        {"mode_window": 0.0},
        {"mode_window": -0.1},
        {"mode_window": np.inf},
        {"mode_window": "wide"},
    ],
)
def test_bad_parameters_raise_input_error(kwargs):
    with pytest.raises(InputError):
        compute_metrics(random_walks(1, 2, 3, 0), **kwargs)


def test_squared_distance_bounds_match_rounded_sqrt():
    rng = np.random.default_rng(11)
    values = np.concatenate([rng.uniform(0, 10, 200), [0.0, 1.0, 0.5, 1e-300, 4.0]])
    for s in values:
        le = sq_bound_le(s)
        assert np.sqrt(le) <= s < np.sqrt(np.nextafter(le, np.inf))
        lt = sq_bound_lt(s)
        assert np.sqrt(lt) >= s
        assert lt == 0.0 or np.sqrt(np.nextafter(lt, -np.inf)) < s
