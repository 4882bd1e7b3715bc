"""The metrics' pairwise pass frame by frame (big swarms) gives the same bits as the pass
over all frames at once, on the cases where exactness is hardest: exact ties, points
exactly one mode window apart, tori and their seams, one or two agents."""

import numpy as np
import pytest

from swarmrules.metrics import close, compute_metrics, pairs
from swarmrules.metrics import kernels as mk


def _both(pos, sensing=1.0, window=0.1, period=None):
    frames, agents = pos.shape[:2]
    outs = []
    for by_frame in (None, True):
        out = np.zeros((frames, 9))
        scratch, order = mk.make_scratch(frames, agents)
        mk.trajectory_metrics(pos, sensing, window, out, scratch, order, period, by_frame)
        outs.append(out)
    return outs


@pytest.mark.parametrize("period", [None, (12.0, 12.0)])
def test_lattice_points_with_exact_ties_and_window_edges(period):
    # a 0.1 m lattice: many pairs exactly 0.1 m apart along an axis (the open window
    # excludes them) and exactly 1 m apart (the closed sensing distance includes them)
    rng = np.random.default_rng(0)
    pos = np.round(rng.uniform(0, 12, (7, 400, 2)) * 10) / 10 % 12.0
    brute, frames = _both(pos, period=period)
    assert np.array_equal(brute, frames)


@pytest.mark.parametrize("agents", [1, 2, 3, 40])
def test_few_agents(agents):
    pos = np.random.default_rng(agents).uniform(0, 8, (5, agents, 2))
    for period in (None, (8.0, 8.0)):
        brute, frames = _both(pos, period=period)
        assert np.array_equal(brute, frames)


def test_coincident_agents_and_a_single_point():
    pos = np.zeros((3, 50, 2))
    pos[:, 25:] = 1.0
    brute, frames = _both(pos)
    assert np.array_equal(brute, frames)
    assert frames[0, 7] == 0.0  # every agent has another on top of it


def test_a_swarm_crossing_the_seam_of_a_torus():
    # a tight swarm drifting across x = 0 and y = 0: minimum images and unwrapping
    rng = np.random.default_rng(3)
    start = rng.normal(0.0, 0.8, (300, 2))
    drift = np.arange(20)[:, None, None] * np.array([0.37, -0.21])
    pos = (start[None] + drift + rng.normal(0, 0.05, (20, 300, 2))) % 10.0
    brute, frames = _both(pos, sensing=0.7, window=0.25, period=(10.0, 10.0))
    assert np.array_equal(brute, frames)


def test_hand_checked_frame():
    # 3 agents on a line 0, 1, 3 m: nearest 1, 1, 2 (mean 4/3); within 1 m: one pair
    # (local density 2/3); mean pair distance of frame 0 is 2: pairs closer are (0,1), 1/3
    pos = np.array([[[0.0, 0.0], [1.0, 0.0], [3.0, 0.0]]])
    for by_frame in (None, True):
        out = np.zeros((1, 9))
        scratch, order = mk.make_scratch(1, 3)
        mk.trajectory_metrics(pos, 1.0, 0.1, out, scratch, order, None, by_frame)
        assert out[0, 7] == pytest.approx(4 / 3)
        assert out[0, 6] == pytest.approx(2 / 3)
        assert out[0, 8] == pytest.approx(1 / 3)


def test_batch_equals_loop_above_the_threshold():
    rng = np.random.default_rng(7)
    n = mk.PAIRS_MIN
    pos = rng.uniform(0, 40, (3, 6, n, 2))
    batch = compute_metrics(pos)
    for b in range(3):
        assert np.array_equal(batch[b], compute_metrics(pos[b]))
        brute, _ = _both(pos[b])
        assert np.array_equal(batch[b], brute)


@pytest.mark.parametrize("spread", [1e-310, 0.0, 1.0, 1e6])
def test_resort_sorts_from_any_previous_order(spread):
    # the bucket sort of the mode counts: sorted from a previous order, from none (-1),
    # on ranges too small to cut into buckets (subnormal), one value, and two far clusters
    rng = np.random.default_rng(5)
    n = 257
    u = rng.uniform(0, 1, n) * spread
    u[:40] += 1e9 * spread  # a far cluster
    u[40:60] = u[60]  # exact ties
    for previous in (np.full(n, -1), rng.permutation(n), np.argsort(u + rng.normal(0, 0.01, n))):
        order = previous.astype(np.int64)
        pairs._resort(u, order, n, np.empty(3 * n, dtype=np.int64))
        assert sorted(order.tolist()) == list(range(n))
        assert np.all(np.diff(u[order]) >= 0)


@pytest.mark.parametrize("period", [None, (30.0, 30.0)])
def test_grouped_close_pairs_of_a_drifting_swarm(period):
    # groups that move together are decided frame by frame from their offsets
    # (close.py); the counts equal the pass over all pairs
    rng = np.random.default_rng(11)
    n, fp = 300, 16
    start = rng.uniform(0, 30, (n, 2))
    drift = np.arange(fp)[None, :, None] * np.array([0.9, -0.4])
    rows = start[:, None] + drift + rng.normal(0, 0.05, (n, fp, 2)).cumsum(1)
    x, y = np.ascontiguousarray(rows[..., 0]), np.ascontiguousarray(rows[..., 1])
    beta2 = mk.sq_bound_lt(11.0)
    counts = []
    for kernel in (pairs.close_pairs, close.close_pairs):
        out = np.zeros(fp)
        kernel(x, y, n, fp, beta2, out, period)
        counts.append(out)
    assert np.array_equal(*counts)
    assert 0 < counts[0][0] < pairs.PAIR_SHIFT * n * (n - 1) / 2
