"""The simulator's shortcuts change no bit: the contact hint, the front-first sort, the
fixed-point shortcut. (Bit-identity with the simulator before the speed-ups was checked
on 10,360 (tree, start, headings) triples when they were made; see docs/model.md.)"""

import numpy as np
import pytest

from swarmrules.config import SimConfig
from swarmrules.simulation import kernels, random_initial_positions, simulate


def _first_contact(xs, ys, i, ex, ey, reach2, hint):
    times = np.empty(xs.shape[0])
    return kernels._first_contact(xs, ys, times, i, xs[i], ys[i], ex, ey, reach2, hint)


def _lanes(points):
    """Positions split by axis and padded to whole vectors with discs at infinity."""
    width = kernels.lane_width(len(points))
    xs = np.full(width, np.inf)
    ys = np.full(width, np.inf)
    xs[: len(points)], ys[: len(points)] = np.asarray(points, dtype=float).T
    return xs, ys


def test_hints_do_not_change_the_first_contact():
    reach2 = 0.5**2
    rng = np.random.default_rng(5)
    layouts = [rng.uniform(0, 3, size=(12, 2)) for _ in range(300)]
    # exact ties: two discs symmetric about the path, and discs touching the mover
    layouts.append([(0.0, 0.0), (1.0, 0.3), (1.0, -0.3), (2.0, 0.0)])
    layouts.append([(0.0, 0.0), (0.5, 0.0), (0.0, 0.5), (-0.5, 0.0), (0.3, 0.4)])
    for points in layouts:
        xs, ys = _lanes(points)
        for i in range(len(points)):
            for ex, ey in ((1.0, 0.0), (0.6, 0.8), (-0.2, 0.1)):
                plain = _first_contact(xs, ys, i, ex, ey, reach2, -1)
                for hint in range(len(points)):
                    assert _first_contact(xs, ys, i, ex, ey, reach2, hint) == plain


def test_front_first_order_is_by_key_then_index():
    rng = np.random.default_rng(3)
    for n in (1, 2, 7, 20, 33):
        keys = rng.choice([-1.0, -0.0, 0.0, 0.5, 2.0], size=n) + (rng.random(n) < 0.5)
        order = np.zeros(n, dtype=np.int64)
        kernels.sort_front_first(keys, order)
        assert list(order) == sorted(range(n), key=lambda i: (-keys[i], i))


def _tick_by_tick(leaves, initial, headings, config):
    """One swarm's trajectory from ``step`` and ``collide`` tick after tick, without the
    shortcut of ``simulate`` at a fixed point."""
    n = initial.shape[0]
    m = kernels.lane_width(n)
    counts = np.zeros(kernels.N_ACTIONS, dtype=np.int64)
    kernels.tree_counts(leaves, counts)
    cos_h, sin_h, keys = np.zeros(m), np.zeros(m), np.zeros(m)
    dest, lanes, work = np.zeros((2, m)), np.zeros((3, m)), np.zeros((kernels.WORK_ROWS, m))
    order, hints = np.arange(n), np.full((2, n), -1, dtype=np.int64)
    r = config.radius
    width, height = config.arena
    walls = (r, width - r, height - r)
    out = np.empty((headings.shape[0] + 1, n, 2))
    out[0] = initial
    clean = True  # the starts below are clean
    for t in range(headings.shape[0]):
        kernels.heading_units(headings[t], cos_h, sin_h)
        d_sense = config.sensing_distance
        args = (config.speed, config.tick, d_sense * d_sense, np.inf, work, walls)
        # period and grid passed as the simulator passes them (no new specialisation)
        kernels.step(counts, out[t], dest, keys, cos_h, sin_h, *args, None, None)
        passes, tolerance = config.relax_passes, config.overlap_tolerance
        clean = kernels.collide(
            out[t + 1], out[t], dest, keys, order, lanes, hints, r, width, height, passes,
            tolerance, clean, None, None,
        )  # fmt: skip
    return out


@pytest.mark.parametrize("tree", [(5,), (0,), (0, 0, 8), (2,), (3, 3), (1, 6), (9,)])
def test_a_fixed_point_is_repeated_as_the_ticks_would(tree):
    config = SimConfig(agents=40)
    initial = random_initial_positions(2, 40, config)
    headings = np.random.default_rng(0).random((80, 40)) * (2 * np.pi)
    leaves = np.array([tree])
    fast = simulate(leaves, initial[None], headings[None], config)[0]
    assert np.array_equal(fast, _tick_by_tick(leaves[0], initial, headings, config))
