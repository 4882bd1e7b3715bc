"""Each of the nine channels on configurations small enough to work out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarmrules.metrics import CHANNELS, compute_metrics

C = {name: k for k, name in enumerate(CHANNELS)}


def traj(*frames: list[tuple[float, float]]) -> np.ndarray:
    """A (frames, agents, 2) float64 trajectory from lists of (x, y)."""
    return np.array(frames, dtype=np.float64)


def test_channel_names_and_order():
    assert CHANNELS == (
        "com_x",
        "com_y",
        "max_shift",
        "mode_index",
        "longest_path",
        "max_radius",
        "local_density",
        "nn_distance",
        "beta_index",
    )


def test_com_shift_path_radius_by_hand():
    p = traj(
        [(1, 1), (3, 1), (2, 4)],
        [(4, 5), (3, 2), (2, 4)],
        [(4, 5), (3, 0), (2, 4)],
    )
    m = compute_metrics(p)
    assert m.shape == (3, 9)
    assert m.dtype == np.float64
    # Frame 0: com = ((1+3+2)/3, (1+1+4)/3) = (2, 2).
    assert m[0, C["com_x"]] == pytest.approx(2.0, abs=1e-12)
    assert m[0, C["com_y"]] == pytest.approx(2.0, abs=1e-12)
    # Nothing before frame 0, and nobody has left their start yet.
    assert m[0, C["max_shift"]] == 0.0
    assert m[0, C["longest_path"]] == 0.0
    # Radii from (2, 2): |(-1,-1)| = sqrt 2, |(1,-1)| = sqrt 2, |(0,2)| = 2 -> 2.
    assert m[0, C["max_radius"]] == pytest.approx(2.0, abs=1e-12)

    # Frame 1: agent 0 moves (1,1) -> (4,5), a 3-4-5 step of 5; agent 1 moves 1; agent 2 stays.
    assert m[1, C["max_shift"]] == pytest.approx(5.0, abs=1e-12)
    assert m[1, C["longest_path"]] == pytest.approx(5.0, abs=1e-12)
    # com = ((4+3+2)/3, (5+2+4)/3) = (3, 11/3).
    assert m[1, C["com_x"]] == pytest.approx(3.0, abs=1e-12)
    assert m[1, C["com_y"]] == pytest.approx(11 / 3, abs=1e-12)
    # Radii: (4,5)-(3,11/3) = (1, 4/3) -> 5/3; (3,2) -> (0, -5/3) -> 5/3;
    # (2,4) -> (-1, 1/3) -> sqrt(10)/3 ~ 1.054. Max 5/3.
    assert m[1, C["max_radius"]] == pytest.approx(5 / 3, abs=1e-12)

    # Frame 2: only agent 1 moves, (3,2) -> (3,0): shift 2 (from frame 1, not frame 0);
    # its path from (3,1) is 1, agent 0 is still 5 from its start -> longest_path 5.
    assert m[2, C["max_shift"]] == pytest.approx(2.0, abs=1e-12)
    assert m[2, C["longest_path"]] == pytest.approx(5.0, abs=1e-12)


def test_mode_tie_between_equal_clusters_takes_smaller_value():
    # x: two clusters {5.0, 5.05} and {2.0, 2.05}; every agent counts 2 (itself and its
    # partner, |5.05 - 5.0| = 0.05 < 0.1) -> all tie -> the smallest x, 2.0.
    # y: 1, 3, 5, 7, all alone, each count 1 -> tie -> the smallest y, 1.0.
    # The mode (2.0, 1.0) is nobody's position: x and y are taken independently.
    p = traj([(5.0, 3.0), (2.05, 7.0), (5.05, 1.0), (2.0, 5.0)])
    m = compute_metrics(p)
    # com = ((5 + 2.05 + 5.05 + 2)/4, (3+7+1+5)/4) = (3.525, 4).
    # mode_index = |(2.0 - 3.525, 1.0 - 4)| = hypot(1.525, 3).
    assert m[0, C["mode_index"]] == pytest.approx(math.hypot(1.525, 3.0), rel=1e-12)


def test_mode_bigger_cluster_wins_even_at_larger_value():
    # x: {6.0, 6.02, 6.04} all within 0.1 of each other -> count 3 each; {1.0, 1.02} -> 2.
    # mode_x = the smallest of the count-3 values, 6.0. y: all 4.0 -> count 5 -> 4.0.
    p = traj([(1.0, 4.0), (6.04, 4.0), (6.02, 4.0), (1.02, 4.0), (6.0, 4.0)])
    m = compute_metrics(p)
    # com_x = (1 + 6.04 + 6.02 + 1.02 + 6)/5 = 20.08/5 = 4.016; com_y = 4.
    # mode_index = |(6.0 - 4.016, 0)| = 1.984.
    assert m[0, C["mode_index"]] == pytest.approx(1.984, abs=1e-12)


def test_mode_window_is_strict():
    # With mode_window 0.25 and x = 1.0, 1.25, 1.5, 3.0, neighbouring gaps are exactly
    # 0.25 (representable), which is NOT < 0.25: every count is 1 -> tie -> mode_x = 1.0.
    # (A <= window would give 1.25 a count of 3 and make it the mode.)
    # y: all 0.5 -> mode_y = 0.5 = com_y.
    p = traj([(1.5, 0.5), (3.0, 0.5), (1.0, 0.5), (1.25, 0.5)])
    m = compute_metrics(p, mode_window=0.25)
    # com_x = (1 + 1.25 + 1.5 + 3)/4 = 6.75/4 = 1.6875 -> mode_index = 0.6875.
    assert m[0, C["mode_index"]] == pytest.approx(0.6875, abs=1e-12)
    # Slightly wider window: 1.25 now sees 1.0 and 1.5 -> count 3 -> mode 1.25.
    m = compute_metrics(p, mode_window=0.2500001)
    assert m[0, C["mode_index"]] == pytest.approx(1.6875 - 1.25, abs=1e-12)


def test_density_and_nn_walls_coincident_and_sensing_boundary():
    # A at the south-west wall limit (0.25, 0.25), B and C both at (1.25, 0.25), D at the
    # north-east wall limit (7.75, 7.75).
    # |AB| = |AC| = 1.0 exactly: on the sensing boundary, which counts (<=).
    # |BC| = 0: coincident agents are neighbours, and each other's nearest (0).
    # D is far from everyone: |DB| = |DC| = hypot(6.5, 7.5) = sqrt(98.5),
    # |DA| = hypot(7.5, 7.5) = sqrt(112.5).
    p = traj([(0.25, 0.25), (1.25, 0.25), (7.75, 7.75), (1.25, 0.25)])
    m = compute_metrics(p)
    # Neighbours: A {B, C} = 2, B {A, C} = 2, C {A, B} = 2, D {} = 0 -> 6 / 4 = 1.5.
    assert m[0, C["local_density"]] == 1.5
    # Nearest: A 1.0, B 0, C 0, D sqrt(98.5) -> (1 + sqrt(98.5)) / 4.
    assert m[0, C["nn_distance"]] == pytest.approx((1.0 + math.sqrt(98.5)) / 4, rel=1e-12)
    # com = ((0.25+1.25+7.75+1.25)/4, (0.25*3+7.75)/4) = (2.625, 2.125).
    assert m[0, C["com_x"]] == pytest.approx(2.625, abs=1e-12)
    assert m[0, C["com_y"]] == pytest.approx(2.125, abs=1e-12)


def test_sensing_boundary_inclusive_and_just_outside():
    # Two agents exactly 1.0 apart: each has 1 neighbour -> (1 + 1) / 2 = 1.
    inside = traj([(2.0, 2.0), (3.0, 2.0)])
    assert compute_metrics(inside)[0, C["local_density"]] == 1.0
    # 1.0000001 apart: no neighbours.
    outside = traj([(2.0, 2.0), (3.0000001, 2.0)])
    assert compute_metrics(outside)[0, C["local_density"]] == 0.0
    # A diagonal pair on the boundary: 3-4-5 triangle with sensing distance 5.
    diagonal = traj([(0.0, 0.0), (3.0, 4.0)])
    assert compute_metrics(diagonal, sensing_distance=5.0)[0, C["local_density"]] == 1.0
    assert compute_metrics(diagonal, sensing_distance=4.999999)[0, C["local_density"]] == 0.0
    # nn distance of a pair is their distance: (5 + 5) / 2.
    assert compute_metrics(diagonal)[0, C["nn_distance"]] == pytest.approx(5.0, abs=1e-12)


def test_beta_index_threshold_is_strict():
    # Frame 0: a 3-4-5 triangle, pair distances 3, 4, 5 -> d̄₀ = (3+4+5)/3 = 4.
    # Frame 0: only the pair at 3 is < 4 (4 is not: strict) -> 1 / 3 agents.
    # Frame 1: on a line 0, 4, 8: distances 4, 8, 4 -> none < 4 -> 0.
    # Frame 2: on a line 0, 3.5, 7: distances 3.5, 7, 3.5 -> two pairs -> 2/3.
    p = traj(
        [(0.0, 0.0), (3.0, 0.0), (0.0, 4.0)],
        [(0.0, 0.0), (4.0, 0.0), (8.0, 0.0)],
        [(0.0, 0.0), (3.5, 0.0), (7.0, 0.0)],
    )
    m = compute_metrics(p)
    assert m[:, C["beta_index"]].tolist() == pytest.approx([1 / 3, 0.0, 2 / 3], abs=1e-12)


def test_beta_index_of_two_agents_at_frame_zero_is_zero():
    # With two agents, d̄₀ is their own distance d, and d < d is false, whatever rounding
    # sqrt(d)**2 would do: the threshold is compared exactly.
    rng = np.random.default_rng(7)
    p = rng.uniform(0.25, 7.75, size=(200, 1, 2, 2))
    assert np.all(compute_metrics(p)[:, 0, C["beta_index"]] == 0.0)


def test_beta_index_all_start_coincident():
    # d̄₀ = 0: no distance is < 0, ever.
    p = traj([(1.0, 1.0), (1.0, 1.0), (1.0, 1.0)], [(1.0, 1.0), (2.0, 1.0), (3.0, 1.0)])
    assert compute_metrics(p)[:, C["beta_index"]].tolist() == [0.0, 0.0]


def test_single_agent():
    # One agent: no one else to be near -> nn_distance = local_density = beta = 0;
    # com is the agent, so max_radius = mode_index = 0.
    p = traj([(1.0, 2.0)], [(4.0, 6.0)], [(4.0, 7.0)])
    m = compute_metrics(p)
    assert m[:, C["com_x"]].tolist() == [1.0, 4.0, 4.0]
    assert m[:, C["com_y"]].tolist() == [2.0, 6.0, 7.0]
    assert m[:, C["max_shift"]].tolist() == [0.0, 5.0, 1.0]
    # path from (1, 2): 0, |(3, 4)| = 5, |(3, 5)| = sqrt(34).
    assert m[:, C["longest_path"]].tolist() == pytest.approx([0.0, 5.0, math.sqrt(34)])
    for name in ("mode_index", "max_radius", "local_density", "nn_distance", "beta_index"):
        assert m[:, C[name]].tolist() == [0.0, 0.0, 0.0], name


def test_padding_frames_do_not_leak():
    # 1..17 frames (the kernel pads frames to a multiple of 8): the last frame's metrics
    # do not depend on how many frames follow in the padding.
    rng = np.random.default_rng(3)
    p = rng.uniform(0.25, 7.75, size=(17, 5, 2))
    full = compute_metrics(p)
    for frames in range(1, 17):
        np.testing.assert_array_equal(compute_metrics(p[:frames]), full[:frames])
