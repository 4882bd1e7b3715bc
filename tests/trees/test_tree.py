import json

import numpy as np
import pytest

from swarmrules.errors import InputError
from swarmrules.trees import (
    ACTIONS,
    FAILING_LEAF,
    Status,
    Tree,
    all_trees,
    encode_batch,
    has_cancelling_pair,
    multiset_exact,
    multiset_jaccard,
    parse_tree,
    random_tree,
    random_trees,
    set_jaccard,
    similarity_group,
    tick_sequence,
)

A, D, S, C, R, NE, NW, SE, SW = range(9)


@pytest.mark.parametrize(
    "text",
    [
        "sequence(aggregation, north_east, random)",
        "SEQUENCE( Aggregation ,North_East,RANDOM )",
        "aggregation north_east random",
        "A, NE, R",
        "a ne r",
        "aggregation north-east random",
    ],
)
def test_parse_accepts_every_form(text):
    assert parse_tree(text).leaves == (A, NE, R)


def test_text_round_trip_and_codes():
    tree = Tree((S, S, SW))
    assert tree.text == "sequence(separation, separation, south_west)"
    assert tree.codes == "S-S-SW"
    assert parse_tree(tree.text) == tree
    assert parse_tree(tree.codes.replace("-", " ")) == tree


def test_unknown_action_lists_valid_names():
    with pytest.raises(InputError) as err:
        parse_tree("aggregation, flocking")
    assert "'flocking'" in str(err.value)
    for name in ACTIONS:
        assert name in str(err.value)


@pytest.mark.parametrize("text", ["", "   ", "sequence()", " , ,"])
def test_empty_tree_is_an_error(text):
    with pytest.raises(InputError, match="empty tree"):
        parse_tree(text)


def test_json_round_trip_is_exact():
    for tree in random_trees(3, 20, leaves=5, cancelling_rule=False):
        assert Tree.from_json(tree.to_json()) == tree
    assert json.loads(Tree((A, R)).to_json()) == {
        "type": "sequence",
        "children": ["aggregation", "random"],
    }


@pytest.mark.parametrize("text", ["not json", "[1, 2]", '{"type": "selector", "children": []}'])
def test_bad_json_is_an_input_error(text):
    with pytest.raises(InputError):
        Tree.from_json(text)


def test_canonical_multiset_ignores_order_but_not_counts():
    assert Tree((R, A, NE)).canonical == Tree((NE, R, A)).canonical == (A, R, NE)
    assert Tree((A, A, NE)).canonical != Tree((A, NE, NE)).canonical


def test_similarity_measures_by_hand():
    a, b = Tree((A, A, NE)), Tree((A, NE, R))
    # sets {A, NE} and {A, NE, R}: 2 / 3
    assert set_jaccard(a, b) == pytest.approx(2 / 3)
    # counts A:2,NE:1 vs A:1,NE:1,R:1: min sum 1+1+0 = 2, max sum 2+1+1 = 4
    assert multiset_jaccard(a, b) == pytest.approx(0.5)
    assert not multiset_exact(a, b)
    # same sets, different counts: set Jaccard 1 (paper's "exact"), multiset not exact
    assert set_jaccard(a, Tree((NE, A, NE))) == 1.0
    assert not multiset_exact(a, Tree((NE, A, NE)))
    assert multiset_exact(a, Tree((NE, A, A)))
    assert set_jaccard(Tree((A,)), Tree((D,))) == 0.0


@pytest.mark.parametrize(
    ("j", "group"), [(1.0, "exact"), (0.5, "high"), (0.75, "high"), (0.49, "low"), (0.0, "zero")]
)
def test_groups(j, group):
    assert similarity_group(j) == group


def test_search_space_sizes_and_canonical_order():
    assert len(all_trees(3)) == 165
    assert len(all_trees(6)) == 3003
    assert len({t.canonical for t in all_trees(4)}) == len(all_trees(4)) == 495


def test_cancelling_rule():
    assert has_cancelling_pair(Tree((A, D, R)))
    assert has_cancelling_pair(Tree((NE, SW, NE)))
    assert has_cancelling_pair(Tree((NW, C, SE)))
    assert not has_cancelling_pair(Tree((NE, NW, A)))
    drawn = random_trees(0, 500, leaves=3)
    assert not any(has_cancelling_pair(t) for t in drawn)
    free = random_trees(0, 500, leaves=3, cancelling_rule=False)
    assert any(has_cancelling_pair(t) for t in free)


def test_random_trees_are_seeded():
    assert random_trees(7, 10) == random_trees(7, 10)
    assert random_trees(7, 10) != random_trees(8, 10)
    assert random_tree(np.random.default_rng(1), 6).leaves.__len__() == 6


def test_leaves_uniform_without_rule():
    counts = np.bincount(
        [x for t in random_trees(1, 3000, leaves=3, cancelling_rule=False) for x in t.leaves],
        minlength=9,
    )
    # 9000 draws, expected 1000 each; 5 sigma is about 150
    assert counts.min() > 850 and counts.max() < 1150


def test_sequence_stops_at_first_failure():
    ran = []

    def leaf(name, status, vec):
        def tick():
            ran.append(name)
            return status, np.array(vec, float)

        return tick

    status, total = tick_sequence(
        [
            leaf("a", Status.SUCCESS, (1, 0)),
            leaf("b", Status.FAILURE, (5, 5)),
            leaf("c", Status.SUCCESS, (0, 1)),
        ]
    )
    assert status is Status.FAILURE
    assert ran == ["a", "b"]
    np.testing.assert_array_equal(total, [1, 0])
    status, total = tick_sequence([leaf("a", Status.SUCCESS, (1, 0))] * 2)
    assert status is Status.SUCCESS
    np.testing.assert_array_equal(total, [2, 0])


def test_failing_leaf_is_not_nameable():
    with pytest.raises(InputError):
        parse_tree("_failing")
    assert Tree((NE, FAILING_LEAF)).codes == "NE-F"


def test_encode_batch_pads_with_minus_one():
    out = encode_batch([Tree((A,)), Tree((NE, R, S))])
    np.testing.assert_array_equal(out, [[A, -1, -1], [NE, R, S]])
    assert out.dtype == np.int64


def test_tree_rejects_bad_indices():
    with pytest.raises(InputError):
        Tree(())
    with pytest.raises(InputError):
        Tree((11,))
