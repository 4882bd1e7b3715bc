"""Real footage: idtracker.ai's test_B.avi (8 zebrafish) scored against idtracker.ai's own
trajectories of it. The clip and the trajectories come from the idtrackerai and
trajectorytools wheels, fetched from the package registry into a cache; the test skips
only when the registry cannot be reached."""

import numpy as np
import pytest

from swarmrules.video import TrackOptions, track_video
from swarmrules.video.evaluate import identity_accuracy, score_reference
from swarmrules.video.reference_data import fetch_member, reference_trajectories

FRAMES = 150  # the first 150 of 508 frames: about 10 s of tracking on 2 cores


@pytest.fixture(scope="module")
def test_b():
    try:
        video = fetch_member("test_B.avi")
        reference, body = reference_trajectories()
    except OSError as exc:
        pytest.skip(f"package registry unreachable: {exc}")
    return video, reference, body


def test_identity_accuracy_by_hand():
    """idtracker.ai's definition on a hand-made case: one global map, then the share of
    (frame, fish) pairs with a reference position carrying the mapped identity."""
    ref = np.array([[[0.0, 0], [10, 0]], [[0, 0], [10, 0]], [[0, 0], [np.nan, np.nan]]])
    # tracked identity 1 follows fish 0 throughout; identity 0 follows fish 1 but is lost
    tracked = np.array([[[10.0, 0], [0, 0]], [[50, 0], [0, 0]], [[9, 9], [0, 1]]])
    # map 1->0 and 0->1: fish 0 right 3 of 3 times, fish 1 right 1 of 2: 4 of 5 pairs
    assert identity_accuracy(ref, tracked, 2.0) == pytest.approx(4 / 5)


def test_count_only_tracks_real_zebrafish_like_idtracker(test_b):
    video, reference, body = test_b
    result = track_video(video, TrackOptions(count=8, scale=1000.0, max_frames=FRAMES))
    tracked = result.calibration.to_pixels(result.trajectory.positions)
    assert tracked.shape == (FRAMES, 8, 2)
    score = score_reference(reference[:FRAMES], tracked, 0.5 * body)
    assert score["all_within"] >= 0.97, score
    assert score["identity_accuracy"] >= 0.95, score
    assert score["median_error"] <= 2.0, score
    # the body learnt from the count, not from specks: idtracker.ai measures 58 px
    assert 40.0 <= result.model.body_length <= 70.0
    assert result.summary["identity_model"] == "appearance"
    heads = result.trajectory.headings
    assert heads.shape == (FRAMES, 8) and np.isfinite(heads).mean() > 0.8
