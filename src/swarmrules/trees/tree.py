"""A behaviour tree: a Sequence whose children are leaf actions (SPEC §1)."""

from __future__ import annotations

import json
import re
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from enum import Enum

import numpy as np

from swarmrules.errors import InputError, excerpt
from swarmrules.trees.actions import ACTIONS, FAILING_LEAF, N_ACTIONS, SHORT_CODES, action_index

__all__ = ["Status", "Tree", "parse_tree", "tick_sequence", "encode_batch"]


class Status(Enum):
    SUCCESS = "SUCCESS"
    FAILURE = "FAILURE"


@dataclass(frozen=True)
class Tree:
    """A Sequence of leaves, each an action index into ``ACTIONS``."""

    leaves: tuple[int, ...]

    def __post_init__(self) -> None:
        if not self.leaves:
            raise InputError("a tree needs at least one leaf")
        for leaf in self.leaves:
            if not (0 <= int(leaf) <= FAILING_LEAF):
                raise InputError(f"leaf index {leaf} is not an action")
        object.__setattr__(self, "leaves", tuple(int(x) for x in self.leaves))

    @classmethod
    def from_names(cls, names: Iterable[str]) -> Tree:
        return parse_tree(",".join(names))

    @property
    def names(self) -> list[str]:
        return [_name(i) for i in self.leaves]

    @property
    def codes(self) -> str:
        """Short form, e.g. ``A-NE-R``."""
        return "-".join(_code(i) for i in self.leaves)

    @property
    def text(self) -> str:
        """Text form, e.g. ``sequence(aggregation, north_east, random)``."""
        return f"sequence({', '.join(self.names)})"

    @property
    def canonical(self) -> tuple[int, ...]:
        """The multiset of leaves as a sorted tuple: leaf order does not change motion."""
        return tuple(sorted(self.leaves))

    @property
    def counts(self) -> Counter:
        return Counter(self.leaves)

    def to_json(self) -> str:
        return json.dumps({"type": "sequence", "children": self.names})

    @classmethod
    def from_json(cls, text: str) -> Tree:
        try:
            data = json.loads(text)
            children = data["children"]
        except (json.JSONDecodeError, KeyError, TypeError) as exc:
            raise InputError(f"not a swarmrules tree in JSON: {exc}") from None
        if data.get("type") != "sequence" or not isinstance(children, list):
            raise InputError("a JSON tree must be {'type': 'sequence', 'children': [...]}")
        return cls.from_names(str(c) for c in children)

    def __str__(self) -> str:
        return self.text


def _name(i: int) -> str:
    return ACTIONS[i] if i < N_ACTIONS else "_failing"


def _code(i: int) -> str:
    return SHORT_CODES[i] if i < N_ACTIONS else "F"


_WRAPPER = re.compile(r"^\s*sequence\s*\((.*)\)\s*$", re.IGNORECASE | re.DOTALL)


def parse_tree(text: str) -> Tree:
    """Parse ``sequence(a, b, c)``, a bare comma/space list, or short codes, any case."""
    match = _WRAPPER.match(text)
    body = match.group(1) if match else text
    words = [w for w in re.split(r"[\s,;]+", body) if w]
    if not words:
        raise InputError("empty tree: give at least one action, e.g. 'sequence(aggregation)'")
    leaves = []
    for word in words:
        index = action_index(word)
        if index is None:
            valid = ", ".join(f"{n} ({c})" for n, c in zip(ACTIONS, SHORT_CODES, strict=True))
            raise InputError(f"unknown action {excerpt(word)}; valid actions: {valid}")
        leaves.append(index)
    return Tree(tuple(leaves))


def tick_sequence(
    children: Sequence[Callable[[], tuple[Status, np.ndarray]]],
) -> tuple[Status, np.ndarray]:
    """Reference semantics of one tick of a Sequence node.

    Children are ticked left to right; the first FAILURE stops the sequence and is
    returned; otherwise SUCCESS. The vectors of the children that ran are summed.
    The numba kernel implements exactly this; the test suite checks one against the other.
    """
    total = np.zeros(2)
    for child in children:
        status, vector = child()
        if status is Status.FAILURE:
            return Status.FAILURE, total
        total = total + vector
    return Status.SUCCESS, total


def encode_batch(trees: Sequence[Tree]) -> np.ndarray:
    """Leaves of many trees as an int64 array (batch, max_leaves), padded with -1."""
    if not trees:
        return np.zeros((0, 1), dtype=np.int64)
    width = max(len(t.leaves) for t in trees)
    out = np.full((len(trees), width), -1, dtype=np.int64)
    for row, tree in enumerate(trees):
        out[row, : len(tree.leaves)] = tree.leaves
    return out
