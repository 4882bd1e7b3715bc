"""Elongated bodies touching and crossing, drawn here with OpenCV (not the project's
renderer).

- Side by side: three pairs of identical dark ellipses swim along circles, apart, then
  side by side touching for 50 frames, then apart again. Two bodies side by side make one
  blob as long as one and twice as wide; it must be cut along its length, not head from
  tail, or the two identities of a pair are handed back and forth.
- Crossing: four pairs of identical ellipses swim straight through one another in an X.
  Their blobs overlap little and their split centres stay half a body apart, so the
  crossing test made for discs never saw them."""

import math

import cv2
import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from swarmrules.video import TrackOptions, track_video
from swarmrules.video.evaluate import identity_accuracy
from swarmrules.video.split import shape_of, split_blob

LENGTH, WIDTH = 16.0, 4.5  # half axes, pixels
TOUCH = (50, 100)  # frames in which the pairs touch


def truth(frames: int) -> np.ndarray:
    """(frames, 6, 2) centres: each pair on its own circle, 9 px apart (touching) across
    the body in the TOUCH frames, 39 px apart otherwise, with smooth changes."""
    t = np.arange(frames)
    sep = np.where((t >= TOUCH[0]) & (t < TOUCH[1]), 2 * WIDTH, 2 * WIDTH + 30.0)
    sep = np.convolve(np.pad(sep, 5, mode="edge"), np.ones(11) / 11, mode="valid")
    out = []
    for k, (cx, cy) in enumerate([(150, 140), (450, 140), (300, 300)]):
        a = 0.02 * t + k
        for side in (-1, 1):
            r = 70.0 + side * sep / 2
            out.append(np.stack([cx + r * np.cos(a), cy + r * np.sin(a)], axis=1))
    return np.stack(out, axis=1)


def write(path, frames: int = 150, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    pos = truth(frames)
    t = np.arange(frames)
    heading = np.repeat(np.stack([0.02 * t + k for k in range(3)], axis=1), 2, axis=1) + np.pi / 2
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 25.0, (600, 420))
    assert writer.isOpened()
    for f in range(frames):
        img = np.full((420, 600), 190.0, dtype=np.float32)
        for (u, v), h in zip(pos[f], heading[f], strict=True):
            centre, axes = (round(u * 16), round(v * 16)), (round(LENGTH * 16), round(WIDTH * 16))
            cv2.ellipse(img, centre, axes, math.degrees(h), 0, 360, 60.0, -1, cv2.LINE_AA, 4)
        img = cv2.GaussianBlur(img, (0, 0), 0.7) + rng.normal(0, 1.5, img.shape)
        grey = np.clip(img + 0.5, 0, 255).astype(np.uint8)
        writer.write(cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR))
    writer.release()
    return pos


def test_two_rods_side_by_side_are_cut_along_their_length():
    """Two 33 x 8 px rods side by side, 1 px apart, one 2 px ahead: the split is near the
    two rods' centres (k-means from any start, the predicted positions included, slides
    to a cut across them, 7.3 px off)."""
    rod = np.stack(np.meshgrid(np.arange(33.0), np.arange(8.0)), axis=-1).reshape(-1, 2)
    points = np.concatenate([rod, rod + [2.0, 9.0]]) + [100.0, 50.0]
    want = np.array([[116.0, 53.5], [118.0, 62.5]])
    for priors in (np.zeros((0, 2)), want + [1.0, 0.5]):
        centres = split_blob(points, 2, priors, shape_of(rod))
        centres = centres[np.argsort(centres[:, 1])]
        assert np.abs(centres - want).max() < 0.5


@pytest.fixture(scope="module")
def pairs(tmp_path_factory):
    path = tmp_path_factory.mktemp("pairs") / "pairs.mp4"
    return path, write(path)


def test_touching_pairs_keep_their_identities(pairs):
    path, pos = pairs
    result = track_video(path, TrackOptions(count=6, scale=100.0))
    tracked = result.calibration.to_pixels(result.trajectory.positions)
    # within 3 px: a swap inside a pair (9 px apart) counts as wrong
    assert identity_accuracy(pos, tracked, 3.0) >= 0.99
    errors = []
    for f in range(TOUCH[0] + 5, TOUCH[1] - 5):
        d = np.linalg.norm(pos[f][:, None] - tracked[f][None], axis=2)
        rows, cols = linear_sum_assignment(d)
        errors.append(d[rows, cols].max())
    assert max(errors) < 2.0, max(errors)


def crossing_truth(frames: int = 100, speed: float = 1.5) -> tuple[np.ndarray, np.ndarray]:
    """(frames, 8, 2) centres and (8,) headings: pair q crosses at frame 50 - 8 q."""
    t = np.arange(frames)[:, None]
    centres = [(140, 130), (420, 130), (140, 275), (420, 275)]
    angles = [(0.0, 1.0), (0.3, 1.6), (0.0, 0.7), (1.2, 2.4)]
    pos, head = [], []
    for q, ((cx, cy), pair) in enumerate(zip(centres, angles, strict=True)):
        for a in pair:
            s = speed * (t - frames / 2 + 8 * q)
            pos.append(np.concatenate([cx + s * math.cos(a), cy + s * math.sin(a)], axis=1))
            head.append(a)
    return np.stack(pos, axis=1), np.array(head)


@pytest.fixture(scope="module")
def crossings(tmp_path_factory):
    path = tmp_path_factory.mktemp("cross") / "cross.mp4"
    pos, head = crossing_truth()
    rng = np.random.default_rng(0)
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 25.0, (560, 400))
    assert writer.isOpened()
    for f in range(pos.shape[0]):
        img = np.full((400, 560), 190.0, dtype=np.float32)
        for (u, v), h in zip(pos[f], head, strict=True):
            centre, axes = (round(u * 16), round(v * 16)), (round(LENGTH * 16), round(WIDTH * 16))
            cv2.ellipse(img, centre, axes, math.degrees(h), 0, 360, 60.0, -1, cv2.LINE_AA, 4)
        img = cv2.GaussianBlur(img, (0, 0), 0.7) + rng.normal(0, 1.5, img.shape)
        writer.write(cv2.cvtColor(np.clip(img + 0.5, 0, 255).astype(np.uint8), cv2.COLOR_GRAY2BGR))
    writer.release()
    return path, pos


def test_crossings_of_elongated_bodies_are_seen(crossings, monkeypatch):
    """Identical bodies: motion alone must carry the identities (the appearance model is
    switched off; here it would tell the bodies apart by the angle each keeps). Each X is
    one crossing; with the disc diameter as the size, the events were cut in pieces
    (6 for 4 crossings) and 83% of identities were kept, now 90%."""
    from swarmrules.video import identity

    monkeypatch.setattr(identity, "MIN_ACCURACY", 2.0)
    path, pos = crossings
    result = track_video(path, TrackOptions(count=8, scale=100.0))
    assert result.summary["identity_model"] == "motion"
    assert result.summary["crossings"] == 4
    tracked = result.calibration.to_pixels(result.trajectory.positions)
    assert identity_accuracy(pos, tracked, 5.0) >= 0.88
