"""Real-looking footage: 8 elongated dark animals in an off-centre tank with a bright
object, compression artefacts and touching pairs. Every animal must be found in at least
95% of the frames (by the raw detections, before any gap is bridged)."""

import numpy as np
import pytest

from swarmrules.video import TrackOptions, track_video
from swarmrules.video.evaluate import score_tracking
from swarmrules.video.synthetic_footage import LENGTH, TANK, TANK_M, make_footage


@pytest.fixture(scope="module")
def footage(tmp_path_factory):
    return make_footage(tmp_path_factory.mktemp("footage") / "fish.mp4", seed=0, frames=250)


def check_found(foot, result):
    # found: a detection within half a body length of the animal's true centre
    score = score_tracking(foot.positions, result.pixels, LENGTH)
    assert score.found_fraction().min() >= 0.95, score.found_fraction()
    return score


def test_footage_has_the_hard_parts(footage):
    assert footage.positions.shape == (250, 8, 2)
    assert len(footage.touching) >= 3
    for f0, _, i, j in footage.touching:  # the pair really touches
        assert np.linalg.norm(footage.positions[f0, i] - footage.positions[f0, j]) < 12


def test_footage_tracked_with_the_arena_size(footage):
    result = track_video(footage.path, TrackOptions(arena=TANK_M))
    assert result.model.count == 8 and result.model.polarity == "dark"
    assert result.calibration.scale == pytest.approx(800.0, rel=0.01)
    score = check_found(footage, result)
    # touching pairs are split: both animals of each pair are found while they touch
    for f0, f1, i, j in footage.touching:
        assert score.found[f0 : f1 + 1, [i, j]].mean() >= 0.9
    assert np.median(score.errors) < 1.0  # pixels


def test_footage_with_the_readme_options(cli, footage, tmp_path):
    x, y, w, h = TANK
    out = tmp_path / "fish.npz"
    code, stdout, err = cli(
        "track", footage.path, "--arena", *TANK_M, "--roi", x, y, w, h, "--count", 8, "-o", out
    )
    assert code == 0, err
    assert "8 agents" in stdout and out.is_file()
