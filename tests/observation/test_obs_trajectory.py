"""Trajectory validation, clean and resample (SPEC §6)."""

import dataclasses
import math

import numpy as np
import pytest

from swarmrules.errors import InputError
from swarmrules.observation import Trajectory, clean, resample


def make(frames=5, agents=3, dt=1.0, arena=(8.0, 8.0), **kw):
    pos = np.arange(frames * agents * 2, dtype=float).reshape(frames, agents, 2) / 10
    return Trajectory(positions=pos, dt=dt, arena=arena, **kw)


# ----------------------------------------------------------------------------- dataclass


def test_properties():
    t = make(frames=11, agents=4, dt=0.5)
    assert (t.frames, t.agents) == (11, 4)
    assert t.duration == 5.0
    np.testing.assert_allclose(t.times, np.arange(11) * 0.5)
    assert t.positions.dtype == np.float64
    assert not t.has_missing
    assert t.meta == {}
    assert t.tree is None and t.seed is None and t.scale is None


def test_positions_are_a_read_only_copy():
    pos = np.zeros((3, 2, 2))
    t = Trajectory(positions=pos, dt=1.0, arena=(1.0, 1.0))
    pos[0, 0, 0] = 5.0
    assert t.positions[0, 0, 0] == 0.0
    with pytest.raises(ValueError):
        t.positions[0, 0, 0] = 1.0


def test_ints_are_converted_and_arena_normalised():
    t = Trajectory(positions=np.zeros((2, 1, 2), dtype=int), dt=1, arena=[3, 4], seed=np.int64(7))
    assert t.positions.dtype == np.float64
    assert t.arena == (3.0, 4.0) and isinstance(t.arena[0], float)
    assert t.seed == 7 and type(t.seed) is int
    assert isinstance(t.dt, float)


def test_equality_and_repr():
    a = make(tree="sequence(A, B)", seed=3)
    b = make(tree="sequence(A, B)", seed=3)
    assert a == b
    assert a != dataclasses.replace(a, seed=4)
    assert "frames=5" in repr(a) and "seed=3" in repr(a)


@pytest.mark.parametrize(
    ("positions", "message"),
    [
        (np.zeros((5, 3)), r"positions must have shape \(frames, agents, 2\), got \(5, 3\)"),
        (np.zeros((5, 3, 3)), r"got \(5, 3, 3\)"),
        (np.zeros((1, 3, 2)), "at least 2 frames, got 1"),
        (np.zeros((0, 3, 2)), "at least 2 frames, got 0"),
        (np.zeros((4, 0, 2)), "at least 1 agent"),
        (np.full((2, 1, 2), np.inf), "infinity"),
        (np.array([[["a", "b"]], [["c", "d"]]]), "must be numbers"),
        (np.ones((2, 1, 2), dtype=complex), "must be numbers"),
    ],
)
def test_bad_positions(positions, message):
    with pytest.raises(InputError, match=message):
        Trajectory(positions=positions, dt=1.0, arena=(8.0, 8.0))


@pytest.mark.parametrize("dt", [0.0, -1.0, math.nan, math.inf, "1", True, None])
def test_bad_dt(dt):
    with pytest.raises(InputError, match="dt"):
        make(dt=dt)


@pytest.mark.parametrize(
    "arena", [(0.0, 8.0), (8.0, -1.0), (math.inf, 8.0), (math.nan, 1.0), (8.0,), (1, 2, 3), "ab"]
)
def test_bad_arena(arena):
    with pytest.raises(InputError, match="arena"):
        make(arena=arena)


def test_absurd_arena():
    with pytest.raises(InputError, match="up to 1e\\+09"):
        make(arena=(1e10, 1e10))


def test_square_arena_from_one_number():
    assert make(arena=5).arena == (5.0, 5.0)


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"seed": -1}, "seed"),
        ({"seed": 1.5}, "seed"),
        ({"seed": 2**64}, "seed"),
        ({"scale": 0.0}, "scale"),
        ({"scale": -3.0}, "scale"),
        ({"scale": math.inf}, "scale"),
        ({"scale": 1e12}, "scale"),
        ({"tree": 3}, "tree"),
        ({"meta": "x"}, "meta"),
    ],
)
def test_bad_optional_fields(kw, message):
    with pytest.raises(InputError, match=message):
        make(**kw)


def test_replace_revalidates():
    with pytest.raises(InputError):
        dataclasses.replace(make(), dt=-1.0)


# ----------------------------------------------------------------------------- clean


def test_clean_nothing_missing_returns_same_object():
    t = make()
    out, warnings = clean(t)
    assert out is t and warnings == []


def test_clean_drops_never_found_and_reports_counts():
    pos = np.ones((4, 10, 2))
    pos[:, [3, 7], :] = np.nan
    t = Trajectory(positions=pos, dt=1.0, arena=(8.0, 8.0), meta={"ids": list("abcdefghij")})
    out, warnings = clean(t)
    assert out.agents == 8
    assert warnings == ["dropped 2 of 10 agents never detected"]
    assert not out.has_missing
    assert out.meta["ids"] == list("abcefgij")
    assert out.meta["clean"]["dropped_agents"] == [3, 7]


def test_clean_drops_rare_agents():
    pos = np.ones((10, 3, 2))
    pos[:6, 1, :] = np.nan  # present in 4 of 10 frames
    pos[:5, 2, :] = np.nan  # present in exactly 5 of 10: kept
    out, warnings = clean(Trajectory(positions=pos, dt=1.0, arena=(8.0, 8.0)))
    assert out.agents == 2
    assert warnings[0] == "dropped 1 of 3 agents present in fewer than 50% of frames"
    assert warnings[1] == "filled 5 missing positions in 1 agent (longest gap 5 frames)"


def test_clean_interpolates_interior_and_holds_ends():
    x = np.array([np.nan, 1.0, np.nan, np.nan, 4.0, 10.0, np.nan])
    y = np.array([np.nan, 2.0, np.nan, np.nan, 8.0, 0.0, np.nan])
    other = np.zeros((7, 2))
    pos = np.stack([np.stack([x, y], axis=1), other], axis=1)
    # detected in 3 of 7 frames: below the default 50%, so lower the bar
    out, warnings = clean(Trajectory(positions=pos, dt=1.0, arena=(20.0, 20.0)), min_presence=0.4)
    np.testing.assert_allclose(out.positions[:, 0, 0], [1, 1, 2, 3, 4, 10, 10])
    np.testing.assert_allclose(out.positions[:, 0, 1], [2, 2, 4, 6, 8, 0, 0])
    np.testing.assert_array_equal(out.positions[:, 1], other)
    assert warnings == ["filled 4 missing positions in 1 agent (longest gap 2 frames)"]
    assert out.meta["clean"]["filled_positions"] == 4


def test_clean_half_missing_coordinate_counts_as_missing():
    pos = np.array([[[0.0, 0.0]], [[1.0, np.nan]], [[2.0, 2.0]]])
    out, warnings = clean(Trajectory(positions=pos, dt=1.0, arena=(8.0, 8.0)))
    np.testing.assert_allclose(out.positions[1, 0], [1.0, 1.0])
    assert "filled 1 missing position in 1 agent (longest gap 1 frame)" in warnings


def test_clean_counts_all_gaps():
    pos = np.ones((20, 4, 2))
    pos[2:8, 0] = np.nan  # 6
    pos[[1, 3, 5], 1] = np.nan  # 3
    pos[15:20, 2] = np.nan  # 5 trailing
    out, warnings = clean(Trajectory(positions=pos, dt=1.0, arena=(8.0, 8.0)))
    assert warnings == ["filled 14 missing positions in 3 agents (longest gap 6 frames)"]


def test_clean_no_agent_left():
    pos = np.ones((10, 2, 2))
    pos[:8] = np.nan
    with pytest.raises(InputError, match="no agent is present in at least 50% of frames"):
        clean(Trajectory(positions=pos, dt=1.0, arena=(8.0, 8.0)))
    with pytest.raises(InputError, match="at least 90% of frames"):
        clean(Trajectory(positions=pos, dt=1.0, arena=(8.0, 8.0)), min_presence=0.9)
    out, _ = clean(Trajectory(positions=pos, dt=1.0, arena=(8.0, 8.0)), min_presence=0.2)
    assert out.agents == 2


def test_clean_nothing_ever_detected():
    pos = np.full((3, 2, 2), np.nan)
    with pytest.raises(InputError, match="no agent is ever detected"):
        clean(Trajectory(positions=pos, dt=1.0, arena=(8.0, 8.0)))


@pytest.mark.parametrize("mp", [-0.1, 1.5, math.nan, "half"])
def test_clean_bad_min_presence(mp):
    with pytest.raises(InputError, match="min_presence"):
        clean(make(), min_presence=mp)


# ----------------------------------------------------------------------------- resample


def test_resample_same_tick_unchanged():
    t = make(dt=1.0)
    assert resample(t, 1.0) is t
    assert resample(t, 1.0 + 1e-12) is t


def test_resample_picks_exact_frames():
    rng = np.random.default_rng(0)
    pos = rng.uniform(0, 8, size=(41, 3, 2))
    t = Trajectory(positions=pos, dt=0.25, arena=(8.0, 8.0), seed=5)
    out = resample(t, 1.0)
    assert out.dt == 1.0 and out.frames == 11
    np.testing.assert_array_equal(out.positions, pos[::4])
    assert out.seed == 5 and out.meta["resampled_from_dt"] == 0.25


def test_resample_exact_with_awkward_floats():
    pos = np.random.default_rng(1).uniform(0, 8, size=(31, 2, 2))
    out = resample(Trajectory(positions=pos, dt=0.1, arena=(8.0, 8.0)), 0.3)
    assert out.frames == 11
    np.testing.assert_array_equal(out.positions, pos[::3])


def test_resample_interpolates_in_time():
    # dt = 0.4 s, frames at t = 0, 0.4, ..., 2.0; x = 10 t^2 is not linear, so the
    # interpolation is visible. Ticks at t = 0, 1, 2 -> frame indices 0, 2.5, 5.
    t = np.arange(6) * 0.4
    x = 10 * t**2  # 0, 1.6, 6.4, 14.4, 25.6, 40
    y = -x
    pos = np.stack([x, y], axis=1)[:, None, :]
    out = resample(Trajectory(positions=pos, dt=0.4, arena=(50.0, 50.0)), 1.0)
    assert out.frames == 3
    # t = 1: halfway between frame 2 (6.4) and frame 3 (14.4) -> 10.4
    np.testing.assert_allclose(out.positions[:, 0, 0], [0.0, 10.4, 40.0])
    np.testing.assert_allclose(out.positions[:, 0, 1], [0.0, -10.4, -40.0])


def test_resample_drops_tail_shorter_than_tick():
    pos = np.arange(7, dtype=float)[:, None, None] * np.ones((1, 1, 2))
    out = resample(Trajectory(positions=pos, dt=0.5, arena=(8.0, 8.0)), 1.0)
    # duration 3 s -> ticks 0, 1, 2, 3
    np.testing.assert_array_equal(out.positions[:, 0, 0], [0, 2, 4, 6])
    out = resample(Trajectory(positions=pos[:6], dt=0.5, arena=(8.0, 8.0)), 1.0)
    # duration 2.5 s -> ticks 0, 1, 2
    np.testing.assert_array_equal(out.positions[:, 0, 0], [0, 2, 4])


def test_resample_slower_than_tick_is_an_error():
    with pytest.raises(InputError, match="slower than the model tick of 1 s; use a tick of at"):
        resample(make(dt=2.0), 1.0)


def test_resample_too_short():
    with pytest.raises(InputError, match="less than one model tick"):
        resample(make(frames=2, dt=0.5), 1.0)


@pytest.mark.parametrize("tick", [0.0, -1.0, math.inf, math.nan, "1"])
def test_resample_bad_tick(tick):
    with pytest.raises(InputError, match="tick"):
        resample(make(), tick)
