"""Behaviour trees: a Sequence of leaf actions, their text forms and similarity measures."""

from swarmrules.trees.actions import (
    ACTIONS,
    CANCELLING_PAIRS,
    FAILING_LEAF,
    N_ACTIONS,
    SHORT_CODES,
    action_index,
)
from swarmrules.trees.generate import (
    all_trees,
    as_generator,
    has_cancelling_pair,
    random_tree,
    random_trees,
)
from swarmrules.trees.similarity import (
    GROUPS,
    multiset_exact,
    multiset_jaccard,
    set_jaccard,
    similarity_group,
)
from swarmrules.trees.tree import Status, Tree, encode_batch, parse_tree, tick_sequence

__all__ = [
    "ACTIONS",
    "CANCELLING_PAIRS",
    "FAILING_LEAF",
    "GROUPS",
    "N_ACTIONS",
    "SHORT_CODES",
    "Status",
    "Tree",
    "action_index",
    "all_trees",
    "as_generator",
    "encode_batch",
    "has_cancelling_pair",
    "multiset_exact",
    "multiset_jaccard",
    "parse_tree",
    "random_tree",
    "random_trees",
    "set_jaccard",
    "similarity_group",
    "tick_sequence",
]
