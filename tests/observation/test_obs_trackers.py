"""TRex per-individual .npz exports and SLEAP files, built here by their own layouts."""

import numpy as np
import pytest

from swarmrules.errors import InputError
from swarmrules.observation import read_trajectory
from swarmrules.observation.formats import detect_format


def _trex(folder, video="clip", prefix="id", missing_frame=2):
    """Two individuals as TRex writes them: X, Y in cm (y down), frame, time, missing;
    individual 1 starts one frame later and is missing at ``missing_frame``."""
    folder.mkdir(exist_ok=True)
    fps = 25.0
    for ident, (x0, y0, start) in enumerate([(10.0, 20.0, 100), (50.0, 40.0, 101)]):
        frames = np.arange(start, 105)
        n = len(frames)
        x = x0 + 2.0 * np.arange(n)
        y = y0 + 1.0 * np.arange(n)
        missing = np.zeros(n)
        if ident == 1:
            missing[missing_frame] = 1
            x[missing_frame] = np.inf
            y[missing_frame] = np.inf
        np.savez(
            folder / f"{video}_{prefix}{ident}.npz",
            X=x, Y=y, frame=frames, time=frames / fps, missing=missing,
            SPEED=np.ones(n),
        )  # fmt: skip
    return folder


def test_trex_folder_positions_ids_missing_and_dt(tmp_path):
    folder = _trex(tmp_path / "data")
    assert detect_format(folder) == "trex"
    traj = read_trajectory(folder, arena=(1.0, 1.0))
    assert traj.dt == pytest.approx(1 / 25)
    assert traj.meta["source"] == "TRex" and traj.meta["ids"] == [0, 1]
    pos = traj.positions
    assert pos.shape == (5, 2, 2)  # frames 100..104
    # metres, y down in the file: y = H - Y / 100
    assert np.allclose(pos[:, 0, 0], (10.0 + 2.0 * np.arange(5)) / 100)
    assert np.allclose(pos[:, 0, 1], 1.0 - (20.0 + np.arange(5)) / 100)
    assert np.isnan(pos[0, 1]).all()  # individual 1 starts at frame 101
    assert np.isnan(pos[3, 1]).all()  # missing (frame 103, its third row)
    assert np.allclose(pos[1, 1], [0.50, 1.0 - 0.40])


def test_one_trex_file_gathers_its_siblings(tmp_path):
    folder = _trex(tmp_path / "data", video="fish_tank", prefix="fish")
    _trex(tmp_path / "data", video="other")  # another video's export beside it
    traj = read_trajectory(folder / "fish_tank_fish1.npz", arena=(1.0, 1.0))
    assert traj.agents == 2 and traj.meta["files"] == ["fish_tank_fish0.npz", "fish_tank_fish1.npz"]
    with pytest.raises(InputError, match="TRex exports of 2 videos"):
        read_trajectory(folder)


def test_an_empty_folder_is_refused(tmp_path):
    with pytest.raises(InputError, match="is a folder, not a trajectory file"):
        read_trajectory(tmp_path)


def _sleap_labels(fps=30.0):
    """Two tracked animals (head, tail) in 4 frames; the second unseen in frame 2."""
    sio = pytest.importorskip("sleap_io")
    skeleton = sio.Skeleton(["head", "tail"])
    tracks = [sio.Track("a"), sio.Track("b")]
    meta = {} if fps is None else {"fps": fps}
    video = sio.Video(filename="clip.mp4", open_backend=False, backend_metadata=meta)
    frames = []
    for f in range(4):
        found = []
        for k, track in enumerate(tracks):
            if k == 1 and f == 2:
                continue
            pts = np.array([[10.0 + f + 100 * k, 20.0], [14.0 + f + 100 * k, 30.0]])
            found.append(sio.Instance.from_numpy(pts, skeleton=skeleton, track=track))
        frames.append(sio.LabeledFrame(video=video, frame_idx=f, instances=found))
    return sio, sio.Labels(
        labeled_frames=frames, videos=[video], skeletons=[skeleton], tracks=tracks
    )


def _check_sleap(traj, scale):
    assert traj.meta["source"] == "SLEAP" and traj.meta["ids"] == ["a", "b"]
    pos = traj.positions
    assert pos.shape == (4, 2, 2)
    # the mean of head and tail, pixels to metres, y down: y = H - v / scale
    assert np.allclose(pos[:, 0, 0], (12.0 + np.arange(4)) / scale)
    assert np.allclose(pos[:, 0, 1], 2.0 - 25.0 / scale)
    assert np.isnan(pos[2, 1]).all()
    assert np.allclose(pos[3, 1], [115.0 / scale, 2.0 - 25.0 / scale])


def test_sleap_slp_positions_ids_missing_and_fps(tmp_path):
    sio, labels = _sleap_labels(fps=30.0)
    sio.save_slp(labels, str(tmp_path / "clip.slp"))
    assert detect_format(tmp_path / "clip.slp") == "hdf5"
    traj = read_trajectory(tmp_path / "clip.slp", scale=100.0, arena=(2.0, 2.0))
    _check_sleap(traj, 100.0)
    assert traj.dt == pytest.approx(1 / 30) and traj.meta["dt_source"] == "file"


def test_sleap_analysis_h5_without_a_frame_rate_takes_fps(tmp_path):
    sio, labels = _sleap_labels(fps=None)
    sio.save_analysis_h5(labels, str(tmp_path / "clip.analysis.h5"))
    traj = read_trajectory(tmp_path / "clip.analysis.h5", scale=100.0, arena=(2.0, 2.0), fps=50)
    _check_sleap(traj, 100.0)
    assert traj.dt == pytest.approx(1 / 50)
