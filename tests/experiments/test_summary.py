"""Summaries and the per-action analysis on hand-made records."""

import numpy as np

from swarmrules.experiments.records import make_record
from swarmrules.experiments.summary import (
    action_table,
    format_table,
    leaf_confusion,
    records_csv,
    summarise,
)
from swarmrules.experiments.targets import TargetSpec
from swarmrules.trees import ACTIONS, parse_tree

A, D, S, R, NE, SW = (
    ACTIONS.index(a)
    for a in ("aggregation", "dispersion", "separation", "random", "north_east", "south_west")
)


def record(target: str, extracted: str, index: int = 0) -> dict:
    spec = TargetSpec(index, parse_tree(target), 1, 2)
    result = {"fitness": 0.5, "evaluations": 9, "runs": 12, "seconds": 0.1, "history": []}
    return make_record(spec, parse_tree(extracted), result)


def test_record_similarities():
    r = record("A R NE", "A S NE")
    assert r["set_jaccard"] == 0.5 and r["group"] == "high"
    assert not r["multiset_exact"] and r["multiset_jaccard"] == 0.5
    assert record("A A R", "R A A")["multiset_exact"]
    assert record("A A R", "A R R")["group"] == "exact"  # same set, other counts
    assert not record("A A R", "A R R")["multiset_exact"]


def test_confusion_matches_leaves_multiset_wise():
    conf = leaf_confusion([record("A R NE", "A S NE"), record("R R SW", "S SW SW")])
    # first: A and NE shared, R -> S; second: SW shared, each R spread over {S, SW}
    assert conf[A, A] == 1 and conf[NE, NE] == 1 and conf[SW, SW] == 1
    assert conf[R, S] == 1 + 2 * 0.5 and conf[R, SW] == 2 * 0.5
    assert conf.sum() == 6  # every target leaf counted once
    assert np.allclose(conf.sum(axis=1)[R], 3)


def test_action_table_counts_targets_and_leaves():
    rows = {
        r["action"]: r for r in action_table([record("A R NE", "A S NE"), record("R D D", "R D S")])
    }
    assert rows["random"]["targets"] == 2 and rows["random"]["found"] == 1
    assert rows["random"]["leaf_rate"] == 0.5
    assert rows["separation"]["over_extracted"] == 2
    assert rows["dispersion"]["leaf_rate"] == 0.5 and rows["dispersion"]["tree_rate"] == 1
    assert rows["clustering"]["leaf_rate"] is None


def test_summary_counts_groups_and_prints_the_paper():
    recs = [record("A R NE", "A R NE"), record("A R NE", "A S NE"), record("A R NE", "D S SW")]
    s = summarise(recs, seconds=1.5)
    assert (s["targets"], s["exact"], s["high"], s["low"], s["zero"]) == (3, 1, 1, 0, 1)
    assert s["mean_jaccard"] == (1 + 0.5 + 0) / 3 and s["multiset_exact"] == 1
    table = format_table(s, 3, "title")
    assert "0.868" in table and "75" in table and "18" in table
    assert "43" in format_table(s, 6, "t") and "0.778" in format_table(s, 6, "t")
    lines = records_csv(recs).splitlines()
    assert len(lines) == 4 and lines[1].startswith('0,"sequence(aggregation')
