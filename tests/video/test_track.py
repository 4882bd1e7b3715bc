"""Render then track: positions, identities, calibration, polarity, static agents, gaps."""

import dataclasses

import numpy as np
import pytest

from swarmrules.observation import Trajectory
from swarmrules.video import RenderOptions, TrackOptions, render_video, track_video
from swarmrules.video.evaluate import align_identities, score_tracking
from swarmrules.video.evaluate import video_truth as truth_at_frames
from swarmrules.video.videoio import sidecar_path

CM = 0.01


def nearest_neighbour(truth: np.ndarray) -> np.ndarray:
    """(frames, agents) centre distance to the nearest other agent."""
    d = np.linalg.norm(truth[:, :, None] - truth[:, None], axis=3)
    d[:, np.arange(truth.shape[1]), np.arange(truth.shape[1])] = np.inf
    return d.min(axis=2)


@pytest.fixture(scope="module")
def clean(tmp_path_factory, spread_swarm):
    path = tmp_path_factory.mktemp("clean") / "swarm.mp4"
    info = render_video(spread_swarm, path)
    return spread_swarm, track_video(path), info


def test_clean_video_within_one_centimetre(clean):
    traj, result, info = clean
    truth = truth_at_frames(traj, info["fps"])
    tracked = result.trajectory.positions
    assert tracked.shape == truth.shape and result.trajectory.dt == pytest.approx(0.1)
    score = score_tracking(truth, tracked, 0.25)
    assert score.frames_all_found == truth.shape[0]
    assert score.errors.mean() < 0.3 * CM
    assert np.percentile(score.errors, 99) < 1.0 * CM
    # Agents that do not overlap their neighbours are all within 1 cm. (Linear
    # interpolation between ticks lets discs overlap mid-tick, which biases the split.)
    apart = nearest_neighbour(truth) >= 2 * 0.25
    err = np.linalg.norm(align_identities(truth, tracked) - truth, axis=2)
    assert err[apart].max() < 1.0 * CM


def test_clean_video_keeps_identities(clean):
    traj, result, info = clean
    truth = truth_at_frames(traj, info["fps"])
    score = score_tracking(truth, result.trajectory.positions, 0.25)
    assert score.switches == 0
    # identities fixed in the first frame are the right agents to the end
    err = np.linalg.norm(align_identities(truth, result.trajectory.positions) - truth, axis=2)
    assert err.max() < 0.1


def test_summary_and_file_metadata(clean):
    traj, result, _ = clean
    s = result.summary
    assert s["frames"] == 201 and s["agents"] == 20 and s["frames_all_detected"] == 201
    assert s["gaps_filled"] == 0 and s["polarity"] == "dark"
    assert result.trajectory.scale == 64.0 and result.trajectory.arena == (8.0, 8.0)
    assert result.trajectory.tree == traj.tree  # carried over from the render's sidecar


def test_arena_found_without_calibration_file(tmp_path, spread_swarm):
    path = tmp_path / "margin.mp4"
    render_video(spread_swarm, path, RenderOptions(margin=30))
    sidecar_path(path).unlink()
    result = track_video(path, TrackOptions(arena=(8.0, 8.0)))
    assert result.trajectory.scale == pytest.approx(64.0, rel=0.005)
    truth = truth_at_frames(spread_swarm, 10.0)
    score = score_tracking(truth, result.trajectory.positions, 0.25)
    assert np.percentile(score.errors, 95) < 1.0 * CM and score.switches == 0


def test_tick_resamples(clean, tmp_path, spread_swarm):
    path = tmp_path / "t.mp4"
    render_video(spread_swarm, path)
    result = track_video(path, TrackOptions(tick=1.0))
    assert result.trajectory.frames == spread_swarm.frames and result.trajectory.dt == 1.0
    aligned = align_identities(spread_swarm.positions, result.trajectory.positions)
    err = np.linalg.norm(aligned - spread_swarm.positions, axis=2)
    assert np.percentile(err, 95) < 1.0 * CM


def test_light_agents_on_dark_floor(tmp_path, spread_swarm):
    path = tmp_path / "light.mp4"
    render_video(spread_swarm, path, RenderOptions(light_agents=True, margin=8))
    result = track_video(path)
    assert result.model.polarity == "light"
    truth = truth_at_frames(spread_swarm, 10.0)
    score = score_tracking(truth, result.trajectory.positions, 0.25)
    assert np.percentile(score.errors, 95) < 1.0 * CM and score.switches == 0


def test_agents_that_never_leave_a_corner(tmp_path, sim):
    """North-east drift piles the swarm into a corner for most of the video, so the
    median background holds the pile; the tracker must still find all 20 agents."""
    traj = sim("NE NE R", ticks=30)
    path = tmp_path / "pile.mp4"
    render_video(traj, path)
    result = track_video(path)
    assert result.model.static_regions >= 1 and result.model.count == 20
    score = score_tracking(truth_at_frames(traj, 10.0), result.trajectory.positions, 0.25)
    assert score.frames_all_found >= 0.98 * score.found.shape[0]
    assert np.percentile(score.errors, 95) < 2.0 * CM


def test_plain_median_loses_the_pile(tmp_path, sim):
    traj = sim("NE NE R", ticks=30)
    path = tmp_path / "pile.mp4"
    render_video(traj, path)
    result = track_video(path, TrackOptions(background="median", count=20))
    assert result.model.static_regions == 0
    assert result.summary["frames_all_detected"] < result.summary["frames"] // 2


def test_missed_frame_is_bridged(tmp_path, spread_swarm):
    """Agent 4 is absent from exactly one frame; its position there is interpolated."""
    fine = dataclasses.replace(spread_swarm, positions=truth_at_frames(spread_swarm, 10.0), dt=0.1)
    pos = np.array(fine.positions)
    pos[57, 4] = np.nan
    gappy = Trajectory(positions=pos, dt=0.1, arena=fine.arena)
    path = tmp_path / "gap.mp4"
    render_video(gappy, path, RenderOptions(fps=10.0))
    result = track_video(path, TrackOptions(count=20))
    assert not result.detected.all(axis=1)[57] and result.detected.all(axis=1).sum() == 200
    assert result.summary["gaps_filled"] == 1 and result.summary["positions_filled"] == 1
    tracked = result.trajectory.positions
    assert not np.isnan(tracked).any()
    expected = 0.5 * (fine.positions[56, 4] + fine.positions[58, 4])
    agent = np.argmin(np.linalg.norm(tracked[56] - fine.positions[56, 4], axis=1))
    assert np.linalg.norm(tracked[57, agent] - expected) < 1.0 * CM


def test_long_gaps_stay_missing(tmp_path, spread_swarm):
    fine = truth_at_frames(spread_swarm, 10.0)
    pos = np.array(fine)
    pos[40:70, 2] = np.nan  # 30 frames: longer than the default 10
    path = tmp_path / "long.mp4"
    render_video(Trajectory(positions=pos, dt=0.1, arena=(8.0, 8.0)), path, RenderOptions(fps=10))
    result = track_video(path, TrackOptions(count=20))
    assert result.summary["positions_missing"] == 30
    bridged = track_video(path, TrackOptions(count=20, max_gap=40))
    assert bridged.summary["positions_missing"] == 0 and bridged.summary["gaps_filled"] == 1
