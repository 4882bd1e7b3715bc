"""Figure 2 (discriminate), Figure 4 (snapshots) and the benchmark figures."""

import json

import numpy as np
import pytest
from matplotlib.figure import Figure

from swarmrules.config import SimConfig
from swarmrules.experiments import figures
from swarmrules.experiments.discrimination import auc, discriminate, draw_pairs
from swarmrules.experiments.records import make_record
from swarmrules.experiments.snapshots import resimulate
from swarmrules.experiments.targets import TargetSpec
from swarmrules.synthetic import observe
from swarmrules.trees import parse_tree

PNG = b"\x89PNG"


def test_auc_is_the_probability_of_a_larger_different_distance():
    assert auc(np.array([1.0, 2.0]), np.array([3.0, 4.0])) == 1.0
    assert auc(np.array([3.0, 4.0]), np.array([1.0, 2.0])) == 0.0
    assert auc(np.array([1.0]), np.array([1.0])) == 0.5
    assert auc(np.array([1.0, 3.0]), np.array([2.0])) == 0.5


def test_pairs_hold_two_different_trees_and_are_reproducible():
    trees, seeds = draw_pairs(4, 20, 3)
    assert all(a.canonical != b.canonical for a, b in trees)
    assert (trees, seeds) == draw_pairs(4, 20, 3)


def test_discrimination_of_a_tiny_sample():
    result = discriminate(pairs=6, seed=1, sim=SimConfig(agents=8, ticks=20))
    assert result.same.shape == result.different.shape == (6, 10)
    assert result.channels[-1] == "all"
    assert np.all(result.same >= 0) and 0 <= result.aucs().min() <= result.aucs().max() <= 1


def test_discriminate_command_writes_its_files(cli, tmp_path):
    code, out, err = cli(
        "discriminate", "--pairs", 5, "--agents", 8, "--ticks", 20, "-o", tmp_path, "--json"
    )
    assert code == 0, err
    channels = json.loads(out)["channels"]
    assert [c["channel"] for c in channels][-1] == "all" and len(channels) == 10
    assert (tmp_path / "discrimination.png").read_bytes().startswith(PNG)
    assert (tmp_path / "discrimination.csv").read_text().startswith("channel,auc,")
    saved = json.loads((tmp_path / "discrimination.json").read_text())
    assert len(saved["pairs"]) == 5


@pytest.fixture
def observation(tmp_path):
    path = tmp_path / "obs.npz"
    from swarmrules.observation import write_trajectory

    write_trajectory(observe(parse_tree("A NE R"), SimConfig(agents=8, ticks=30), 3), path)
    return path


def test_snapshots_command_draws_a_png(cli, tmp_path, observation):
    result = tmp_path / "result.json"
    result.write_text(json.dumps({"tree": "sequence(aggregation, north_east, separation)"}))
    out = tmp_path / "fig.png"
    code, stdout, err = cli("snapshots", observation, result, "-o", out, "--times", 0, 10, 30)
    assert code == 0, err
    assert out.read_bytes().startswith(PNG)
    assert "aggregation, north_east, random" in stdout  # the original, from the file
    code, _, err = cli("snapshots", observation, "A NE S", "-o", out, "--times", 0, 31)
    assert code == 2 and "outside the observation" in err


def test_resimulating_the_true_deterministic_tree_reproduces_the_observation():
    sim = SimConfig(agents=8, ticks=30)
    obs = observe(parse_tree("A NE SE"), sim, 5)
    assert np.array_equal(resimulate(obs, parse_tree("SE A NE"), sim), obs.positions)


def test_benchmark_figures_draw_on_given_axes(tmp_path):
    spec = TargetSpec(0, parse_tree("A R NE"), 1, 2)
    hist = [{"generation": g, "best": 2.0 - g / 10, "mean": 3.0, "best_tree": "x"} for g in (1, 2)]
    result = {"fitness": 1.0, "evaluations": 5, "runs": 7, "seconds": 0.1, "history": hist}
    records = [make_record(spec, parse_tree(t), result) for t in ("A R NE", "A S NE")]
    axes = Figure().subplots(2, 2).ravel()
    draw = (
        figures.jaccard_histogram,
        figures.learning_curves,
        figures.confusion_matrix,
        figures.action_recovery,
    )
    for ax, fn in zip(axes, draw, strict=True):
        assert fn(records, ax=ax) is ax
    paths = figures.write_figures(tmp_path, records, leaves=3)
    assert [p.read_bytes()[:4] for p in paths] == [PNG] * 4
