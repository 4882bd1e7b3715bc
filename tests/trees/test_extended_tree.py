"""The extended grammar's tree: parsing, text, canonical form (hand-computed cases)."""

import numpy as np
import pytest

from swarmrules.errors import InputError
from swarmrules.trees import Tree
from swarmrules.trees.extended import (
    canonical,
    encode_nodes,
    from_paper,
    paper_tree,
    parse_node,
    random_node,
)


def canon(text: str) -> str:
    return canonical(parse_node(text)).text


def test_text_round_trip_and_paper_form():
    text = "sequence(near_wall[1], fallback(alone[2], alignment[2]), keep_heading)"
    node = parse_node(text)
    assert node.text == text
    assert node.size == 6 and node.depth == 2
    assert parse_node("A NE R").text == "sequence(aggregation, north_east, random)"
    paper = Tree((0, 5, 4))
    assert paper_tree(from_paper(paper)) == paper
    assert paper_tree(node) is None


@pytest.mark.parametrize(
    "text, error",
    [
        ("sequence(alignment[5])", "not one of"),
        ("sequence(alignment)", "takes 1 parameter"),
        ("sequence(flying)", "unknown node"),
        ("sequence(alone[1]", "expected '\\)'"),
    ],
)
def test_bad_text_is_refused(text, error):
    with pytest.raises(InputError, match=error):
        parse_node(text)


@pytest.mark.parametrize(
    "text, expected",
    [
        # the paper's cancelling pairs: `random, south_east, north_west` moves like random
        ("random, south_east, north_west", "sequence(random)"),
        ("A D NE", "sequence(north_east)"),
        ("A D", "sequence(stop)"),
        # a run of actions is sorted; conditions keep their place
        ("NE A", "sequence(aggregation, north_east)"),
        ("NE near_wall[1] A", "sequence(north_east, near_wall[1], aggregation)"),
        ("A near_wall[1] NE", "sequence(aggregation, near_wall[1], north_east)"),
        # children after an always-succeeding child of a Fallback are never ticked
        ("fallback(alone[1], keep_heading, alignment[2])", "fallback(alone[1], keep_heading)"),
        ("fallback(keep_heading, alone[1])", "sequence(keep_heading)"),
        # nested composites of one kind are flattened; one-child composites dissolve
        ("sequence(A, sequence(NE, R))", "sequence(aggregation, north_east, random)"),
        ("sequence(fallback(A))", "sequence(aggregation)"),
        ("fallback(fallback(alone[1], A), C)", "fallback(alone[1], aggregation)"),
        # the root's trailing tests decide nothing
        ("sequence(A, near_wall[1])", "sequence(aggregation)"),
        # a test repeated in a Sequence has passed already
        ("sequence(alone[1], alone[1], A)", "sequence(alone[1], aggregation)"),
        # ... and the runs on either side of it merge into one sorted run
        ("sequence(alone[1], NE, alone[1], A)", "sequence(alone[1], aggregation, north_east)"),
        # an unconditional stop: nothing else moves the agent
        ("sequence(A, stop, NE)", "sequence(stop)"),
        ("sequence(alone[1], stop, NE)", "sequence(alone[1], north_east, stop)"),
        # modifiers run once
        ("sequence(limit_turn[45], limit_turn[45], A)", "sequence(aggregation, limit_turn[45])"),
    ],
)
def test_canonical_form(text, expected):
    assert canon(text) == expected


def test_canonical_is_idempotent_on_random_trees():
    rng = np.random.default_rng(3)
    for _ in range(300):
        node = random_node(rng)
        once = canonical(node)
        assert canonical(once) == once
        assert once.size <= node.size + 1


def test_random_trees_respect_the_limits():
    rng = np.random.default_rng(0)
    for _ in range(300):
        node = random_node(rng, max_depth=2, max_size=6)
        assert node.size <= 6 and node.depth <= 2


def test_encoding_is_preorder_with_subtree_ends():
    rows = encode_nodes(
        parse_node("sequence(alone[1], fallback(near_wall[2], A), misaligned[90,1])")
    )
    kinds = rows[:, 0].astype(int).tolist()
    ends = rows[:, 4].astype(int).tolist()
    assert kinds == [0, 3, 1, 3, 2, 3]
    assert ends == [6, 2, 5, 4, 5, 6]
    assert rows[5, 2] == pytest.approx(np.pi / 2) and rows[5, 3] == 1.0
