"""The first pass decodes a cached video in two halves at once (two captures, the second
seeking to the middle frame); the frames and samples must be a sequential read's, bit
for bit, and the halves must not be joined where that cannot be checked."""

import cv2
import numpy as np
import pytest

from swarmrules.video import videoio


def _write(path, frames: np.ndarray) -> None:
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 25.0, (96, 64))
    assert writer.isOpened()
    for f in frames:
        writer.write(cv2.cvtColor(f, cv2.COLOR_GRAY2BGR))
    writer.release()


def _sequential(path) -> list[np.ndarray]:
    cap, _ = videoio.open_capture(path)
    out = []
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        out.append(videoio._gray(frame))
    cap.release()
    return out


@pytest.mark.parametrize("still", [False, True])
def test_halves_are_a_sequential_read(tmp_path, still, monkeypatch):
    rng = np.random.default_rng(1)
    frames = np.full((150, 64, 96), 120, dtype=np.uint8)
    if not still:  # a moving square: every frame differs from the next
        for f in range(150):
            frames[f, 20:30, (f % 80) : (f % 80) + 10] = 30
        frames = np.clip(frames + rng.normal(0, 2, frames.shape), 0, 255).astype(np.uint8)
    path = tmp_path / "v.mp4"
    _write(path, frames)
    joined = []
    halves = videoio._decode_in_halves
    monkeypatch.setattr(
        videoio,
        "_decode_in_halves",
        lambda *a: joined.append(out := halves(*a)) or out,
    )
    samples, n, _, _, cache = videoio.read_samples(path, 16, False, None, 1e9)
    seq = _sequential(path)
    # a still scene joins at any offset: it is read in one piece instead
    assert (joined[0] is None) == still
    assert n == len(seq) == len(cache) == 150
    assert all(np.array_equal(a, b) for a, b in zip(cache, seq, strict=True))
    want = [seq[i] for i in videoio.sample_indices(150, 16)]
    assert np.array_equal(samples, np.stack(want))
    # the stride-doubling sampler keeps 9 frames spread over 150, every 16th
    assert videoio.sample_indices(150, 16) == list(range(0, 150, 16))
