"""Figures draw into given axes, return their figure and never show a window."""

import matplotlib.pyplot as plt
import numpy as np
import pytest

from swarmrules.report import figures
from swarmrules.trees import parse_tree

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(autouse=True)
def no_window(monkeypatch):
    def refuse(*_, **__):
        raise AssertionError("a report figure called plt.show")

    monkeypatch.setattr(plt, "show", refuse)
    yield
    plt.close("all")


def test_tree_has_one_box_per_leaf_and_the_sequence():
    fig, ax = plt.subplots()
    assert figures.draw_tree(parse_tree("A NE R"), ax=ax) is fig
    labels = [t.get_text() for t in ax.texts]
    assert labels == ["aggregation\n(A)", "north_east\n(NE)", "random\n(R)", "Sequence  →"]


def test_true_and_extracted_trees_side_by_side():
    fig = figures.draw_trees(parse_tree("A NE R"), parse_tree("A NE S"))
    titles = [ax.get_title() for ax in fig.axes]
    assert titles == ["true", "extracted"]


def test_snapshot_times_span_the_run():
    assert figures.snapshot_times(101) == [0, 33, 67, 100]
    assert figures.snapshot_times(2, 4) == [0, 1]


def test_snapshots_red_over_green(stochastic_case):
    _, _, judged = stochastic_case
    fig, axes = plt.subplots(2, 3)
    obs = judged.observation.positions
    out = figures.draw_snapshots(
        obs, judged.run_positions, (8, 8), 0.25, times=[0, 5, 30], axes=axes
    )
    assert out is fig
    top, bottom = axes[0, 0].collections[0], axes[1, 0].collections[0]
    assert len(top.get_offsets()) == obs.shape[1]  # one disc per agent
    assert tuple(top.get_facecolor()[0][:3]) != tuple(bottom.get_facecolor()[0][:3])


def test_learning_curve_and_channels(stochastic_case, record):
    _, _, judged = stochastic_case
    fig = figures.draw_learning_curve(record["history"])
    assert [line.get_label() for line in fig.axes[0].lines] == ["mean", "best"]
    fig = figures.draw_channels(judged.observed_metrics, judged.run_metrics)
    assert len(fig.axes) == 9
    assert fig.axes[8].get_title() == "beta_index"


def test_alternatives_one_row_each(stochastic_case):
    _, _, judged = stochastic_case
    alts = judged.confidence.alternatives
    fig, ax = plt.subplots()
    figures.draw_alternatives(alts, ax=ax)
    assert [t.get_text() for t in ax.get_yticklabels()] == [a.tree.codes for a in alts]


def test_png_bytes():
    fig, ax = plt.subplots()
    ax.plot(np.arange(3))
    assert figures.png_bytes(fig).startswith(PNG)
    assert not plt.fignum_exists(fig.number)  # closed
