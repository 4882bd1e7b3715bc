"""Helpers shared by the export formats."""

from __future__ import annotations

from swarmrules.errors import InputError
from swarmrules.trees import N_ACTIONS, Tree

__all__ = ["exportable"]


def exportable(tree: Tree) -> Tree:
    """``tree`` itself, or InputError when it holds the test-only failing leaf."""
    if any(leaf >= N_ACTIONS for leaf in tree.leaves):
        raise InputError("the test-only failing leaf cannot be exported")
    return tree
