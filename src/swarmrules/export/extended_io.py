"""Extended-grammar trees in our JSON, and read back from JSON and BehaviorTree.CPP XML.

JSON: a composite is ``{"type": "sequence" | "fallback", "children": [...]}``, a leaf
its text form (``"near_wall[1]"``, ``"alignment[2]"``, ``"random"``), so a tree of the
paper's grammar has exactly the paper's JSON. XML: what ``to_btcpp_extended`` writes
(``<Sequence>``/``<Fallback>``, leaves by CamelCase ID with their parameters as
attributes, or ``<Action ID=…>``/``<Condition ID=…>``); ports and names are ignored.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from swarmrules.errors import InputError, excerpt
from swarmrules.export.btcpp import WORLD_SCRIPT, _main_tree, _parse
from swarmrules.export.extended import camel
from swarmrules.trees.extended import (
    ACTION_PARAMS,
    CONDITION_PARAMS,
    FB,
    SEQ,
    Node,
    leaf,
    parse_node,
)

__all__ = ["node_json", "node_from_json", "node_from_btcpp"]

_KINDS = {"sequence": SEQ, "fallback": FB}
_BY_CAMEL = {camel(n): n for n in (*ACTION_PARAMS, *CONDITION_PARAMS)}
MAX_DEPTH = 60  # deeper trees are refused (the simulator takes up to 63 levels)


def node_json(node: Node) -> dict | str:
    """The tree as JSON-ready data: composites as objects, leaves as their text."""
    if node.kind in (SEQ, FB):
        word = "sequence" if node.kind == SEQ else "fallback"
        return {"type": word, "children": [node_json(c) for c in node.children]}
    return node.text


def node_from_json(data: object, depth: int = 0) -> Node:
    """The tree of ``node_json``'s data; InputError says what is wrong."""
    if depth > MAX_DEPTH:
        raise InputError(f"the tree is nested deeper than {MAX_DEPTH} levels")
    if isinstance(data, str):
        return _leaf_text(data)
    if not isinstance(data, dict) or set(data) != {"type", "children"}:
        raise InputError("a tree node must be a leaf's text or {'type', 'children'}")
    kind, children = data["type"], data["children"]
    if kind not in _KINDS:
        raise InputError(f"unknown node type {excerpt(str(kind))}; use sequence or fallback")
    if not isinstance(children, list) or not children:
        raise InputError(f"a {kind} needs a non-empty list of children")
    return Node(_KINDS[kind], children=tuple(node_from_json(c, depth + 1) for c in children))


def _leaf_text(text: str) -> Node:
    node = parse_node(text)
    if len(node.children) != 1 or node.children[0].children:
        raise InputError(f"{excerpt(text)} is not one leaf")
    return node.children[0]


def node_from_btcpp(text: str | bytes) -> Node:
    """An extended tree read back from BehaviorTree.CPP XML: the main tree's one child
    (a composite, or a leaf: a one-leaf Sequence), the world's Script skipped."""
    children = list(_main_tree(_parse(text)))
    if len(children) != 1:
        raise InputError(f"the main tree must hold exactly one node, found {len(children)}")
    top = children[0]
    if top.tag == "Sequence" and len(top) == 2 and _is_world(top[0]):
        top = top[1]  # the Sequence that only puts the world's Script first
    node = _element(top, 0)
    return node if node.kind in (SEQ, FB) else Node(SEQ, children=(node,))


def _is_world(el: ET.Element) -> bool:
    return el.tag == "Script" and el.get("name") == WORLD_SCRIPT


def _element(el: ET.Element, depth: int) -> Node:
    if depth > MAX_DEPTH:
        raise InputError(f"the tree is nested deeper than {MAX_DEPTH} levels")
    if el.tag in ("Sequence", "Fallback"):
        kids = [_element(c, depth + 1) for c in el if not _is_world(c)]
        if not kids:
            raise InputError(f"<{el.tag}> has no children")
        return Node(SEQ if el.tag == "Sequence" else FB, children=tuple(kids))
    node_id = el.get("ID", "") if el.tag in ("Action", "Condition") else el.tag
    if node_id not in _BY_CAMEL:
        shown = excerpt(node_id, quote=False)
        raise InputError(
            f"unknown node <{shown}>; the nodes are Sequence, Fallback and "
            f"{', '.join(sorted(_BY_CAMEL))}"
        )
    if len(el):
        raise InputError(f"leaf node <{excerpt(node_id, quote=False)}> must not have children")
    name = _BY_CAMEL[node_id]
    kinds = ACTION_PARAMS.get(name, CONDITION_PARAMS.get(name, ()))
    missing = [k for k in kinds if el.get(k) is None]
    if missing:
        raise InputError(f"<{node_id}> needs the parameter(s) {', '.join(missing)}")
    try:
        values = [float(el.get(k)) for k in kinds]
    except ValueError:
        raise InputError(f"<{node_id}>: parameters must be numbers") from None
    return leaf(name, *values)
