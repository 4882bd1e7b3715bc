"""The extended grammar (issue 12): nested Sequence / Fallback, condition leaves reading
local sensing, and actions beyond the paper's nine (docs/model.md, "The extended grammar").

A node is an immutable ``Node``: a composite (``sequence`` / ``fallback``) with children,
or a leaf (an action or a condition) with its parameters from a small discrete set. The
paper's Sequence-of-k trees are the special case of one Sequence of paper actions, and
``from_paper`` / ``paper_tree`` convert between the two forms.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from swarmrules.errors import InputError, excerpt
from swarmrules.trees.actions import ACTIONS, N_ACTIONS, action_index
from swarmrules.trees.tree import Tree

__all__ = [
    "ACTION_PARAMS",
    "CONDITION_PARAMS",
    "EXT_ACTIONS",
    "CONDITIONS",
    "DISTANCES",
    "COUNTS",
    "ANGLES",
    "NOISES",
    "MOMENTA",
    "STOCHASTIC",
    "SEQ",
    "FB",
    "ACT",
    "COND",
    "Node",
    "parse_node",
    "from_paper",
    "paper_tree",
    "canonical",
    "encode_nodes",
    "random_node",
    "always_succeeds",
]

SEQ, FB, ACT, COND = 0, 1, 2, 3

# The small discrete parameter set: centre distances in steps (the distance an agent
# moves in one tick, speed x tick: 1 m in the paper's world), neighbour counts, angles
# in degrees (the noise's full width too).
DISTANCES = (1.0, 2.0, 3.0, 4.0, 8.0, 16.0)
COUNTS = (2, 3, 5)
ANGLES = (45.0, 90.0)
TURNS = (22.5, 45.0, 90.0)
NOISES = (15.0, 30.0, 60.0, 120.0)
MOMENTA = (0.5, 0.75, 0.9)  # inertia: the share of the last step kept

# Action codes: the paper's nine keep theirs (0..8); each further action names the kinds
# of its parameters ("d" distance, "a" angle).
EXT_ACTIONS: tuple[str, ...] = ACTIONS + (
    "alignment",
    "cohesion",
    "separation_within",
    "keep_heading",
    "stop",
    "avoid_walls",
    "limit_turn",
    "noise",
    "inertia",
)
ACTION_PARAMS: dict[str, tuple[str, ...]] = {name: () for name in ACTIONS} | {
    "alignment": ("d",),
    "cohesion": ("d",),
    "separation_within": ("d",),
    "keep_heading": (),
    "stop": (),
    "avoid_walls": ("d",),
    "limit_turn": ("t",),
    "noise": ("e",),
    "inertia": ("m",),
}
CONDITIONS: tuple[str, ...] = (
    "neighbour_within",
    "neighbours_at_least",
    "alone",
    "near_wall",
    "misaligned",
)
CONDITION_PARAMS: dict[str, tuple[str, ...]] = {
    "neighbour_within": ("d",),
    "neighbours_at_least": ("k", "d"),
    "alone": ("d",),
    "near_wall": ("d",),
    "misaligned": ("a", "d"),
}
_CHOICES = {"d": DISTANCES, "k": COUNTS, "a": ANGLES, "t": TURNS, "e": NOISES, "m": MOMENTA}
# Actions that change how the agent moves rather than adding a vector: executing one
# twice in a tick is executing it once.
MODIFIERS = ("stop", "limit_turn", "noise", "inertia")
# Leaves that read the random heading stream: a tree holding one is run several times.
STOCHASTIC = ("random", "noise")


@dataclass(frozen=True)
class Node:
    """kind: SEQ, FB, ACT or COND; name: the leaf's name ('' for composites). Derived
    values (text, size, depth, canonical form) are computed once per node object."""

    kind: int
    name: str = ""
    params: tuple[float, ...] = ()
    children: tuple[Node, ...] = ()

    @cached_property
    def text(self) -> str:
        if self.kind in (SEQ, FB):
            word = "sequence" if self.kind == SEQ else "fallback"
            return f"{word}({', '.join(c.text for c in self.children)})"
        if not self.params:
            return self.name
        return f"{self.name}[{','.join(_number(p) for p in self.params)}]"

    @cached_property
    def size(self) -> int:
        """Nodes in the tree, composites included."""
        return 1 + sum(c.size for c in self.children)

    @cached_property
    def depth(self) -> int:
        """0 for a leaf; a Sequence of leaves has depth 1."""
        return 1 + max((c.depth for c in self.children), default=-1)

    @cached_property
    def canonical(self) -> str:
        """The canonical text (``canonical``): the cache key of the search."""
        return canonical(self).text

    @cached_property
    def stochastic(self) -> bool:
        return self.name in STOCHASTIC or any(c.stochastic for c in self.children)

    def nodes(self) -> list[Node]:
        """Every node in preorder."""
        out = [self]
        for c in self.children:
            out.extend(c.nodes())
        return out

    def names(self) -> set[str]:
        return {n.name for n in self.nodes() if n.kind in (ACT, COND)}

    def __str__(self) -> str:
        return self.text


def _number(p: float) -> str:
    return str(int(p)) if float(p).is_integer() else f"{p:g}"


def leaf(name: str, *params: float) -> Node:
    """An action or a condition by name, its parameters checked against their set."""
    kinds = ACTION_PARAMS.get(name) if name in ACTION_PARAMS else CONDITION_PARAMS.get(name)
    if kinds is None:
        raise InputError(f"unknown node {excerpt(name)}; actions: {', '.join(EXT_ACTIONS)}; "
                         f"conditions: {', '.join(CONDITIONS)}")  # fmt: skip
    if len(params) != len(kinds):
        raise InputError(f"{name} takes {len(kinds)} parameter(s), got {len(params)}")
    for kind, value in zip(kinds, params, strict=True):
        if float(value) not in _CHOICES[kind]:
            raise InputError(
                f"{name}: parameter {_number(value)} is not one of "
                f"{', '.join(_number(v) for v in _CHOICES[kind])}"
            )
    return Node(COND if name in CONDITION_PARAMS else ACT, name, tuple(float(p) for p in params))


def sequence(*children: Node) -> Node:
    return Node(SEQ, children=tuple(children))


def fallback(*children: Node) -> Node:
    return Node(FB, children=tuple(children))


# ----------------------------------------------------------------------------- parsing
_TOKEN = re.compile(r"\s*(?:([A-Za-z_][A-Za-z0-9_\-]*)|([0-9]+(?:\.[0-9]*)?)|(.))")


def _tokens(text: str) -> list[str]:
    out = []
    for m in _TOKEN.finditer(text):
        tok = m.group(1) or m.group(2) or m.group(3)
        if tok and not tok.isspace():
            out.append(tok)
    return out


def parse_node(text: str) -> Node:
    """Parse ``sequence(near_wall[1], avoid_walls[1])``-style text; a bare comma list or a
    paper tree's text is a Sequence; leaf names as in ``EXT_ACTIONS`` / ``CONDITIONS``
    (the paper's short codes too)."""
    toks = _tokens(text)
    if not toks:
        raise InputError("empty tree")
    node, at = _parse(toks, 0)
    if at == len(toks) and node.kind in (SEQ, FB):
        return node
    node, at = _parse(["sequence", "(", *toks, ")"], 0)  # a bare list of children
    if at != len(toks) + 3:
        raise InputError("unexpected text after the tree")
    return node


def _expect(toks: list[str], at: int, what: str) -> int:
    if at >= len(toks) or toks[at] != what:
        raise InputError(f"expected {what!r} in the tree text")
    return at + 1


def _parse(toks: list[str], at: int) -> tuple[Node, int]:
    if at >= len(toks):
        raise InputError("the tree text ends too early")
    word = toks[at].lower().replace("-", "_")
    if word in ("sequence", "fallback") and at + 1 < len(toks) and toks[at + 1] == "(":
        at += 2
        children = []
        while True:  # children separated by commas or spaces
            if at >= len(toks):
                raise InputError("expected ')' in the tree text")
            child, at = _parse(toks, at)
            children.append(child)
            if toks[at : at + 1] == [","]:
                at += 1
            elif toks[at : at + 1] == [")"]:
                at += 1
                break
        return Node(SEQ if word == "sequence" else FB, children=tuple(children)), at
    index = action_index(word)
    name = ACTIONS[index] if index is not None else word
    at += 1
    params: list[float] = []
    if at < len(toks) and toks[at] == "[":
        at += 1
        while True:
            try:
                params.append(float(toks[at]))
            except (ValueError, IndexError):
                raise InputError(f"{name}: parameters must be numbers") from None
            at += 1
            if toks[at : at + 1] == [","]:
                at += 1
                continue
            at = _expect(toks, at, "]")
            break
    return leaf(name, *params), at


def from_paper(tree: Tree) -> Node:
    return sequence(*(leaf(ACTIONS[i]) for i in tree.leaves))


def paper_tree(node: Node) -> Tree | None:
    """The paper's Tree when ``node`` is one Sequence of paper actions, else None."""
    if node.kind != SEQ or any(c.kind != ACT or c.name not in ACTIONS for c in node.children):
        return None
    return Tree(tuple(ACTIONS.index(c.name) for c in node.children))


# ----------------------------------------------------------------------- canonical form
def always_succeeds(node: Node) -> bool:
    """Actions never fail, so neither does a Sequence of nodes that never fail, nor a
    Fallback holding one."""
    if node.kind == ACT:
        return True
    if node.kind == COND:
        return False
    if node.kind == SEQ:
        return all(always_succeeds(c) for c in node.children)
    return any(always_succeeds(c) for c in node.children)


def _acts(node: Node) -> bool:
    """Whether any action can run inside ``node``."""
    return node.kind == ACT or any(_acts(c) for c in node.children)


_CANCELLING = (("aggregation", "dispersion"), ("north_east", "south_west"),
               ("north_west", "south_east"))  # fmt: skip


def _segment(children: list[Node]) -> list[Node]:
    """A run of always-succeeding children of a Sequence: all of them run, in any order,
    so they are sorted; cancelling pairs of actions are removed and a modifier kept once."""
    acts = [c for c in children if c.kind == ACT]
    rest = [c for c in children if c.kind != ACT]
    for a, b in _CANCELLING:
        while any(c.name == a for c in acts) and any(c.name == b for c in acts):
            acts.remove(next(c for c in acts if c.name == a))
            acts.remove(next(c for c in acts if c.name == b))
    kept: list[Node] = []
    for c in acts:
        if not (c.name in MODIFIERS and c in kept):
            kept.append(c)
    return sorted(kept + rest, key=lambda c: c.text)


def _simplify(node: Node, root: bool) -> Node | None:
    """The canonical form of ``node``, or None when nothing of it has any effect."""
    if node.kind in (ACT, COND):
        return node
    kids: list[Node] = []
    for child in node.children:
        c = _simplify(child, False)
        if c is None:
            continue
        if c.kind == node.kind:  # a Sequence in a Sequence, a Fallback in a Fallback
            kids.extend(c.children)
        else:
            kids.append(c)
    if node.kind == FB:
        out: list[Node] = []
        for c in kids:
            if c.kind == COND and c in out:
                continue  # it failed already when it was first ticked
            out.append(c)
            if always_succeeds(c):
                break  # the children after it are never ticked
        kids = out
    else:
        kids = _sequence_children(kids)
    if root:
        while kids and not _acts(kids[-1]):
            kids.pop()  # the root's status is unused: trailing tests decide nothing
        if any(c.kind == ACT and c.name == "stop" for c in kids if always_succeeds(c)):
            first_fail = next((i for i, c in enumerate(kids) if not always_succeeds(c)), None)
            stops = [i for i, c in enumerate(kids) if c.kind == ACT and c.name == "stop"]
            if first_fail is None or stops[0] < first_fail:
                return Node(SEQ, children=(leaf("stop"),))
    if not kids:
        return None
    if len(kids) == 1 and not root:
        return kids[0]
    return Node(node.kind, children=tuple(kids))


def _sequence_children(kids: list[Node]) -> list[Node]:
    """Sorted runs of always-succeeding children; repeated conditions dropped."""
    out: list[Node] = []
    run: list[Node] = []
    for c in kids:
        if always_succeeds(c):
            run.append(c)
            continue
        if c.kind == COND and c in out:
            continue  # it succeeded already when it was first ticked; the run goes on
        out.extend(_segment(run))
        run = []
        out.append(c)
    out.extend(_segment(run))
    return out


def canonical(node: Node) -> Node:
    """``_canonical(node)``, kept on the node: the search asks for it again and again."""
    form = node.__dict__.get("_form")
    if form is None:
        form = _canonical(node)
        node.__dict__["_form"] = form  # a cache beside the frozen fields
    return form


def _canonical(node: Node) -> Node:
    """A minimal equivalent form: nested composites of one kind flattened, one-child
    composites replaced by their child, unreachable children dropped, the always-running
    runs of a Sequence sorted with cancelling pairs removed, repeated tests dropped. The
    root is always a composite; a tree that does nothing is ``sequence(stop)``."""
    if node.kind not in (SEQ, FB):
        node = Node(SEQ, children=(node,))
    out = _simplify(node, True)
    while out is not None and len(out.children) == 1:
        only = out.children[0]
        if only.kind in (ACT, COND):  # a one-leaf Fallback is a one-leaf Sequence
            return Node(SEQ, children=(only,))
        out = _simplify(only, True)  # a one-child root is its child
    if out is None:
        return Node(SEQ, children=(leaf("stop"),))
    return out


# ----------------------------------------------------------------------- numba arrays
def encode_nodes(node: Node, step: float = 1.0) -> np.ndarray:
    """The tree in preorder as float64 rows (kind, code, p0, p1, end), ``end`` being the
    index just after the node's subtree. Angles are given to the kernel in radians and
    distances in lengths: ``step`` (speed x tick) times their number of steps."""
    rows: list[list[float]] = []

    def visit(n: Node) -> None:
        at = len(rows)
        if n.kind in (ACT, COND):
            code = EXT_ACTIONS.index(n.name) if n.kind == ACT else CONDITIONS.index(n.name)
            kinds = ACTION_PARAMS[n.name] if n.kind == ACT else CONDITION_PARAMS[n.name]
            ps = [_kernel_value(k, p, step) for k, p in zip(kinds, n.params, strict=True)]
            ps += [0.0] * (2 - len(ps))
            rows.append([n.kind, code, ps[0], ps[1], at + 1])
            return
        rows.append([n.kind, -1, 0.0, 0.0, 0])
        for c in n.children:
            visit(c)
        rows[at][4] = len(rows)

    visit(node if node.kind in (SEQ, FB) else Node(SEQ, children=(node,)))
    return np.array(rows, dtype=np.float64)


def _kernel_value(kind: str, value: float, step: float) -> float:
    if kind in "ate":
        return math.radians(value)
    return value * step if kind == "d" else value


# --------------------------------------------------------------------- random trees
def _random_leaf(rng: np.random.Generator, actions, conditions, want_condition: bool) -> Node:
    pool = conditions if (want_condition and conditions) else actions
    name = pool[int(rng.integers(len(pool)))]
    kinds = CONDITION_PARAMS.get(name) or ACTION_PARAMS.get(name, ())
    params = [_CHOICES[k][int(rng.integers(len(_CHOICES[k])))] for k in kinds]
    return leaf(name, *params)


def random_node(
    rng: np.random.Generator,
    actions=EXT_ACTIONS,
    conditions=CONDITIONS,
    *,
    max_depth: int = 2,
    max_size: int = 6,
    condition_rate: float = 0.35,
) -> Node:
    """A random tree whose root is a composite: grow with depth <= max_depth and at most
    max_size nodes. Leaves are conditions with probability ``condition_rate``."""
    budget = [max_size - 1]

    def grow(depth: int, kind: int) -> Node:
        width = int(rng.integers(1, 4))
        children = []
        for _ in range(width):
            if budget[0] <= 0:
                break
            budget[0] -= 1
            if depth + 1 < max_depth and budget[0] >= 2 and rng.random() < 0.3:
                children.append(grow(depth + 1, FB if kind == SEQ else SEQ))
            else:
                children.append(
                    _random_leaf(rng, actions, conditions, rng.random() < condition_rate)
                )
        if not children:
            children.append(_random_leaf(rng, actions, conditions, False))
        return Node(kind, children=tuple(children))

    kind = SEQ if rng.random() < 0.6 else FB
    return grow(0, kind)


assert N_ACTIONS == 9
