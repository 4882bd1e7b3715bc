"""Degraded videos still track, within the tolerances stated here (metres)."""

import numpy as np
import pytest

from swarmrules.video import RenderOptions, render_video, track_video
from swarmrules.video.evaluate import score_tracking, video_truth

CM = 0.01

# degradation -> (mean error, 95th percentile error) allowed
CASES = {
    "noise": (dict(noise=12.0), 0.3 * CM, 1.0 * CM),
    "blur": (dict(blur=2.5), 0.3 * CM, 1.0 * CM),
    "jpeg": (dict(quality=20), 0.3 * CM, 1.0 * CM),
    "lighting": (dict(lighting=0.6), 0.3 * CM, 1.0 * CM),
    "low resolution": (dict(downscale=3), 0.6 * CM, 1.5 * CM),
    "all at once": (
        dict(noise=8.0, blur=1.5, quality=35, lighting=0.4, downscale=2, margin=16),
        0.6 * CM,
        1.5 * CM,
    ),
}


@pytest.mark.parametrize("case", list(CASES))
def test_degraded_video_tracks(tmp_path, spread_swarm, case):
    opts, mean_tol, p95_tol = CASES[case]
    path = tmp_path / "degraded.mp4"
    render_video(spread_swarm, path, RenderOptions(seed=5, **opts))
    result = track_video(path)
    assert result.model.count == 20
    truth = video_truth(spread_swarm, 10.0)
    score = score_tracking(truth, result.trajectory.positions, 0.25)
    assert score.errors.mean() < mean_tol
    assert np.percentile(score.errors, 95) < p95_tol
    assert score.switches == 0
    assert score.frames_all_found == truth.shape[0]
