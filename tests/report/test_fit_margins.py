"""The report's fit-against-complexity band follows ``choose``'s rule."""

import math

import pytest

from swarmrules.report import figures
from swarmrules.report.html import fit_margins


def test_band_widens_by_the_bits_below_the_best_tree():
    rows = [
        {"complexity": 2, "fitness": 1.0, "tree": "a"},
        {"complexity": 4, "fitness": 0.5, "tree": "b"},
        {"complexity": 6, "fitness": 0.6, "tree": "c"},
    ]
    record = {"fit_by_size": rows, "seed_noise": 0.2}
    se = 0.2 * math.sqrt(2 / 4)  # 4 fresh seed sets, the best tree's spread for both
    # by hand: 2 bits below the best share the 2.28% tail four ways: z = isf(0.0227501 / 4)
    assert fit_margins(record) == pytest.approx([2.5310 * se, 2.0 * se, 2.0 * se], rel=1e-4)
    fig = figures.draw_fit_by_size(rows, 4, fit_margins(record))
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()][1] == "within seed noise"


def test_no_band_without_seed_noise():
    rows = [{"complexity": 3, "fitness": 0.0, "tree": "a"}]
    assert fit_margins({"fit_by_size": rows, "seed_noise": 0.0}) == [0.0]
    fig = figures.draw_fit_by_size(rows, 3, [0.0])
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert "within seed noise" not in labels
