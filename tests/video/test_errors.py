"""Unusable videos: one `error:` line, exit status 2, and no output file."""

import cv2
import numpy as np
import pytest

from swarmrules.video import render_video


def write_frames(path, frames, fps=10.0):
    h, w = frames[0].shape
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, (w, h), True)
    assert writer.isOpened()
    for f in frames:
        writer.write(cv2.cvtColor(f, cv2.COLOR_GRAY2BGR))
    writer.release()
    return path


@pytest.fixture(scope="module")
def rendered(tmp_path_factory, spread_swarm):
    path = tmp_path_factory.mktemp("ok") / "ok.mp4"
    render_video(spread_swarm, path)
    return path


def make_no_agents(tmp_path, rendered):
    return write_frames(tmp_path / "empty_arena.mp4", [np.full((96, 128), 210, np.uint8)] * 30)


def make_noisy_no_agents(tmp_path, rendered):
    rng = np.random.default_rng(0)
    frames = [np.clip(rng.normal(200, 6, (96, 128)), 0, 255).astype(np.uint8) for _ in range(30)]
    return write_frames(tmp_path / "noise_only.mp4", frames)


def make_empty(tmp_path, rendered):
    path = tmp_path / "empty.mp4"
    path.write_bytes(b"")
    return path


def make_truncated(tmp_path, rendered):
    path = tmp_path / "truncated.mp4"
    path.write_bytes(rendered.read_bytes()[:20000])  # the index (moov) is at the end
    return path


def make_garbage(tmp_path, rendered):
    path = tmp_path / "garbage.avi"
    rng = np.random.default_rng(1)
    path.write_bytes(b"RIFF\x00\x10\x00\x00AVI LIST" + rng.bytes(5000))
    return path


def make_image(tmp_path, rendered):
    path = tmp_path / "frame.mp4"  # an image with a video's name
    ok, buf = cv2.imencode(".png", np.full((64, 64), 200, np.uint8))
    path.write_bytes(buf.tobytes())
    return path


def make_jpeg(tmp_path, rendered):
    path = tmp_path / "photo.jpg"
    cv2.imwrite(str(path), np.full((64, 64), 200, np.uint8))
    return path


def make_trajectory(tmp_path, rendered):
    path = tmp_path / "traj.npz"
    np.savez(path, positions=np.zeros((3, 2, 2)), dt=1.0, arena=np.array([8.0, 8.0]))
    return path


def make_one_frame(tmp_path, rendered):
    frame = np.full((96, 128), 210, np.uint8)
    cv2.circle(frame, (40, 40), 8, 30, -1)
    return write_frames(tmp_path / "one.mp4", [frame])


CASES = {
    "no agents": (make_no_agents, "no agents found"),
    "noise, no agents": (make_noisy_no_agents, "no agents found"),
    "empty file": (make_empty, "is empty"),
    "truncated file": (make_truncated, "cannot read"),
    "corrupt file": (make_garbage, "cannot read"),
    "image named .mp4": (make_image, "image, not a video"),
    "image": (make_jpeg, "image, not a video"),
    "trajectory": (make_trajectory, "not a video"),
    "one frame": (make_one_frame, "at least 2"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_track_bad_video(cli, one_error, tmp_path, rendered, case):
    make, match = CASES[case]
    video = make(tmp_path, rendered)
    out = tmp_path / "out.npz"
    code, _, err = cli("track", video, "--arena", 8, 8, "-o", out)
    one_error(code, err, match=match)
    assert not out.exists()


@pytest.mark.parametrize("case", ["no agents", "corrupt file"])
def test_extract_bad_video(cli, one_error, tmp_path, rendered, case):
    make, match = CASES[case]
    video = make(tmp_path, rendered)
    out = tmp_path / "result"
    code, _, err = cli("extract", video, "--arena", 8, 8, "-o", out)
    assert code == 2, err
    assert not out.exists()


def test_missing_calibration(cli, one_error, tmp_path, rendered):
    copy = tmp_path / "copy.mp4"  # no calibration file next to it
    copy.write_bytes(rendered.read_bytes())
    code, _, err = cli("track", copy, "-o", tmp_path / "o.npz")
    one_error(code, err, match="--arena")
    assert not (tmp_path / "o.npz").exists()


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--roi", 400, 400, 300, 300], "does not fit"),
        (["--tick", 0.01], "slower than the model tick"),
        (["--area", 50, 10], "area range"),
        (["--polarity", "grey"], "invalid choice"),
        (["-o", "out.txt"], ".npz or a .csv"),
    ],
)
def test_bad_track_options(cli, one_error, tmp_path, rendered, args, match):
    code, _, err = cli("track", rendered, *args)
    one_error(code, err, match=match)


def test_render_bad_output(cli, one_error, tmp_path, spread_swarm):
    from swarmrules.observation import write_trajectory

    traj = write_trajectory(spread_swarm, tmp_path / "t.npz")
    code, _, err = cli("render", traj, "-o", tmp_path / "v.gif")
    one_error(code, err, match="unknown video extension")
    code, _, err = cli("render", traj, "-o", tmp_path / "nofolder" / "v.mp4")
    one_error(code, err, match="does not exist")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.npz"]
