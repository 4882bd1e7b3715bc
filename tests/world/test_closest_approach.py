"""closest_approach_radius by k-d trees against the pass over all pairs it replaced."""

import math

import numpy as np
import pytest

from swarmrules.world.estimate import _count, _min_image, closest_approach_radius


def all_pairs(positions, period=None):
    """The pass over all pairs of every sampled tick (the code before, kept verbatim)."""
    frames, agents = positions.shape[:2]
    if agents < 2:
        return math.nan, "none", "one agent: no approaches"
    pick = np.unique(np.linspace(0, frames - 1, min(frames, 400)).astype(int))
    i, j = np.triu_indices(agents, 1)
    diff = positions[pick][:, i] - positions[pick][:, j]
    if period is not None:
        diff = _min_image(diff, period)
    dist = np.linalg.norm(diff, axis=2)
    d = np.sort(dist[dist > 0])
    if not d.size:
        return math.nan, "none", "agents coincide"
    m = float(d[min(2, d.size - 1)])
    close = (dist > 0) & (dist <= 1.03 * m)
    contacts = int(close[0].sum() + (close[1:] & ~close[:-1]).sum())
    pairs = int(close.any(axis=0).sum())
    conf = "high" if contacts >= 10 else "medium" if contacts >= 3 else "low"
    detail = f"{_count(contacts, 'contact')} ({_count(pairs, 'pair')}) within 3% of the closest"
    return m / 2, conf, detail


def _case(rng, kind):
    frames, agents = int(rng.integers(1, 40)), int(rng.integers(2, 60))
    side = float(rng.uniform(2.0, 30.0))
    if kind == "lattice":  # exact ties: agents on a grid of 0.5, moving by whole steps
        pos = rng.integers(0, 12, (frames, agents, 2)) * 0.5
    elif kind == "walk":  # a random walk with contacts: discs that drift and touch
        start = rng.uniform(0, side, (1, agents, 2))
        pos = start + np.cumsum(rng.normal(0, 0.3, (frames, agents, 2)), axis=0)
    else:  # uniform, a few agents copied onto others (coincident, distance 0)
        pos = rng.uniform(-side, side, (frames, agents, 2))
        copy = rng.integers(0, agents, 3)
        pos[:, copy[:2]] = pos[:, copy[2:3]]
    return pos, side


@pytest.mark.parametrize("kind", ["lattice", "walk", "uniform"])
@pytest.mark.parametrize("torus", [False, True])
def test_equal_to_the_pass_over_all_pairs(kind, torus):
    rng = np.random.default_rng(13 + 2 * torus + len(kind))
    for _ in range(20):
        pos, side = _case(rng, kind)
        period = (side, 0.8 * side) if torus else None
        assert closest_approach_radius(pos, period) == all_pairs(pos, period)


@pytest.mark.parametrize("period", [None, (10.0, 10.0)])
def test_few_approaches_and_coincident_agents_as_before(period):
    two = np.array([[[1.0, 1.0], [4.0, 5.0]]] * 3)  # one pair: 3 approaches of 5
    one_tick = two[:1]  # fewer than three approaches: the largest is kept
    still = np.zeros((5, 4, 2))  # every agent at one point
    far = np.array([[[0.0, 0.0], [0.0, 0.0], [9.0, 0.5]]] * 2)  # 2 coincide, one apart
    for pos in (two, one_tick, still, far, two[:, :1]):
        assert closest_approach_radius(pos, period) == all_pairs(pos, period)


def test_many_frames_are_sampled_as_before():
    """More than 400 frames: the same 400 evenly spaced ticks."""
    rng = np.random.default_rng(5)
    start = rng.uniform(0, 10, (1, 30, 2))
    pos = start + np.cumsum(rng.normal(0, 0.2, (901, 30, 2)), axis=0)
    assert closest_approach_radius(pos) == all_pairs(pos)
    assert closest_approach_radius(pos, (10.0, 10.0)) == all_pairs(pos, (10.0, 10.0))
