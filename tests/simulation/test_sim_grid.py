"""Cell lists for big swarms: the same bits as the brute-force loops (docs/model.md, Big
swarms), and the grid's own pieces against hand-checked or brute-force answers."""

import math

import numba
import numpy as np
import pytest

from swarmrules import grid as cells
from swarmrules.config import SimConfig
from swarmrules.simulation import kernels, random_initial_positions, simulate
from swarmrules.simulation.simulate import _kernel_params
from swarmrules.trees import encode_batch, parse_tree


def _both(tree, initial, cfg, ticks=30, seed=0):
    """The trajectory by brute force and through the grid (both forced)."""
    leaves = encode_batch([parse_tree(tree)])[0]
    heads = np.random.default_rng(seed).random((ticks, len(initial))) * 2 * math.pi
    runs = []
    params = _kernel_params(cfg)
    # brute force with the arguments simulate_batch passes (a period only on a torus, no
    # grid): an explicit None would compile the whole simulator once more
    brute = () if cfg.period is None else (cfg.period,)
    for extra in (brute, (cfg.period, kernels.make_grid(len(initial), params))):
        out = np.zeros((ticks + 1, len(initial), 2))
        kernels.simulate_one(leaves, initial, heads, params, out, *extra)
        runs.append(out)
    return runs


def _world(agents, boundary="walls", **kw):
    side = 8.0 * math.sqrt(agents / 20)
    return SimConfig(agents=agents, arena=(side, side), boundary=boundary, **kw)


@pytest.mark.parametrize("boundary", ["walls", "periodic"])
@pytest.mark.parametrize("tree", ["A S C", "D R R", "C C C", "S R NE", "A A A"])
def test_grid_equals_brute_force_on_a_big_swarm(boundary, tree):
    cfg = _world(300, boundary)
    brute, grid = _both(tree, random_initial_positions(3, 300, cfg), cfg)
    assert np.array_equal(brute, grid)
    assert not np.array_equal(grid[0], grid[-1])  # something moved


def test_grid_equals_brute_force_in_a_packed_corner_pile():
    # a pile exactly touching in the south-west corner, driven into it: every move is a
    # contact and a slide
    cfg = SimConfig(arena=(8.0, 8.0))
    idx = np.arange(100)
    pile = np.column_stack([0.25 + 0.5 * (idx % 10), 0.25 + 0.5 * (idx // 10)])
    brute, grid = _both("SW S C", pile, cfg)
    assert np.array_equal(brute, grid)
    assert kernels.max_overlap(grid[-1], 0.25) < 1e-9


def test_grid_equals_brute_force_with_an_overlapping_start_and_finite_perception():
    cfg = SimConfig(arena=(10.0, 10.0), perception_range=2.0, sensing=0.2)
    start = np.random.default_rng(5).uniform(0.3, 9.7, (120, 2))  # overlaps: relaxed first
    for tree in ("A C S", "D C R"):
        brute, grid = _both(tree, start, cfg)
        assert np.array_equal(brute, grid)


def test_grid_equals_brute_force_on_a_small_torus_whose_rings_wrap():
    # 8 x 8 m torus with cells of about 1.1 m: nearest-agent rings wrap after 3 rings
    cfg = SimConfig(boundary="periodic", arena=(8.0, 8.0))
    start = random_initial_positions(1, 6, cfg)
    for tree in ("C C R", "S A NE"):
        brute, grid = _both(tree, start, cfg, ticks=40)
        assert np.array_equal(brute, grid)


def test_nearest_ties_go_to_the_lower_index_through_the_grid():
    # agent 0 at the centre of a plus of four agents 1 m away: all tie
    pos = np.array([[5.0, 5.0], [5.0, 6.0], [4.0, 5.0], [6.0, 5.0], [5.0, 4.0]])
    pos = np.vstack([pos, [[1.0, 1.0], [9.0, 9.0]]])
    n = len(pos)
    cfg = SimConfig(arena=(10.0, 10.0))
    grid = kernels.make_grid(n, _kernel_params(cfg))
    cells.build(pos[:, 0].copy(), pos[:, 1].copy(), n, grid[0], grid[1], grid[2])
    rows = [np.zeros(n) for _ in range(3)]
    kernels.nearest_grid(pos[:, 0].copy(), pos[:, 1].copy(), n, np.inf, *rows, None, grid)
    assert rows[0][0] == 1.0 and (rows[1][0], rows[2][0]) == (0.0, 1.0)  # agent 1, north
    brute = [np.zeros(n) for _ in range(3)]
    kernels.nearest(pos[:, 0].copy(), pos[:, 1].copy(), n, np.inf, *brute)
    for a, b in zip(rows, brute, strict=True):
        assert np.array_equal(a, b)


def test_merge_sort_orders_as_the_counting_sort():
    rng = np.random.default_rng(2)
    for n in (1, 2, 7, 64, 301):
        keys = np.round(rng.normal(size=n), 1)  # many ties
        keys[rng.random(n) < 0.2] = 0.0
        keys[rng.random(n) < 0.1] = -0.0
        a = np.zeros(n, dtype=np.int64)
        b = np.zeros(n, dtype=np.int64)
        kernels.sort_front_first(keys, a)
        kernels.sort_front_first_merge(keys, b, np.zeros(n, dtype=np.int64))
        assert np.array_equal(a, b)
    keys = np.array([1.0, 3.0, 3.0, -2.0])
    out = np.zeros(4, dtype=np.int64)
    kernels.sort_front_first_merge(keys, out, np.zeros(4, dtype=np.int64))
    assert out.tolist() == [1, 2, 0, 3]


@pytest.mark.parametrize("periodic", [False, True])
def test_gather_lists_every_agent_in_a_box_once(periodic):
    rng = np.random.default_rng(4)
    n, w, h = 500, 30.0, 20.0
    xs = rng.uniform(0, w, n)
    ys = rng.uniform(0, h, n)
    geo = np.zeros(cells.GEO_SIZE)
    cells.make_geometry(w, h, 1.3, n, geo)
    assert cells.cell_count(geo) <= cells.max_cells(n)
    head = np.zeros(cells.cell_count(geo), dtype=np.int64)
    links = np.zeros((3, n), dtype=np.int64)
    cells.build(xs, ys, n, geo, head, links)
    cand = np.zeros(n, dtype=np.int64)
    for _ in range(50):
        x, y = rng.uniform(-2, w + 2), rng.uniform(-2, h + 2)
        r = rng.uniform(0.1, 12.0)
        m = _gather(x - r, x + r, y - r, y + r, geo, head, links, periodic, cand)
        got = cand[:m]
        assert len(set(got.tolist())) == m  # nobody twice
        dx = xs - x
        dy = ys - y
        if periodic:
            dx -= w * np.round(dx / w)
            dy -= h * np.round(dy / h)
        inside = np.flatnonzero((np.abs(dx) <= r) & (np.abs(dy) <= r))
        assert set(inside.tolist()) <= set(got.tolist())


@numba.njit
def _gather(lo_x, hi_x, lo_y, hi_y, geo, head, links, periodic, cand):
    return cells.gather(lo_x, hi_x, lo_y, hi_y, geo, head, links, periodic, cand)


@numba.njit
def _move(i, x, y, geo, head, links):
    cells.relink(i, x, y, geo, head, links)


def test_relink_keeps_every_agent_filed_once():
    rng = np.random.default_rng(6)
    n = 60
    xs = rng.uniform(0, 10, n)
    ys = rng.uniform(0, 10, n)
    geo = np.zeros(cells.GEO_SIZE)
    cells.make_geometry(10.0, 10.0, 1.0, n, geo)
    head = np.zeros(cells.cell_count(geo), dtype=np.int64)
    links = np.zeros((3, n), dtype=np.int64)
    cells.build(xs, ys, n, geo, head, links)
    for _ in range(500):
        i = int(rng.integers(n))
        xs[i], ys[i] = rng.uniform(0, 10, 2)
        _move(i, xs[i], ys[i], geo, head, links)
    filed = []
    for c in range(cells.cell_count(geo)):
        j = head[c]
        while j >= 0:
            assert links[2, j] == c
            filed.append(j)
            j = links[0, j]
    assert sorted(filed) == list(range(n))


def test_batch_equals_loop_above_the_threshold():
    cfg = _world(kernels.GRID_MIN_PERIODIC, "periodic")
    n = cfg.agents
    leaves = encode_batch([parse_tree(t) for t in ("A S C", "R R D", "C NE S")])
    init = np.stack([random_initial_positions(s, n, cfg) for s in range(3)])
    heads = np.random.default_rng(0).random((3, 20, n)) * 2 * math.pi
    batch = simulate(leaves, init, heads, cfg)
    for b in range(3):
        out = np.zeros((21, n, 2))
        params = _kernel_params(cfg)
        grid = kernels.make_grid(n, params)
        kernels.simulate_one(leaves[b], init[b], heads[b], params, out, cfg.period, grid)
        assert np.array_equal(batch[b], out)
