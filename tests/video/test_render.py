"""Rendering: the picture, the calibration sidecar, and all-or-nothing writes."""

import json
import math

import cv2
import numpy as np
import pytest

from swarmrules.errors import InputError
from swarmrules.video.calibration import Calibration, find_arena_rect
from swarmrules.video.render import (
    RenderOptions,
    draw_discs,
    frame_times,
    positions_at,
    render_video,
)
from swarmrules.video.videoio import read_sidecar, sidecar_path


def test_disc_has_true_area_and_centre():
    img = np.zeros((64, 64), np.float32)
    draw_discs(img, np.array([[30.3, 25.7]]), 10.0, 1.0)
    inside = img >= 0.5
    rows, cols = np.nonzero(inside)
    assert abs(inside.sum() - math.pi * 100) < 0.02 * math.pi * 100
    assert abs(cols.mean() - 30.3) < 0.05 and abs(rows.mean() - 25.7) < 0.05
    assert img.max() == pytest.approx(1.0) and img.min() == 0.0


def test_positions_interpolated_between_ticks(spread_swarm):
    times = frame_times(spread_swarm, 10.0)
    assert times.size == 201 and times[-1] == pytest.approx(20.0)
    pos = positions_at(spread_swarm, times)
    np.testing.assert_allclose(pos[::10], spread_swarm.positions)
    mid = 0.5 * (spread_swarm.positions[3] + spread_swarm.positions[4])
    np.testing.assert_allclose(pos[35], mid)


def test_calibration_round_trip():
    cal = Calibration((10.5, 20.25), 50.0, (8.0, 6.0), "test")
    xy = np.array([[0.0, 0.0], [8.0, 6.0], [1.25, 3.5]])
    np.testing.assert_allclose(cal.to_metres(cal.to_pixels(xy)), xy)
    # the arena's north-west corner is the origin's pixel corner
    np.testing.assert_allclose(cal.to_pixels(np.array([0.0, 6.0])), [10.5, 20.25])


def test_render_writes_video_and_sidecar(tmp_path, spread_swarm):
    out = tmp_path / "swarm.mp4"
    info = render_video(spread_swarm, out, RenderOptions(margin=12))
    assert out.is_file() and sidecar_path(out).is_file()
    assert info["frames"] == 201 and info["frames_per_step"] == pytest.approx(10.0)
    cap = cv2.VideoCapture(str(out))
    frames = 0
    while cap.read()[0]:
        frames += 1
    assert frames == 201
    assert int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)) == info["size"][0] == 512 + 24
    cal, record = read_sidecar(out)
    assert cal.scale == 64.0 and cal.arena == (8.0, 8.0) and cal.origin == (11.5, 11.5)
    assert record["tree"] == spread_swarm.tree
    json.loads(sidecar_path(out).read_text())  # valid JSON


def test_arena_found_in_the_picture(tmp_path, spread_swarm):
    out = tmp_path / "m.avi"
    render_video(spread_swarm, out, RenderOptions(margin=20, lighting=0.4))
    cap = cv2.VideoCapture(str(out))
    ok, frame = cap.read()
    assert ok
    u0, v0, w, h = find_arena_rect(cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY))
    assert abs(u0 - 19.5) < 0.2 and abs(v0 - 19.5) < 0.2
    assert abs(w - 512) < 0.4 and abs(h - 512) < 0.4


def test_arena_filling_the_frame_is_the_frame():
    bg = np.full((100, 160), 200, np.uint8)
    bg[:, :] = np.linspace(150, 220, 160).astype(np.uint8)  # a lighting gradient only
    assert find_arena_rect(bg) == (-0.5, -0.5, 160.0, 100.0)


def test_downscaled_calibration(tmp_path, spread_swarm):
    out = tmp_path / "small.mp4"
    info = render_video(spread_swarm, out, RenderOptions(downscale=2))
    cal, _ = read_sidecar(out)
    assert info["size"] == [256, 256] and cal.scale == 32.0 and cal.origin == (-0.5, -0.5)


@pytest.mark.parametrize(
    ("name", "opts", "match"),
    [
        ("a.gif", RenderOptions(), "unknown video extension"),
        ("a.mp4", RenderOptions(codec="ZZZZ"), "no 'ZZZZ' encoder"),
    ],
)
def test_render_failure_leaves_nothing(tmp_path, spread_swarm, name, opts, match):
    out = tmp_path / name
    with pytest.raises(InputError, match=match):
        render_video(spread_swarm, out, opts)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "bad",
    [dict(px_per_m=0), dict(noise=-1), dict(lighting=0.95), dict(quality=0), dict(downscale=0)],
)
def test_render_options_validated(bad):
    with pytest.raises(InputError):
        RenderOptions(**bad)
