"""Agents passing over one another: crossing events, and identities swapped back."""

import dataclasses

import numpy as np
import pytest

from swarmrules.config import SimConfig
from swarmrules.synthetic import observe
from swarmrules.trees import parse_tree
from swarmrules.video import render_video, track_video
from swarmrules.video.evaluate import score_tracking, video_truth
from swarmrules.video.link import crossing_events, resolve_crossings


def test_crossing_events_join_consecutive_frames_that_share_an_identity():
    tangles = [
        (3, np.array([0, 1])),
        (4, np.array([1, 0])),
        (5, np.array([1, 2])),  # 2 joins through 1
        (9, np.array([0, 1])),  # a frame apart: a new crossing
        (9, np.array([4, 5])),
        (10, np.array([5, 3])),
    ]
    events = [(a, b, ids.tolist()) for a, b, ids in crossing_events(tangles)]
    assert events == [(3, 5, [0, 1, 2]), (9, 9, [0, 1]), (9, 10, [3, 4, 5])]


def test_crossing_events_merge_two_running_crossings():
    tangles = [(1, np.array([0, 1])), (1, np.array([2, 3])), (2, np.array([1, 2]))]
    [(a, b, ids)] = crossing_events(tangles)
    assert (a, b, ids.tolist()) == (1, 2, [0, 1, 2, 3])


def _passing(frames=21, meet=10):
    """Two agents on straight lines that pass over each other at frame ``meet``."""
    t = np.arange(frames)[:, None]
    a = np.hstack([10.0 + 2 * t, np.full_like(t, 50.0)])
    b = np.hstack([50.0 - 2 * t, np.full_like(t, 51.0)])
    return np.stack([a, b], axis=1).astype(np.float64)


def test_a_bounce_after_a_crossing_is_swapped_back():
    truth = _passing()
    seen = truth.copy()
    seen[11:] = seen[11:, ::-1]  # the linker swapped them as they parted
    tangles = [(f, np.array([0, 1])) for f in range(8, 13)]
    fixed, (events, changed) = resolve_crossings(seen, tangles)
    assert (events, changed) == (1, 1)
    np.testing.assert_array_equal(fixed[13:], truth[13:])
    np.testing.assert_array_equal(fixed[:8], truth[:8])
    # inside the crossing each identity keeps to its own straight path
    assert (np.abs(fixed[8:13, 0, 0] - truth[8:13, 0, 0]) <= 1.0).all()


def test_a_clean_crossing_is_left_alone():
    truth = _passing()
    tangles = [(f, np.array([0, 1])) for f in range(8, 13)]
    fixed, (events, changed) = resolve_crossings(truth, tangles)
    assert (events, changed) == (1, 0)
    np.testing.assert_array_equal(fixed, truth)


@pytest.mark.parametrize("frames", [(0, 3), (18, 20)])
def test_a_crossing_without_two_clear_frames_either_side_is_left_alone(frames):
    seen = _passing()
    seen[frames[1] :] = seen[frames[1] :, ::-1]
    tangles = [(f, np.array([0, 1])) for f in range(*frames)]
    fixed, (_, changed) = resolve_crossings(seen, tangles)
    assert changed == 0 and np.array_equal(fixed, seen)


def test_rendered_agents_passing_through_each_other_keep_their_identities(tmp_path):
    # 8 ticks of a simulated swarm in which two agents pass through each other between
    # ticks 51 and 52, right after turning (1 m per tick, 0.5 m bodies): without the
    # crossings resolved the tracker swaps them there (measured: 2 switches)
    swarm = observe(parse_tree("C R S"), SimConfig(), 18)
    traj = dataclasses.replace(swarm, positions=swarm.positions[48:57])
    video = tmp_path / "cross.mp4"
    render_video(traj, video)
    result = track_video(video)
    score = score_tracking(video_truth(traj, 10.0), result.trajectory.positions, 0.25)
    assert result.summary["crossings_swapped"] >= 1
    assert score.switches == 0
