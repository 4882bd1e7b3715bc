"""Reading and writing trajectory files (SPEC §6, §8)."""

import math
import os
import pickle
import stat

import numpy as np
import pytest

from swarmrules.errors import InputError
from swarmrules.observation import (
    Trajectory,
    clean,
    detect_format,
    read_trajectory,
    write_csv_long,
    write_trajectory,
)


@pytest.fixture
def traj():
    rng = np.random.default_rng(42)
    pos = rng.uniform(0.25, 7.75, size=(101, 20, 2))
    return Trajectory(
        positions=pos,
        dt=1.0,
        arena=(8.0, 8.0),
        tree="sequence(aggregation, north_east, random)",
        seed=2**40 + 3,
        scale=123.5,
        meta={"made_by": "test", "agents": [1, 2], "nested": {"a": None}},
    )


def write_text(path, text):
    path.write_text(text, encoding="utf-8")
    return path


# ----------------------------------------------------------------------------- npz


def test_npz_round_trip_exact(tmp_path, traj):
    path = write_trajectory(traj, tmp_path / "t.npz")
    back = read_trajectory(path)
    assert np.array_equal(back.positions, traj.positions)
    assert back.dt == traj.dt and back.arena == traj.arena
    assert back.tree == traj.tree and back.seed == traj.seed and back.scale == traj.scale
    assert back.meta == traj.meta
    assert back == traj


def test_npz_round_trip_minimal_and_nan(tmp_path):
    pos = np.array([[[0.1, 0.2], [np.nan, np.nan]], [[0.3, 0.4], [1.0, 2.0]]])
    t = Trajectory(positions=pos, dt=1 / 30, arena=(2.5, 3.0))
    path = write_trajectory(t, tmp_path / "m.npz")
    with np.load(path) as z:
        assert set(z.files) == {"format_version", "positions", "dt", "arena"}
    back = read_trajectory(path)
    assert np.array_equal(back.positions, pos, equal_nan=True)
    assert back.dt == 1 / 30 and back.arena == (2.5, 3.0)
    assert back.tree is None and back.seed is None and back.scale is None and back.meta == {}


def test_npz_arena_argument_when_file_has_none(tmp_path):
    path = tmp_path / "bare.npz"
    np.savez(path, positions=np.ones((3, 2, 2)), dt=0.5)
    assert read_trajectory(path, arena=(4, 5)).arena == (4.0, 5.0)
    assert read_trajectory(path).arena == (1.0, 1.0)  # bounding box


def test_npz_conflicting_arguments(tmp_path, traj):
    path = write_trajectory(traj, tmp_path / "t.npz")
    with pytest.raises(InputError, match="the file says dt = 1 s but dt = 0.5 s was given"):
        read_trajectory(path, dt=0.5)
    with pytest.raises(InputError, match="the file says the arena is 8 x 8 m"):
        read_trajectory(path, arena=(10, 10))
    with pytest.raises(InputError, match="already in metres"):
        read_trajectory(path, scale=100)
    assert read_trajectory(path, dt=1.0, fps=1.0, arena=8) == traj


@pytest.mark.parametrize(
    ("arrays", "message"),
    [
        ({"dt": 1.0, "arena": [8, 8]}, "missing key 'positions' .found: arena, dt"),
        ({"positions": np.zeros((5, 3))}, r"shape \(frames, agents, 2\), got \(5, 3\)"),
        ({"positions": np.zeros((1, 3, 2))}, "at least 2 frames, the file has 1"),
        ({"positions": np.zeros((4, 0, 2))}, "holds no agents"),
        ({"positions": np.array([[["a", "b"]], [["c", "d"]]])}, "must hold numbers"),
        ({"positions": np.full((2, 1, 2), np.inf)}, "infinite"),
        ({"positions": np.zeros((2, 1, 2)), "dt": 0.0}, "dt must be a positive"),
        ({"positions": np.zeros((2, 1, 2)), "dt": np.nan}, "dt must be a positive"),
        ({"positions": np.zeros((2, 1, 2)), "dt": [1, 2]}, "dt must be a single number"),
        ({"positions": np.zeros((2, 1, 2)), "arena": [8, -1]}, "arena height"),
        ({"positions": np.zeros((2, 1, 2)), "arena": [8]}, "arena must be two numbers"),
        ({"positions": np.zeros((2, 1, 2)), "meta": "{oops"}, "meta is not valid JSON"),
        ({"positions": np.zeros((2, 1, 2)), "seed": 1.5}, "seed must be a single whole"),
        ({"positions": np.zeros((2, 1, 2)), "tree": 3}, "tree must be a text"),
        ({"positions": np.zeros((2, 1, 2)), "format_version": 99}, "newer swarmrules"),
    ],
)
def test_npz_bad_contents(tmp_path, arrays, message):
    path = tmp_path / "bad.npz"
    np.savez(path, **arrays)
    with pytest.raises(InputError, match=message):
        read_trajectory(path, arena=(8, 8))


def test_npz_positions_outside_arena(tmp_path):
    path = tmp_path / "far.npz"
    np.savez(path, positions=np.full((2, 1, 2), 50.0), dt=1.0, arena=[8, 8])
    with pytest.raises(InputError, match="positions reach x = 50 m, outside the 8 x 8 m arena"):
        read_trajectory(path)


def test_npz_with_pickled_object_refused_without_flag(tmp_path):
    path = tmp_path / "obj.npz"
    np.savez(path, positions=np.zeros((2, 1, 2)), dt=1.0, arena=[1, 1], extra=np.array([{}]))
    os.chmod(path, 0o600)  # the user's own file: still refused
    with pytest.raises(InputError, match="pickled Python objects.*--allow-pickle"):
        read_trajectory(path)
    assert read_trajectory(path, allow_pickle=True).agents == 1


# ----------------------------------------------------------------------------- CSV


def test_csv_long_missing_row_is_nan_then_interpolated(tmp_path):
    path = write_text(
        tmp_path / "long.csv",
        "frame,id,x,y\n"
        "0,1,1.0,2.0\n0,2,5.0,5.0\n"
        "1,2,5.0,5.0\n"  # id 1 missing at frame 1
        "2,1,3.0,6.0\n2,2,5.0,5.0\n",
    )
    t = read_trajectory(path, dt=0.5, arena=(8, 8))
    assert t.frames == 3 and t.agents == 2 and t.dt == 0.5
    assert np.isnan(t.positions[1, 0]).all()
    assert t.meta["ids"] == [1, 2] and t.meta["id_column"] == "id"
    out, warnings = clean(t)
    # halfway between (1, 2) at frame 0 and (3, 6) at frame 2
    np.testing.assert_allclose(out.positions[1, 0], [2.0, 4.0])
    assert warnings == ["filled 1 missing position in 1 agent (longest gap 1 frame)"]


def test_csv_trackpy_header_extra_columns_and_offset_frames(tmp_path):
    # trackpy's DataFrame.to_csv: an unnamed index column, y before x, extra columns
    path = write_text(
        tmp_path / "tp.csv",
        ",y,x,mass,size,frame,particle\n"
        "0,1.5,0.5,100,2,10,7\n"
        "1,2.5,3.5,100,2,10,3\n"
        "2,1.6,0.6,100,2,11,7\n"
        "3,1.7,0.7,100,2,12,7\n"
        "4,2.7,3.7,100,2,12,3\n",
    )
    t = read_trajectory(path, fps=10, arena=(5, 5))
    assert t.dt == pytest.approx(0.1)
    assert t.frames == 3 and t.agents == 2
    assert t.meta["ids"] == [3, 7] and t.meta["first_frame"] == 10
    assert t.meta["id_column"] == "particle"
    np.testing.assert_array_equal(t.positions[0], [[3.5, 2.5], [0.5, 1.5]])
    assert np.isnan(t.positions[1, 0]).all()  # particle 3 missing at frame 11
    np.testing.assert_array_equal(t.positions[2, 1], [0.7, 1.7])


def test_csv_frames_missing_entirely_and_string_ids(tmp_path):
    path = write_text(
        tmp_path / "s.csv",
        "# exported by a tracker\nFrame;ID;X;Y\n0;bee;1;1\n0;ant;2;2\n3;bee;4;4\n3;ant;5;5\n",
    )
    t = read_trajectory(path)
    assert t.frames == 4 and t.meta["ids"] == ["ant", "bee"]
    assert np.isnan(t.positions[1:3]).all()
    assert t.dt == 1.0 and t.meta["dt_source"] == "unknown"  # times in frames
    assert t.arena == (5.0, 5.0) and t.meta["arena_source"] == "bounding box"
    out, _ = clean(t)
    np.testing.assert_allclose(out.positions[:, 1, 0], [1, 2, 3, 4])


def test_csv_empty_xy_is_missing(tmp_path):
    path = write_text(tmp_path / "e.csv", "frame,id,x,y\n0,0,1,1\n1,0,,\n2,0,3,3\n")
    t = read_trajectory(path)
    assert np.isnan(t.positions[1, 0]).all()


def test_csv_negative_coordinates_are_shifted_for_bounding_box(tmp_path):
    path = write_text(tmp_path / "n.csv", "frame,id,x,y\n0,0,-1,2\n1,0,3,-2\n")
    t = read_trajectory(path)
    np.testing.assert_array_equal(t.positions[:, 0], [[0, 4], [4, 0]])
    assert t.arena == (4.0, 4.0) and t.meta["shift"] == [1.0, 2.0]


def test_csv_pixels_with_scale_and_arena(tmp_path):
    path = write_text(tmp_path / "px.csv", "frame,id,x,y\n0,0,150,200\n1,0,400,0\n2,0,0,800\n")
    t = read_trajectory(path, scale=100, arena=(8, 8), y_down=True)
    # x_m = x_px / 100; y_m = 8 - y_px / 100 (image y grows downward, the top row is north)
    np.testing.assert_allclose(t.positions[:, 0], [[1.5, 6.0], [4.0, 8.0], [0.0, 0.0]])
    assert t.scale == 100.0 and t.meta["units"] == "pixels"


def test_csv_pixels_with_scale_no_arena(tmp_path):
    path = write_text(tmp_path / "px.csv", "frame,id,x,y\n0,0,150,200\n1,0,400,100\n")
    t = read_trajectory(path, scale=50, y_down=True)
    # y_m = -y_px / 50 -> -4, -2; shifted so the southernmost is 0 -> 0, 2
    np.testing.assert_allclose(t.positions[:, 0], [[3.0, 0.0], [8.0, 2.0]])
    # --scale alone only converts units: a CSV's y axis points up unless --y-down
    up = read_trajectory(path, scale=50)
    np.testing.assert_allclose(up.positions[:, 0], [[3.0, 4.0], [8.0, 2.0]])
    assert up.meta["y_axis"] == "up" and up.meta["length_unit"] == "m"
    assert t.arena == (8.0, 2.0)


def test_csv_pixels_without_scale_hint(tmp_path):
    path = write_text(tmp_path / "px.csv", "frame,id,x,y\n0,0,150,200\n1,0,400,100\n")
    with pytest.raises(InputError, match="pass --scale if the file is in pixels"):
        read_trajectory(path, arena=(8, 8))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("frame,id,x\n0,0,1\n", "no column 'y'"),
        ("t,who,x,y\n0,0,1,1\n", "no column 'frame'"),
        ("frame,x,y\n0,1,1\n", "no column 'id' .found: frame, x, y.; expected a header"),
        ("0,0,1,1\n1,0,2,2\n", "the first line must be a header"),
        ("frame,id,x,y\n", "no data rows"),
        ("\n\n", "no header line"),
        ("frame,id,x,y\n0,0,1,1\n0,1,2,2\n", "at least 2 frames, the file has only frame 0"),
        ("frame,id,x,y\n0,0,abc,1\n1,0,1,1\n", "line 2: x must be a number, got 'abc'"),
        ("frame,id,x,y\n0,0,1,1\n1,0,1,zz\n", "line 3: y must be a number"),
        ("frame,id,x,y\n0,0,1,1\n1.5,0,1,1\n", "line 3: frame must be a whole number"),
        ("frame,id,x,y\n0,0,1,1\nx,0,1,1\n", "line 3: frame must be a number"),
        ("frame,id,x,y\n0,0,inf,1\n1,0,1,1\n", "line 2: x is infinite"),
        ("frame,id,x,y\n0,0,1\n", "line 2 has 3 fields, expected at least 4"),
        ("frame,id,x,y\n0,0,1,1\n0,0,2,2\n1,0,1,1\n", "line 3: frame 0 has more than one"),
        ("frame,id,x,y\n0,,1,1\n1,0,1,1\n", "line 2: id is empty"),
        ("frame,id,x,y,x\n0,0,1,1,1\n1,0,1,1,1\n", "column 'x' appears more than once"),
        ("frame,id,x,y\n0,0,1,1\n900000000,0,1,1\n", "too many; check the frame column"),
        ("frame,id,x,y\n0,0,,\n1,0,,\n", "no position in the file is a number"),
        ("frame,id,x,y\n0,0,0,1\n1,0,0,2\n", "every x position is at the origin"),
        ("frame,id,x,y\n0,0,1,-3\n1,0,2,-3\n", "every y position is at the origin"),
    ],
)
def test_csv_bad_contents(tmp_path, text, message):
    path = write_text(tmp_path / "bad.csv", text)
    with pytest.raises(InputError, match=message):
        read_trajectory(path)


def test_csv_not_utf8(tmp_path):
    path = tmp_path / "latin.csv"
    path.write_bytes("frame,id,x,y\n0,é,1,1\n".encode("latin-1"))
    with pytest.raises(InputError, match="is not a CSV text file: the file is not UTF-8 text"):
        read_trajectory(path)


def test_write_csv_long_round_trip(tmp_path):
    pos = np.random.default_rng(3).uniform(0, 8, size=(6, 3, 2))
    pos[2, 1] = np.nan
    t = Trajectory(positions=pos, dt=0.25, arena=(8.0, 8.0))
    path = write_csv_long(t, tmp_path / "out.csv")
    lines = path.read_text().splitlines()
    assert lines[0] == "frame,id,x,y" and len(lines) == 1 + 6 * 3 - 1
    back = read_trajectory(path, dt=0.25, arena=(8, 8))
    assert np.array_equal(back.positions, pos, equal_nan=True)
    assert back.meta["ids"] == [0, 1, 2]


def test_write_csv_long_uses_ids(tmp_path):
    t = Trajectory(positions=np.ones((2, 2, 2)), dt=1.0, arena=(2, 2), meta={"ids": ["a", "b"]})
    path = write_csv_long(t, tmp_path / "ids.csv")
    assert path.read_text().splitlines()[1] == "0,a,1.0,1.0"


# ----------------------------------------------------------------------------- idtracker.ai


def idtracker_array(frames=4, animals=3):
    xy = np.arange(frames * animals * 2, dtype=float).reshape(frames, animals, 2) * 10 + 100
    xy[1, 2] = np.nan
    return xy


def test_idtracker_dict(tmp_path):
    xy = idtracker_array()
    path = tmp_path / "trajectories.npy"
    np.save(path, {"trajectories": xy, "frames_per_second": 25.0, "body_length": 30.0})
    t = read_trajectory(path, scale=100, arena=(8, 8), allow_pickle=True)
    assert t.dt == pytest.approx(0.04) and t.meta["dt_source"] == "file"
    assert t.meta["source"] == "idtracker.ai" and t.meta["body_length_px"] == 30.0
    np.testing.assert_allclose(t.positions[..., 0], xy[..., 0] / 100)
    np.testing.assert_allclose(t.positions[..., 1], 8 - xy[..., 1] / 100)
    assert np.isnan(t.positions[1, 2]).all()
    with pytest.raises(InputError, match="the file says dt = 0.04 s"):
        read_trajectory(path, scale=100, fps=30, allow_pickle=True)


def test_idtracker_bare_array(tmp_path):
    xy = idtracker_array()
    path = tmp_path / "trajectories.npy"
    np.save(path, xy)  # numeric: no pickle involved, any permissions
    os.chmod(path, 0o666)
    t = read_trajectory(path, scale=10, dt=0.5)
    assert t.dt == 0.5 and t.meta["dt_source"] == "argument"
    np.testing.assert_allclose(t.positions[..., 0], xy[..., 0] / 10)
    ymin = np.nanmin(-xy[..., 1] / 10)
    np.testing.assert_allclose(t.positions[..., 1], -xy[..., 1] / 10 - ymin)


def test_idtracker_scale_fitted_to_arena(tmp_path):
    xy = np.array([[[0.0, 0.0]], [[200.0, 100.0]]])  # a 200 x 100 px box
    path = tmp_path / "t.npy"
    np.save(path, xy)
    t = read_trajectory(path, arena=(4, 4))
    assert t.scale == 50.0 and t.meta["scale_source"] == "fitted to arena"
    # 4 x 2 m box, centred vertically in the 4 x 4 arena, y flipped
    np.testing.assert_allclose(t.positions[:, 0], [[0.0, 3.0], [4.0, 1.0]])


def test_idtracker_without_scale_stays_in_pixels_y_up(tmp_path):
    xy = idtracker_array()
    path = tmp_path / "t.npy"
    np.save(path, xy)
    t = read_trajectory(path)
    assert t.meta["length_unit"] == "px" and t.meta["y_axis"] == "down"
    assert t.meta["dt_source"] == "unknown"
    np.testing.assert_allclose(t.positions[..., 0], xy[..., 0])
    # y flipped (image rows grow downward), then shifted so that the top row is the max
    np.testing.assert_allclose(t.positions[..., 1], np.nanmax(xy[..., 1]) - xy[..., 1])
    up = read_trajectory(path, y_down=False)
    np.testing.assert_allclose(up.positions[..., 1], xy[..., 1])


def test_raw_pickle_file(tmp_path):
    path = tmp_path / "t.pkl"
    with open(path, "wb") as fh:
        pickle.dump({"trajectories": idtracker_array(), "frames_per_second": 2}, fh)
    assert read_trajectory(path, scale=10, allow_pickle=True).dt == 0.5


@pytest.mark.parametrize("mode", [0o600, 0o644, 0o620, 0o666])
def test_pickle_refused_without_flag_whoever_owns_it(tmp_path, mode):
    path = tmp_path / "trajectories.npy"
    np.save(path, {"trajectories": idtracker_array(), "frames_per_second": 25.0})
    os.chmod(path, mode)  # 0o600: the user's own, not writable by others: refused all the same
    with pytest.raises(InputError, match="pickled Python objects.*--allow-pickle"):
        read_trajectory(path, scale=100)
    assert read_trajectory(path, scale=100, allow_pickle=True).agents == 3


def test_pickle_raw_refused(tmp_path):
    path = tmp_path / "t.pkl"
    path.write_bytes(pickle.dumps({"trajectories": idtracker_array()}))
    os.chmod(path, 0o666)
    with pytest.raises(InputError, match="--allow-pickle"):
        read_trajectory(path, scale=1)


@pytest.mark.parametrize(
    ("obj", "message"),
    [
        ({"positions": np.zeros((3, 2, 2))}, "needs a 'trajectories' entry .found: positions"),
        ({"trajectories": np.zeros((3, 2))}, r"got \(3, 2\)"),
        ({"trajectories": np.zeros((3, 0, 2))}, "holds no agents"),
        ({"trajectories": np.zeros((1, 2, 2))}, "at least 2 frames, the file has 1"),
        ({"trajectories": np.zeros((3, 2, 2)), "frames_per_second": 0}, "frames_per_second"),
        ({"trajectories": np.zeros((3, 2, 2)), "frames_per_second": "x"}, "frames_per_second"),
        ("hello", "found a str"),
    ],
)
def test_idtracker_bad_contents(tmp_path, obj, message):
    path = tmp_path / "bad.npy"
    np.save(path, np.array(obj, dtype=object) if isinstance(obj, str) else obj)
    with pytest.raises(InputError, match=message):
        read_trajectory(path, scale=1, allow_pickle=True)


def test_npy_bare_array_bad_shape_and_strings(tmp_path):
    path = tmp_path / "a.npy"
    np.save(path, np.zeros((4, 3)))
    with pytest.raises(InputError, match=r"got \(4, 3\)"):
        read_trajectory(path, scale=1)
    np.save(path, np.array([[["a", "b"]], [["c", "d"]]]))
    with pytest.raises(InputError, match="must hold numbers"):
        read_trajectory(path, scale=1)


def test_npy_truncated(tmp_path):
    path = tmp_path / "a.npy"
    np.save(path, np.zeros((40, 3, 2)))
    path.write_bytes(path.read_bytes()[:200])
    with pytest.raises(InputError, match="not a readable .npy file"):
        read_trajectory(path, scale=1)


# ----------------------------------------------------------------------------- files, arguments


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        read_trajectory(tmp_path / "nope.npz")


def test_directory(tmp_path):
    with pytest.raises(InputError, match="is a folder, not a trajectory file"):
        read_trajectory(tmp_path)


def test_empty_file(tmp_path):
    path = tmp_path / "e.csv"
    path.write_bytes(b"")
    with pytest.raises(InputError, match="is empty"):
        read_trajectory(path)


def test_png_renamed_npz(tmp_path):
    path = tmp_path / "fake.npz"
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 4)
    with pytest.raises(InputError, match="is not a NumPy .npz archive: the file is a PNG image"):
        read_trajectory(path)
    assert detect_format(path) == "image"


def test_text_garbage_npz(tmp_path):
    path = write_text(tmp_path / "junk.npz", "hello world, not an archive\n")
    with pytest.raises(InputError, match="is not a NumPy .npz archive: the file is text"):
        read_trajectory(path)


def test_text_garbage_no_extension(tmp_path):
    path = write_text(tmp_path / "junk", "lorem ipsum dolor\nsit amet\n")
    with pytest.raises(InputError, match="no column 'frame'"):
        read_trajectory(path)


def test_binary_garbage(tmp_path):
    path = tmp_path / "junk.bin"
    path.write_bytes(bytes(range(256)) * 10)
    with pytest.raises(InputError, match="binary file of unknown type, not a trajectory file"):
        read_trajectory(path)


def test_corrupt_zip(tmp_path, traj):
    path = write_trajectory(traj, tmp_path / "t.npz")
    path.write_bytes(path.read_bytes()[:300])
    with pytest.raises(InputError, match="not a readable .npz archive"):
        read_trajectory(path)


def test_video_is_not_a_trajectory(tmp_path):
    path = tmp_path / "clip.mp4"
    path.write_bytes(b"\x00\x00\x00\x18ftypmp42" + bytes(100))
    assert detect_format(path) == "video"
    with pytest.raises(InputError, match="is a video"):
        read_trajectory(path)


def test_detect_format(tmp_path, traj):
    assert detect_format(write_trajectory(traj, tmp_path / "t.npz")) == "npz"
    assert detect_format(write_csv_long(traj, tmp_path / "t.csv")) == "csv"
    np.save(tmp_path / "a.npy", np.zeros((2, 1, 2)))
    assert detect_format(tmp_path / "a.npy") == "npy"


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"dt": 0}, "dt must be a positive finite number"),
        ({"dt": -1}, "dt must be a positive"),
        ({"dt": math.nan}, "dt must be a positive"),
        ({"dt": math.inf}, "dt must be a positive"),
        ({"dt": "1"}, "dt must be a number"),
        ({"fps": 0}, "fps must be a positive"),
        ({"fps": -25}, "fps must be a positive"),
        ({"dt": 0.5, "fps": 25}, "disagree"),
        ({"scale": 0}, "scale must be a positive"),
        ({"scale": -10}, "scale must be a positive"),
        ({"scale": math.inf}, "scale must be a positive"),
        ({"scale": 1e15}, "scale must be a positive number of pixels per metre up to"),
        ({"arena": (8, -8)}, "arena height must be a positive"),
        ({"arena": (0, 8)}, "arena width must be a positive"),
        ({"arena": (1e10, 8)}, "up to 1e\\+09"),
        ({"arena": (8, 8, 8)}, "arena must be"),
    ],
)
def test_bad_arguments(tmp_path, kw, message):
    path = write_text(tmp_path / "ok.csv", "frame,id,x,y\n0,0,1,1\n1,0,2,2\n")
    with pytest.raises(InputError, match=message):
        read_trajectory(path, **kw)


def test_bounding_box_too_large(tmp_path):
    path = write_text(tmp_path / "big.csv", "frame,id,x,y\n0,0,1,1\n1,0,5e10,2\n")
    with pytest.raises(InputError, match="too large for an arena .is the file in pixels"):
        read_trajectory(path)


# ----------------------------------------------------------------------------- writing


def test_write_failure_leaves_nothing(tmp_path, traj, monkeypatch):
    def broken(fh, **arrays):
        fh.write(b"PK\x03\x04 partial data")
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez_compressed", broken)
    target = tmp_path / "out.npz"
    with pytest.raises(OSError, match="disk full"):
        write_trajectory(traj, target)
    assert list(tmp_path.iterdir()) == []


def test_write_failure_keeps_old_file(tmp_path, traj, monkeypatch):
    target = write_trajectory(traj, tmp_path / "out.npz")
    before = target.read_bytes()

    def broken(fh, **arrays):
        raise RuntimeError("boom")

    monkeypatch.setattr(np, "savez_compressed", broken)
    with pytest.raises(RuntimeError):
        write_trajectory(traj, target)
    assert target.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["out.npz"]


def test_write_meta_not_json(tmp_path):
    t = Trajectory(positions=np.ones((2, 1, 2)), dt=1.0, arena=(2, 2), meta={"x": object()})
    with pytest.raises(InputError, match="meta cannot be saved as JSON"):
        write_trajectory(t, tmp_path / "m.npz")
    assert list(tmp_path.iterdir()) == []


def test_write_to_missing_folder_or_folder(tmp_path, traj):
    with pytest.raises(InputError, match="does not exist"):
        write_trajectory(traj, tmp_path / "no" / "such" / "t.npz")
    with pytest.raises(InputError, match="is a folder"):
        write_trajectory(traj, tmp_path)
    with pytest.raises(InputError, match="expected a Trajectory"):
        write_trajectory(traj.positions, tmp_path / "t.npz")
    assert list(tmp_path.iterdir()) == []


def test_written_file_has_normal_permissions(tmp_path, traj):
    path = write_trajectory(traj, tmp_path / "t.npz")
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o666 & ~umask
