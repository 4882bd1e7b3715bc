"""A round tank whose wall is only 8 grey levels darker than the water, drawn here with
OpenCV (not the project's renderer): six dark elongated animals swim on three rings,
and a dark object moves outside the tank, in a corner of its bounding square (a hand,
a reflection), that must be ignored.
Tracked with ``count=6`` and the scale only."""

import json
import math

import cv2
import numpy as np
import pytest

from swarmrules.video import TrackOptions, track_video
from swarmrules.video.calibration import find_arena_circle, find_arena_rect
from swarmrules.video.evaluate import score_reference

SIZE = (560, 640)  # height, width
CENTRE, RADIUS = (330.5, 275.25), 240.0  # the tank's wall: its inner side
LENGTH, WIDTH = 15.0, 4.0  # half axes of the animals, pixels


def truth(frames: int) -> tuple[np.ndarray, np.ndarray]:
    """(frames, 6, 2) centres and (frames, 6) headings: two animals on each of three rings,
    opposite one another, each ring at its own angular speed (no crossings)."""
    t = np.arange(frames)[:, None]
    ring = np.array([70.0, 70.0, 130.0, 130.0, 185.0, 185.0])
    phase = np.array([0.0, np.pi, 0.5, 0.5 + np.pi, 1.0, 1.0 + np.pi])
    speed = np.array([0.05, 0.05, -0.035, -0.035, 0.025, 0.025])
    a = phase + speed * t
    pos = np.stack([CENTRE[0] + ring * np.cos(a), CENTRE[1] + ring * np.sin(a)], axis=-1)
    return pos, a + np.sign(speed) * np.pi / 2


def write(path, frames: int = 120, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    hgt, wid = SIZE
    yy, xx = np.mgrid[0:hgt, 0:wid].astype(np.float32)
    r = np.hypot(xx - CENTRE[0], yy - CENTRE[1])
    base = np.where(r <= RADIUS, 176.0, 168.0).astype(np.float32)  # the 8-level wall
    base *= 1.0 - 0.12 * ((xx - wid / 2) ** 2 + (yy - hgt / 2) ** 2) / (wid / 2) ** 2
    pos, head = truth(frames)
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 25.0, (wid, hgt))
    assert writer.isOpened()
    for f in range(frames):
        img = base.copy()
        for (u, v), h in zip(pos[f], head[f], strict=True):
            centre, axes = (round(u * 16), round(v * 16)), (round(LENGTH * 16), round(WIDTH * 16))
            cv2.ellipse(img, centre, axes, math.degrees(h), 0, 360, 60.0, -1, cv2.LINE_AA, 4)
        hand = (round(16 * (100 + 0.25 * f)), round(16 * 470))  # in the corner, moving
        cv2.circle(img, hand, 16 * 14, 40.0, -1, cv2.LINE_AA, 4)
        img = cv2.GaussianBlur(img, (0, 0), 0.7) + rng.normal(0, 1.5, img.shape)
        grey = np.clip(img + 0.5, 0, 255).astype(np.uint8)
        writer.write(cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR))
    writer.release()
    return pos


@pytest.fixture(scope="module")
def tank(tmp_path_factory):
    path = tmp_path_factory.mktemp("tank") / "tank.mp4"
    return path, write(path)


def test_faint_round_wall_is_found_by_hand_made_circles():
    hgt, wid = SIZE
    yy, xx = np.mgrid[0:hgt, 0:wid]
    r = np.hypot(xx - CENTRE[0], yy - CENTRE[1])
    step = np.where(r <= RADIUS, 176, 168).astype(np.uint8)
    u, v, rad = find_arena_circle(step)
    assert math.hypot(u - CENTRE[0], v - CENTRE[1]) < 0.5 and abs(rad - RADIUS) < 1.0
    # a wall drawn as a 6-pixel line: its inner side is the arena's edge
    line = np.where(np.abs(r - RADIUS - 3) < 3, 168, 176).astype(np.uint8)
    u, v, rad = find_arena_circle(line)
    assert math.hypot(u - CENTRE[0], v - CENTRE[1]) < 0.5 and abs(rad - RADIUS) < 1.0
    # a rectangle is no circle, and is still found as a rectangle
    rect = np.full(SIZE, 170, dtype=np.uint8)
    rect[40:500, 60:580] = 200
    assert find_arena_circle(rect) is None
    assert np.allclose(find_arena_rect(rect), (59.5, 39.5, 520.0, 460.0), atol=0.6)


def test_faint_straight_wall_is_the_arena_edge():
    """A dark line 7 to 9 grey levels deep (test_B's tank wall is such a line) bounds the arena
    on a side with no sharp edge; the arena stays inside it."""
    img = np.full((200, 300), 173, dtype=np.uint8)
    img[:, 250:256] = 164
    img[:, 256:] = 171
    u0, v0, w, h = find_arena_rect(img)
    assert (u0, v0, h) == (-0.5, -0.5, 200.0)
    assert 249.0 <= u0 + w <= 250.0
    # the same line in the middle of the frame is something in the arena, not its wall
    mid = np.full((200, 300), 173, dtype=np.uint8)
    mid[:, 150:156] = 164
    assert find_arena_rect(mid) == (-0.5, -0.5, 300.0, 200.0)


def test_nothing_outside_a_round_tank_is_tracked(tank):
    path, pos = tank
    result = track_video(path, TrackOptions(count=6, scale=100.0))
    u, v, r = result.calibration.circle
    assert math.hypot(u - CENTRE[0], v - CENTRE[1]) < 1.0 and abs(r - RADIUS) < 2.0
    tracked = result.calibration.to_pixels(result.trajectory.positions)
    score = score_reference(pos, tracked, LENGTH)
    assert score["all_within"] >= 0.99, score
    assert score["identity_accuracy"] >= 0.99, score
    assert score["median_error"] <= 1.5, score
    # the object moving outside the tank never became an animal
    dist = np.hypot(tracked[..., 0] - CENTRE[0], tracked[..., 1] - CENTRE[1])
    assert np.nanmax(dist) < RADIUS


def test_a_mask_image_keeps_the_tracker_inside_it(tank, tmp_path, cli):
    """--mask: a white disc drawn by hand over the tank (2 px inside its wall); the arena
    is the disc's bounding box, the object in the corner is ignored, and no file is
    written for a mask that does not fit the video."""
    path, pos = tank
    mask = np.zeros(SIZE, dtype=np.uint8)
    cv2.circle(mask, (round(CENTRE[0]), round(CENTRE[1])), round(RADIUS) - 2, 255, -1)
    mask_png = tmp_path / "mask.png"
    cv2.imwrite(str(mask_png), mask)
    out = tmp_path / "t.npz"
    args = ("track", path, "--count", 6, "--scale", 100, "--mask", mask_png, "--json")
    code, text, err = cli(*args, "-o", out)
    assert code == 0, err
    summary = json.loads(text)
    assert summary["calibration"]["origin_px"] == [91.5, 36.5]  # the disc's box, X - 0.5
    assert summary["frames_all_detected"] == 120
    wrong = tmp_path / "small.png"
    cv2.imwrite(str(wrong), mask[:100, :100])
    code, text, err = cli(*args[:-1], "--mask", wrong, "-o", tmp_path / "no.npz")
    assert code == 2 and err.strip().startswith("error:") and "100 x 100" in err
    assert not (tmp_path / "no.npz").exists()
    code, text, err = cli(*args[:-1], "--mask", out, "-o", tmp_path / "no.npz")  # not an image
    assert code == 2 and err.count("\n") == 1 and "not an image" in err


def test_a_round_dish_with_the_animals_around_it_is_not_the_tank(tmp_path):
    """A faint round dish (8 grey levels) in the middle of a sharp rectangular arena,
    the animals swimming around it: the circle is found in the background, but what
    moves lies outside it, so the arena is the rectangle."""
    rng = np.random.default_rng(2)
    hgt, wid = SIZE
    yy, xx = np.mgrid[0:hgt, 0:wid].astype(np.float32)
    base = np.full(SIZE, 120.0, dtype=np.float32)
    base[30:530, 40:600] = 190.0
    base[np.hypot(xx - 320, yy - 280) <= 130] = 182.0
    assert find_arena_circle(base.astype(np.uint8)) is not None
    t = np.arange(90)[:, None]
    a = np.array([0.0, 2.1, 4.2, 1.0, 3.1, 5.2]) + np.where(np.arange(6) < 3, 0.03, -0.02) * t
    ring = np.where(np.arange(6) < 3, 175.0, 215.0)
    pos = np.stack([320 + ring * np.cos(a), 280 + ring * np.sin(a)], axis=-1)
    path = tmp_path / "dish.mp4"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 25.0, (wid, hgt))
    for f in range(90):
        img = base.copy()
        for (u, v), h in zip(pos[f], a[f] + np.pi / 2, strict=True):
            centre, axes = (round(u * 16), round(v * 16)), (round(LENGTH * 16), round(WIDTH * 16))
            cv2.ellipse(img, centre, axes, math.degrees(h), 0, 360, 60.0, -1, cv2.LINE_AA, 4)
        img = img + rng.normal(0, 1.5, img.shape)
        writer.write(cv2.cvtColor(np.clip(img + 0.5, 0, 255).astype(np.uint8), cv2.COLOR_GRAY2BGR))
    writer.release()
    result = track_video(path, TrackOptions(count=6, scale=100.0))
    assert result.calibration.circle is None
    assert np.allclose(result.calibration.rect, (39.5, 29.5, 560.0, 500.0), atol=1.0)
    assert any("outside it" in w for w in result.warnings)
    tracked = result.calibration.to_pixels(result.trajectory.positions)
    assert score_reference(pos, tracked, LENGTH)["all_within"] >= 0.99
