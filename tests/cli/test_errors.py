"""Bad input: one `error:` line on stderr, exit status 2, and no output written."""

import numpy as np
import pytest


def write_npz(path, positions, dt=1.0, arena=(8.0, 8.0)):
    np.savez(path, positions=np.asarray(positions, float), dt=dt, arena=np.asarray(arena))
    return path


def assert_one_error(code, err, *, status=2, match=""):
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == status, err
    assert len(lines) == 1 and lines[0].startswith("error:"), err
    assert "Traceback" not in err
    assert match.lower() in lines[0].lower()


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["aggregation flocking"], "unknown action 'flocking'"),
        ([""], "empty tree"),
        (["sequence()"], "empty tree"),
        (["A", "--agents", "0"], "positive"),
        (["A", "--agents", "-3"], "positive"),
        (["A", "--agents", "5000"], "do not fit"),
        (["A", "--radius", "-1"], "positive"),
        (["A", "--radius", "5"], "radius"),
        (["A", "--ticks", "100000000"], ""),
        (["A", "--seed", "-1"], "seed"),
        (["A", "--speed", "nan"], "positive"),
        (["A", "--world", "8"], "world"),
    ],
)
def test_simulate_bad_input(cli, tmp_path, args, match):
    out = tmp_path / "out.npz"
    code, _, err = cli("simulate", *args, "-o", out)
    assert_one_error(code, err, match=match)
    assert not out.exists()


def test_extract_missing_file(cli, tmp_path):
    code, _, err = cli("extract", tmp_path / "nope.npz", "-o", tmp_path / "res")
    assert_one_error(code, err, match="no such file")
    assert not (tmp_path / "res").exists()


@pytest.mark.parametrize(
    ("name", "content"),
    [
        ("image.npz", b"\x89PNG\r\n\x1a\n" + bytes(100)),
        ("garbage.csv", b"hello world\nthis is not a table\n"),
        ("notes.txt", b"frame,id,x,y\n"),
        ("empty.npz", b""),
    ],
)
def test_extract_wrong_file_type(cli, tmp_path, name, content):
    path = tmp_path / name
    path.write_bytes(content)
    code, _, err = cli("extract", path, "-o", tmp_path / "res")
    assert_one_error(code, err)
    assert not (tmp_path / "res").exists()


@pytest.mark.parametrize(
    "positions",
    [
        np.zeros((5, 3)),  # wrong shape
        np.zeros((5, 3, 3)),  # wrong last axis
        np.zeros((10, 0, 2)),  # zero agents
        np.zeros((1, 4, 2)),  # a single frame
        np.full((10, 4, 2), np.nan),  # every agent NaN-only
    ],
)
def test_extract_bad_arrays(cli, tmp_path, positions):
    path = write_npz(tmp_path / "bad.npz", positions)
    code, _, err = cli("extract", path, "-o", tmp_path / "res")
    assert_one_error(code, err)
    assert not (tmp_path / "res").exists()


def test_extract_bad_dt_in_file(cli, tmp_path):
    path = write_npz(tmp_path / "bad.npz", np.ones((10, 3, 2)), dt=-1.0)
    code, _, err = cli("extract", path)
    assert_one_error(code, err, match="dt")


@pytest.mark.parametrize(
    "args",
    [
        ["--population", "1"],
        ["--population", "-5"],
        ["--generations", "0"],
        ["--mutation", "1.5"],
        ["--crossover", "-0.1"],
        ["--leaves", "50"],
        ["--elitism", "60"],
        ["--protocol", "psychic"],
        ["--tick", "0"],
    ],
)
def test_extract_bad_parameters(cli, small_obs, tmp_path, args):
    code, out, err = cli("extract", small_obs, *args, "-o", tmp_path / "res")
    assert_one_error(code, err)
    assert out == ""
    assert not (tmp_path / "res").exists()


def test_extract_output_is_a_file(cli, small_obs, tmp_path):
    target = tmp_path / "taken"
    target.write_text("keep me")
    code, _, err = cli("extract", small_obs, "-o", target)
    assert_one_error(code, err, match="not a folder")
    assert target.read_text() == "keep me"


def test_metrics_missing_file(cli, tmp_path):
    code, _, err = cli("metrics", tmp_path / "none.csv", "-o", tmp_path / "m.csv")
    assert_one_error(code, err)
    assert not (tmp_path / "m.csv").exists()


def test_unknown_command_and_missing_arguments(cli):
    assert_one_error(*cli("frobnicate")[::2])
    assert_one_error(*cli("simulate")[::2])
