"""The video commands end to end: simulate --video, render, track, extract VIDEO."""

import json

import numpy as np

from swarmrules.observation import read_trajectory


def test_simulate_with_video_then_track(cli, tmp_path):
    obs, video = tmp_path / "obs.npz", tmp_path / "obs.mp4"
    code, out, err = cli(
        "simulate",
        "S R R",
        "--agents",
        12,
        "--ticks",
        12,
        "-o",
        obs,
        "--video",
        video,
        "--noise",
        4,
    )
    assert code == 0, err
    assert obs.is_file() and video.is_file() and (tmp_path / "obs.mp4.json").is_file()
    tracked = tmp_path / "tracked.csv"
    code, out, err = cli("track", video, "--json", "-o", tracked)
    assert code == 0, err
    summary = json.loads(out)
    assert summary["agents"] == 12 and summary["frames"] == 121
    assert summary["frames_all_detected"] == 121 and summary["output"] == str(tracked)
    back = read_trajectory(tracked, dt=0.1, arena=(8.0, 8.0))
    assert back.agents == 12 and back.frames == 121


def test_render_command(cli, tmp_path):
    obs = tmp_path / "o.npz"
    assert cli("simulate", "A R", "--agents", 6, "--ticks", 5, "-o", obs)[0] == 0
    video = tmp_path / "o.avi"
    code, out, err = cli("render", obs, "-o", video, "--video-fps", 4, "--margin", 10, "--json")
    assert code == 0, err
    info = json.loads(out)
    assert info["frames"] == 21 and info["codec"] == "MJPG"
    code, out, err = cli("track", video, "--tick", 1)
    assert code == 0, err
    assert "6 agents" in out and "every agent detected in 21 of 21 frames" in out


def test_extract_from_video(cli, tmp_path):
    obs, video = tmp_path / "obs.npz", tmp_path / "obs.mp4"
    code, _, err = cli(
        "simulate", "A NE R", "--ticks", 20, "--seed", 7, "-o", obs, "--video", video
    )
    assert code == 0, err
    result = tmp_path / "result"
    code, out, err = cli(
        "extract", video, "--json", "-o", result, "--generations", 5, "--grammar", "paper"
    )
    assert code == 0, err
    record = json.loads(out)  # exactly one JSON object on stdout
    assert {"tree", "leaves", "fitness", "evaluations", "seconds", "tracking"} <= set(record)
    assert record["tracking"]["agents"] == 20
    # the first frame is a measurement: 2 mm start noise, 16 runs per tree
    assert record["search"]["start_noise"] == 0.002 and record["search"]["replicates"] == 16
    assert "tracked" in err  # the tracking summary goes to stderr
    tracked = read_trajectory(result / "tracked.npz")
    truth = read_trajectory(obs)
    assert tracked.dt == 0.1 and tracked.frames == 201
    com = tracked.positions[::10].mean(axis=1) - truth.positions.mean(axis=1)
    assert np.linalg.norm(com, axis=1).max() < 0.02  # the centre of mass, identity-free


def test_the_simulated_world_travels_with_its_video(cli, tmp_path):
    """simulate's world settings go into the render sidecar and back out of the tracker,
    so `extract VIDEO` takes them as the file's, not as inferred."""
    obs, video, tracked = tmp_path / "o.npz", tmp_path / "o.mp4", tmp_path / "t.npz"
    world = ("--speed", 0.5, "--tick", 2, "--radius", 0.2, "--sensing", 0.3)
    argv = ("simulate", "NE R", "--agents", 6, "--ticks", 6, *world, "-o", obs)
    assert cli(*argv, "--video", video)[0] == 0
    sidecar = json.loads((tmp_path / "o.mp4.json").read_text())
    assert sidecar["world"] == {
        "tick": 2.0,
        "speed": 0.5,
        "radius": 0.2,
        "sensing": 0.3,
        "boundary": "walls",
    }
    sidecar["world"] |= {"speed": "fast", "tick": -1.0}  # the sidecar is not trusted
    (tmp_path / "o.mp4.json").write_text(json.dumps(sidecar))
    code, _, err = cli("track", video, "-o", tracked)
    assert code == 0, err
    back = read_trajectory(tracked)
    assert back.world == {"radius": 0.2, "sensing": 0.3, "boundary": "walls"}
