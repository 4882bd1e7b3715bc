"""Footage from a renderer other than the project's, written here on purpose: 20 identical
discs in rows against the four walls of a 448 x 448 px arena at (48, 30) (56 px/m),
touching one another and a dark border line drawn around the arena, under uneven light
(a tilted floor and a vignette) with sensor noise; each row slides to and fro along its
wall. Written as H.264 when this OpenCV can encode it (``avc1``), else MPEG-4 Part 2
(``mp4v``; the opencv-python-headless wheel has no H.264 encoder). Tracked with
``count=20`` and the scale only."""

import math
from pathlib import Path

import cv2
import numpy as np
import pytest

from swarmrules.video import TrackOptions, track_video
from swarmrules.video.evaluate import score_reference

ARENA = (48, 30, 448, 448)  # x, y, width, height in pixels
SCALE = 56.0  # px per metre
RADIUS = 9.0  # px
ROWS = (("top", 6), ("bottom", 6), ("left", 4), ("right", 4))
BORDER = 3  # px, the drawn border line


def truth(frames: int) -> np.ndarray:
    """(frames, 20, 2) pixel centres: rows along the walls, edges touching the border."""
    x0, y0, w, h = ARENA
    inner = BORDER / 2 + RADIUS  # centre distance from the border line's centre
    t = np.arange(frames)[:, None]
    out = []
    for k, (wall, count) in enumerate(ROWS):
        span = 2.35 * RADIUS * np.arange(count)  # 0.35 radii between neighbours
        shift = 40.0 * np.sin(2 * np.pi * t / 90.0 + k)  # slide along the wall
        along = (w - span[-1]) / 2 + span[None, :] + shift
        if wall in ("top", "bottom"):
            y = y0 + inner if wall == "top" else y0 + h - inner
            out.append(np.stack([x0 + along, np.full_like(along, y)], axis=-1))
        else:
            x = x0 + inner if wall == "left" else x0 + w - inner
            out.append(np.stack([np.full_like(along, x), y0 + along], axis=-1))
    return np.concatenate(out, axis=1)


def _floor(size: tuple[int, int]) -> np.ndarray:
    hgt, wid = size
    yy, xx = np.mgrid[0:hgt, 0:wid].astype(np.float32)
    tilt = 205.0 - 30.0 * xx / wid  # light from the left
    r2 = ((xx - wid / 2) ** 2 + (yy - hgt / 2) ** 2) / (0.5 * wid) ** 2
    img = tilt * (1.0 - 0.18 * r2) - 25.0  # vignette
    img[:, :] = np.where(
        (xx >= ARENA[0])
        & (xx < ARENA[0] + ARENA[2])
        & (yy >= ARENA[1])
        & (yy < ARENA[1] + ARENA[3]),
        img,
        img - 60.0,  # darker surround
    )
    return img


def write(path: Path, frames: int = 150, seed: int = 0) -> tuple[np.ndarray, str]:
    """Write the footage; returns the (frames, 20, 2) true centres and the codec used."""
    rng = np.random.default_rng(seed)
    size = (560, 640)
    base = _floor(size)
    x0, y0, w, h = ARENA
    pos = truth(frames)
    codec, writer = None, None
    for fourcc in ("avc1", "mp4v"):
        writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*fourcc), 25.0, size[::-1])
        if writer.isOpened():
            codec = fourcc
            break
        writer.release()
    if codec is None:
        raise RuntimeError("no MPEG-4 encoder in this OpenCV")
    shift = 4  # sub-pixel drawing: cv2 draws with 4 fractional bits
    for f in range(frames):
        img = base.copy()
        cv2.rectangle(img, (x0, y0), (x0 + w, y0 + h), 70.0, BORDER)
        for u, v in pos[f]:
            centre = (round(u * 2**shift), round(v * 2**shift))
            cv2.circle(img, centre, round(RADIUS * 2**shift), 55.0, -1, cv2.LINE_AA, shift)
        img += rng.normal(0.0, 2.0, img.shape).astype(np.float32)
        grey = np.clip(img, 0, 255).astype(np.uint8)
        writer.write(cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR))
    writer.release()
    return pos, codec


@pytest.fixture(scope="module")
def robots(tmp_path_factory):
    path = tmp_path_factory.mktemp("robots") / "robots.mp4"
    truth, codec = write(path, frames=100)
    return path, truth, codec


def test_rows_of_identical_robots_against_a_drawn_border(robots):
    path, truth, _ = robots
    result = track_video(path, TrackOptions(count=20, scale=SCALE))
    tracked = result.calibration.to_pixels(result.trajectory.positions)
    score = score_reference(truth, tracked, RADIUS)
    assert score["all_within"] >= 0.99, score
    assert score["identity_accuracy"] >= 0.99, score
    assert score["median_error"] <= 1.0, score
    # one disc's area learnt although the discs always touch in rows
    assert result.model.agent_area == pytest.approx(math.pi * RADIUS**2, rel=0.1)
    # identical robots: appearance cannot tell them apart, motion keeps the identities
    assert result.summary["identity_model"] == "motion"
    assert np.isfinite(tracked).all()
