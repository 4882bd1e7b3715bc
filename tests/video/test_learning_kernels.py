"""Kernels of the count-learnt segmentation, the identities and the headings, on
hand-made inputs."""

import math

import numpy as np
import pytest

from swarmrules.errors import InputError
from swarmrules.observation import Trajectory, read_trajectory, resample, write_trajectory
from swarmrules.video import background as bgm
from swarmrules.video.identity import find_fragments, headings
from swarmrules.video.learn import clean_frames
from swarmrules.video.preview import check_preview_path, uncertain


def test_clean_frames_read_whole_agents_only():
    frames = [
        np.array([100.0, 98, 103, 5]),  # three apart and a speck: clean
        np.array([200.0, 101]),  # a touching pair and one: clean
        np.array([100.0, 99, 60, 45]),  # one cut in two: 0.6 + 0.45 is not whole
        np.array([100.0, 99, 101, 30]),  # a piece of 0.3 agents: not clean
    ]
    clean, area = clean_frames(frames, 3)
    assert clean.tolist() == [True, True, False, False]
    assert area == pytest.approx(np.median([100, 98, 103, 101]))


def test_exposure_drift_is_not_noise():
    rng = np.random.default_rng(0)
    bg = np.full((256, 256), 120, dtype=np.uint8)
    drift = np.array([-6, 0, 4, 9, 2, -3, 7, 1])
    frames = bg[None] + drift[:, None, None] + rng.normal(0, 1.5, (8, 256, 256))
    frames = np.clip(np.rint(frames), 0, 255).astype(np.uint8)
    assert bgm.frame_offsets(frames, bg).tolist() == drift.tolist()
    assert bgm.noise_sigma(frames, bg) == pytest.approx(1.5, abs=0.25)


@pytest.mark.parametrize("polarity", ["dark", "light"])
def test_differences_threshold_as_the_float_arrays(polarity):
    """The table-driven masks equal cv2.compare on the float64 differences, pixel for
    pixel, at every threshold, with drifts that push some levels past 0 and 255."""
    import cv2

    rng = np.random.default_rng(3)
    bg = rng.integers(0, 256, (40, 50)).astype(np.uint8)
    bg[0, :4] = [0, 1, 254, 255]
    frames = rng.integers(0, 256, (4, 40, 50)).astype(np.uint8)
    drift = np.array([0.0, -40.0, 37.0, 300.0])
    diff = bgm.Differences(frames, bg, polarity, drift)
    scale = bgm.reference_level(bg) / np.maximum(bg.astype(np.float32), 1.0)
    floats = bgm.agent_difference(frames, bg, polarity) - drift[:, None, None] * scale
    for t in (-500.0, -3.5, 0.0, 8.0, 30.25, 200.0, 1e4):
        want = [cv2.compare(d, t, cv2.CMP_GT) for d in floats]
        got = diff.masks(t)
        assert all(np.array_equal(w, g) for w, g in zip(want, got, strict=True)), t


def test_drift_moves_the_trigger():
    trigger = np.full((2, 2), 100, dtype=np.uint8)
    frame = np.array([[97, 103], [100, 110]], dtype=np.uint8)
    assert (bgm.agent_mask(frame, trigger, "dark") > 0).tolist() == [[True, False], [False, False]]
    brighter = bgm.agent_mask(frame, trigger, "dark", 5) > 0  # exposure up by 5 levels
    assert brighter.tolist() == [[True, True], [True, False]]


def test_fragments_end_at_crossings_and_jumps():
    lone = np.array([[1, 1], [1, 0], [1, 0], [1, 1], [1, 1]], dtype=bool)
    jumped = np.zeros_like(lone)
    jumped[3, 0] = True  # track 0 re-acquired at frame 3
    spans = [(f.track, f.start, f.stop) for f in find_fragments(lone, jumped)]
    assert sorted(spans) == [(0, 0, 3), (0, 3, 5), (1, 0, 1), (1, 3, 5)]


def test_heading_points_where_the_agent_swims():
    # moving in +x, body axis given pointing backwards: flipped; then it stops, so the
    # slow frames keep the end nearer the previous heading
    pos = np.zeros((6, 1, 2))
    pos[:3, 0, 0] = [0.0, 2.0, 4.0]
    pos[3:, 0, 0] = 4.0
    axis = np.full((6, 1), math.pi)
    out = headings(axis, pos, 0.5)
    assert np.allclose(np.cos(out[:, 0]), 1.0)


def test_headings_round_trip_and_resample(tmp_path):
    pos = np.zeros((5, 2, 2)) + 0.5
    head = np.array([[0.0, np.nan], [0.1, 1.0], [0.2, 1.0], [0.3, 1.0], [0.4, 1.0]])
    traj = Trajectory(positions=pos, dt=0.1, arena=(1.0, 1.0), headings=head)
    back = read_trajectory(write_trajectory(traj, tmp_path / "h.npz"))
    assert np.array_equal(back.headings, head, equal_nan=True)
    half = resample(traj, 0.2)
    assert np.allclose(half.headings[:, 0], [0.0, 0.2, 0.4])
    with pytest.raises(InputError, match="headings must have shape"):
        Trajectory(positions=pos, dt=0.1, arena=(1.0, 1.0), headings=head[:4])


def test_uncertain_marks_crossings_and_weak_fragments():
    from swarmrules.video.identity import Fragment

    frags = [Fragment(0, 0, 3, identity=1, confidence=0.99), Fragment(1, 0, 2, 0, 0.5)]
    out = uncertain(4, 2, frags)
    assert out[:, 1].tolist() == [False, False, False, True]  # frame 3: no fragment
    assert out[:, 0].tolist() == [True, True, True, True]  # weak, then none
    assert not uncertain(4, 2, None).any()


def test_preview_path_checked_first(tmp_path):
    assert check_preview_path(tmp_path / "p.mp4").suffix == ".mp4"
    assert check_preview_path(tmp_path / "pngs") == tmp_path / "pngs"
    with pytest.raises(InputError, match="give a video"):
        check_preview_path(tmp_path / "p.gif")
    with pytest.raises(InputError, match="does not exist"):
        check_preview_path(tmp_path / "missing" / "p.mp4")
