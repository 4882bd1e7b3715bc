"""The windows' start states of the extended search's observed protocol: a first window
from frame 0 (or the first tick scored on its own), inertia's last step as observed,
hidden headings drawn once per replicate."""

import numpy as np

from swarmrules.config import SearchConfig, SimConfig
from swarmrules.observation import Trajectory
from swarmrules.search.evaluator import Evaluator
from swarmrules.search.extended import (
    FIRST_DRAWS,
    _windows,
    build_ext_evaluator,
    extended_start,
    reads_headings,
    start_headings,
)
from swarmrules.search.extract import _streams
from swarmrules.simulation import random_initial_positions
from swarmrules.simulation.extended import simulate_nodes, unit_headings
from swarmrules.trees.extended import canonical, parse_node

CFG = SimConfig(agents=8, ticks=12, arena=(6.0, 6.0))


def _observation(text: str, seed: int = 4):
    tree = canonical(parse_node(text))
    init = random_initial_positions(seed, CFG.agents, CFG)
    h0 = unit_headings(np.random.default_rng(seed).random(CFG.agents) * 2 * np.pi)
    heads = np.zeros((1, CFG.ticks, CFG.agents))
    pos = simulate_nodes([tree], init[None], h0[None], heads, CFG)[0]
    return tree, Trajectory(positions=pos, dt=1.0, arena=CFG.arena), h0


def test_windows_run_end_to_end_from_frame_1_and_from_0_when_its_headings_are_known():
    assert _windows(101, 3) == (list(range(1, 98, 3)), 3)
    assert _windows(101, 3, True) == ([0, *range(1, 98, 3)], 3)
    assert _windows(13, 3, True) == ([0, 1, 4, 7], 3)
    assert _windows(13, None) == ([1], 11)  # one run, as before
    assert _windows(13, 11) == ([1], 11)


def test_a_window_starts_from_the_observed_last_step():
    # south_east into the corner: agents pressed against the walls make short steps
    _, obs, _ = _observation("sequence(inertia[0.5], south_east)")
    drawn = start_headings(obs, np.random.default_rng(0), 3)
    for f in (1, 5, 9):
        initial, heading0, last0 = extended_start(obs, f, drawn, CFG)
        step = obs.positions[f] - obs.positions[f - 1]
        assert np.array_equal(initial[0], obs.positions[f])
        assert np.array_equal(last0[0], step)  # the displacement, not a full step
    assert np.linalg.norm(step, axis=1).min() < 0.5 * CFG.speed * CFG.tick
    initial, heading0, last0 = extended_start(obs, 0, drawn, CFG)
    assert np.array_equal(heading0, drawn) and np.array_equal(last0, drawn * CFG.speed)


def test_a_still_agent_keeps_one_drawn_heading_in_every_window():
    pos = np.zeros((6, 3, 2))
    pos[:, 0] = [1.0, 1.0]  # agent 0 never moves
    pos[:, 1, 0] = 3.0 + np.arange(6)  # agent 1 moves east
    pos[:, 1, 1] = 3.0
    pos[:, 2] = [8.0, 8.0]
    pos[4:, 2, 1] = [9.0, 10.0]  # agent 2 stands still until frame 3, then moves north
    obs = Trajectory(positions=pos, dt=1.0, arena=(12.0, 12.0))
    sim = SimConfig(agents=3, arena=(12.0, 12.0))
    drawn = start_headings(obs, np.random.default_rng(1), 4)
    assert np.allclose(np.linalg.norm(drawn, axis=2), 1.0)
    assert len(np.unique(drawn[:, 0], axis=0)) == 4  # drawn per replicate
    for f in (0, 1, 3, 4):
        _, heading0, last0 = extended_start(obs, f, drawn, sim)
        assert np.array_equal(heading0[:, 0], drawn[:, 0])  # one draw, every window
        assert np.array_equal(heading0[:, 2], drawn[:, 2] if f < 4 else np.tile([0.0, 1.0], (4, 1)))
        if f:
            assert (heading0[:, 1] == [1.0, 0.0]).all()
            assert np.array_equal(last0[:, 0], np.zeros((4, 2)))
            assert (last0[:, 1] == [1.0, 0.0]).all()
        else:
            assert np.array_equal(heading0, drawn) and np.array_equal(last0, drawn * sim.speed)
    tracked = Trajectory(positions=pos, dt=1.0, arena=(12.0, 12.0), headings=np.zeros((6, 3)))
    assert (start_headings(tracked, np.random.default_rng(1), 4)[:, :, 0] == 1.0).all()


def test_true_tree_replays_every_window_from_frame_1_bit_for_bit():
    tree, obs, h0 = _observation("sequence(inertia[0.75], south_east)")
    ev = build_ext_evaluator(obs, SearchConfig(seed=0), CFG, _streams(0, 3), ("polarisation",), 3)
    assert ev.starts == [1, 4, 7]
    for s, f in enumerate(ev.starts):
        run = simulate_nodes(
            [tree], ev.initial[:1, s], ev.heading0[:1, s], ev.window_headings[:1, s], CFG,
            ev.last0[:1, s],
        )[0]  # fmt: skip
        assert np.array_equal(run, obs.positions[f : f + 4])
    # with the tracker's headings at frame 0 the first tick is scored too; the
    # heading readers' frame-0 window is then known: one run
    told = Trajectory(
        positions=obs.positions,
        dt=1.0,
        arena=CFG.arena,
        headings=np.tile(np.arctan2(h0[:, 1], h0[:, 0]), (CFG.ticks + 1, 1)),
    )
    ev = build_ext_evaluator(told, SearchConfig(seed=0), CFG, _streams(0, 3), ("polarisation",), 3)
    assert ev.starts == [0, 1, 4, 7]
    assert reads_headings(tree) and ev.replicates(tree) == 1
    # a tree that reads no heading moves alike under every draw: one run
    pos = np.concatenate([obs.positions[:1], obs.positions], 0)  # agents still at frame 1
    hidden = Trajectory(positions=pos, dt=1.0, arena=CFG.arena)
    ev = build_ext_evaluator(
        hidden, SearchConfig(seed=0), CFG, _streams(0, 3), ("polarisation", "mean_speed"), 3
    )
    plain = canonical(parse_node("sequence(alone[2], south_east)"))
    assert not reads_headings(plain) and ev.replicates(plain) == 1 and ev.window_runs(tree) == 3
    assert ev.replicates(tree) == FIRST_DRAWS * 3  # its first tick: a fresh set rescores it


def test_last0_none_is_a_full_step_along_the_heading_bit_for_bit():
    tree, obs, h0 = _observation("sequence(inertia[0.9], keep_heading)")
    init = obs.positions[:1]
    heads = np.zeros((1, CFG.ticks, CFG.agents))
    full = simulate_nodes([tree], init, h0[None], heads, CFG, h0[None] * CFG.speed * CFG.tick)
    assert np.array_equal(full[0], obs.positions)
    half = simulate_nodes([tree], init, h0[None], heads, CFG, h0[None] * 0.5)
    assert not np.array_equal(half[0], obs.positions)


def test_the_first_tick_is_scored_on_its_own_under_drawn_hidden_headings():
    # avoid_walls moves the agents off the walls in tick 0 -> 1 only (planted 13): the
    # windows from frame 1 see a still swarm, the first tick's own score tells it apart
    start = random_initial_positions(0, CFG.agents, CFG)
    start[:2] = [[0.5, 3.0], [5.5, 2.0]]  # two agents near the walls (three more)
    tree = canonical(parse_node("sequence(avoid_walls[1])"))
    heads = np.zeros((1, CFG.ticks, CFG.agents))
    pos = simulate_nodes([tree], start[None], unit_headings(np.zeros((1, 8))), heads, CFG)[0]
    assert (pos[1] != pos[0]).any() and (pos[2:] == pos[1]).all()
    obs = Trajectory(positions=pos, dt=1.0, arena=CFG.arena)
    search = SearchConfig(seed=0, replicates=3)
    ev = build_ext_evaluator(obs, search, CFG, _streams(0, 3), ("polarisation", "com_x"), 3)
    assert ev.starts == [1, 4, 7] and ev.first.starts == [0]
    assert np.array_equal(ev.first.initial[0, 0], pos[0]) and len(ev.first.heading0) == 48
    stop, keep = (canonical(parse_node(t)) for t in ("sequence(stop)", "sequence(keep_heading)"))
    assert ev.first.replicates(tree) == 1 and ev.first.replicates(keep) == FIRST_DRAWS * 3
    run = simulate_nodes(
        [tree], ev.first.initial[:1, 0], ev.first.heading0[:1, 0], ev.first.window_headings[:1, 0],
        CFG, ev.first.last0[:1, 0],
    )[0]  # fmt: skip
    assert np.array_equal(run, pos[:2])  # the first tick replayed bit for bit
    scores = ev([tree, stop, keep])
    assert scores[0] == 0.0 and scores[1] > 0.0 and scores[2] > 0.0
    # a tree's score is its windows' plus its first tick's, both under one normaliser
    windows, _ = Evaluator.scores_and_metrics(ev, [stop, keep])
    ticks = [ev.first.score_runs(m) for m in ev.first.simulate_metrics([stop, keep])]
    assert windows[0] == 0.0 and windows[1] > 0.0
    assert scores[1] == ticks[0] and scores[2] == windows[1] + ticks[1]
    assert scores[1] == 5 / 8  # stop: no agent moves, 5 of the 8 did (the share's distance)
    # with the tracker's headings the first window starts at frame 0: no separate tick
    told = Trajectory(positions=pos, dt=1.0, arena=CFG.arena, headings=np.zeros((13, 8)))
    ev = build_ext_evaluator(told, search, CFG, _streams(0, 3), ("polarisation",), 3)
    assert ev.starts == [0, 1, 4, 7] and ev.first is None
