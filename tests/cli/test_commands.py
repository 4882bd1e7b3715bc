import json

import numpy as np
import pytest

from swarmrules.metrics import CHANNELS
from swarmrules.observation import read_trajectory


@pytest.mark.parametrize("command", [[], ["simulate"], ["metrics"], ["extract"]])
def test_every_command_has_help(cli, command):
    code, out, _ = cli(*command, "--help")
    assert code == 0
    assert "usage: swarmrules" in out


def test_simulate_writes_tree_and_seed(cli, tmp_path):
    path = tmp_path / "o.npz"
    code, out, _ = cli(
        "simulate", "S SW", "--agents", 7, "--ticks", 12, "--seed", 5, "-o", path, "--json"
    )
    assert code == 0
    assert json.loads(out)["frames"] == 13
    traj = read_trajectory(path)
    assert traj.positions.shape == (13, 7, 2)
    assert traj.tree == "sequence(separation, south_west)" and traj.seed == 5
    # same seed, same file content
    again = tmp_path / "p.npz"
    cli("simulate", "S SW", "--agents", 7, "--ticks", 12, "--seed", 5, "-o", again)
    assert np.array_equal(read_trajectory(again).positions, traj.positions)


def test_metrics_csv_and_json(cli, small_obs, tmp_path):
    code, out, _ = cli("metrics", small_obs)
    assert code == 0
    lines = out.strip().splitlines()
    assert lines[0] == "t," + ",".join(CHANNELS)
    assert len(lines) == 32  # header + 31 frames
    code, out, _ = cli("metrics", small_obs, "--json")
    data = json.loads(out)
    assert len(data["com_x"]) == 31 and data["max_shift"][0] == 0.0
    code, _, _ = cli("metrics", small_obs, "-o", tmp_path / "m.csv")
    assert (tmp_path / "m.csv").read_text().splitlines() == lines


def test_extract_json_contract_and_output_folder(cli, small_obs, tmp_path):
    out_dir = tmp_path / "res"
    code, out, err = cli(
        "extract", small_obs, "--json", "--grammar", "paper", "--generations", 5, "-o", out_dir
    )
    assert code == 0, err
    record = json.loads(out)  # exactly one JSON object
    for key in ("tree", "leaves", "fitness", "evaluations", "seconds"):
        assert key in record
    assert record["tree"].startswith("sequence(") and len(record["leaves"]) == 3
    assert 0 < record["evaluations"] <= 5 * 50
    saved = json.loads((out_dir / "result.json").read_text())
    assert saved["tree"] == record["tree"] and len(saved["history"]) == 5
    assert (out_dir / "observation.npz").exists()


@pytest.mark.parametrize(
    "extra, noise, runs",
    [
        ((), 0.0, 4),  # an exact start: deterministic trees replay once
        (("--start-noise", "0.01"), 0.01, 16),  # a measured start: every tree 16 runs
        (("--start-noise", "0.01", "--protocol", "paper"), 0.01, 4),  # start not used
        (("--start-noise", "0.01", "--replicates", "6"), 0.01, 6),
        (("--score", "distance"), 0.0, 1),
    ],
)
def test_extract_replicates_follow_the_start(cli, small_obs, extra, noise, runs):
    args = ("extract", small_obs, "--json", "--search", "exhaustive", "--leaves", 1)
    code, out, err = cli(*args, "--no-report", *extra)
    assert code == 0, err
    search = json.loads(out)["search"]
    assert search["start_noise"] == noise and search["replicates"] == runs


def test_extract_text_output_names_true_and_extracted(cli, small_obs):
    code, out, _ = cli("extract", small_obs, "--search", "exhaustive")
    assert code == 0
    assert "true tree:      sequence(aggregation, north_east, random)" in out
    assert "extracted tree: sequence(" in out


def test_console_script_error_has_no_traceback(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    exe = Path(sys.executable).with_name("swarmrules")
    done = subprocess.run(
        [exe, "simulate", "A X", "-o", tmp_path / "x.npz"], capture_output=True, text=True
    )
    assert done.returncode == 2
    assert done.stderr.startswith("error: unknown action 'X'")
    assert "Traceback" not in done.stderr


def test_extract_extended_grammar(cli, tmp_path):
    path = tmp_path / "obs.npz"
    code, _, err = cli("simulate", "A NE", "--agents", 10, "--ticks", 30, "-o", path)
    assert code == 0, err
    out_dir = tmp_path / "ext"
    args = ("extract", path, "--grammar", "extended", "--generations", 2, "--population", 10)
    args += ("--polish", 1)
    code, out, err = cli(*args, "--json", "-o", out_dir)
    assert code == 0, err
    record = json.loads(out)
    assert record["grammar"] == "extended"
    assert record["tree"] == "sequence(aggregation, north_east)" and record["fitness"] == 0.0
    assert json.loads((out_dir / "result.json").read_text())["tree"] == record["tree"]
    assert "<NorthEast" in (out_dir / "controller.xml").read_text()
    assert "north_east" in (out_dir / "tree.dot").read_text()
    code, _, err = cli(*args, "--conditions", "alone,hovering")
    assert code == 2 and err.startswith("error: unknown node 'hovering'")
    code, _, err = cli(*args, "--channels", "milling,wobble")
    assert code == 2 and "unknown: wobble" in err
