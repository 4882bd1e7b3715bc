"""Exports of extended-grammar trees (issue 12): BehaviorTree.CPP v4 XML with Fallback,
condition nodes and their parameter ports, and Graphviz dot.

XML: composites are the built-in ``<Sequence>`` and ``<Fallback>``; each leaf is a
custom node named by its CamelCase ID, its parameters as input ports (``d`` in steps,
the distance moved in one tick; ``k``; angles ``a`` / ``t`` / ``e`` in degrees), and
declared in ``<TreeNodesModel>``
(``<Condition>`` or ``<Action>``, with every port typed and documented). Vector actions
add their unit vector to ``{desired}`` as in the paper export; ``Stop`` sets ``{stop}``;
``LimitTurn`` lowers ``{max_turn}``; ``Noise`` and ``Inertia`` raise ``{noise}`` and
``{inertia}``. The host resets the five before each tick, then moves a full step along
``desired`` unless ``stop`` is set or it is shorter than 1e-9, turned by a uniform angle
within +-noise/2, then to at most ``max_turn`` from the heading; with inertia it moves
inertia x its last step + (1 - inertia) x that (docs/model.md, "A tick").
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from swarmrules.export.btcpp import (
    MAIN_TREE,
    PORT,
    PORT_HELP,
    PORT_TYPE,
    WORLD_ENTRIES,
    WORLD_SCRIPT,
    world_comment,
)
from swarmrules.export.dot import _quote
from swarmrules.trees.extended import (
    ACT,
    ACTION_PARAMS,
    COND,
    CONDITION_PARAMS,
    FB,
    SEQ,
    Node,
    _number,
)

__all__ = ["camel", "to_btcpp_extended", "to_dot_extended"]

_PORT_HELP = {
    "d": ("double", "range: centre-to-centre distance in steps (speed x tick)"),
    "k": ("int", "the least number of neighbours"),
    "a": ("double", "angle (degrees)"),
    "t": ("double", "the largest turn per tick (degrees)"),
    "e": ("double", "noise width (degrees): a uniform turn within +-e/2"),
    "m": ("double", "the share of the last step kept (inertia)"),
}
_MODIFIER_PORTS = {
    "stop": ("output_port", "stop", "bool", "set: the agent does not move this tick"),
    "limit_turn": ("inout_port", "max_turn", "double", "lowered to t: the turn bound"),
    "noise": ("inout_port", "noise", "double", "raised to e: the noise width"),
    "inertia": ("inout_port", "inertia", "double", "raised to m: the share kept"),
}


def camel(name: str) -> str:
    return "".join(part.capitalize() for part in name.split("_"))


def _element(parent: ET.Element, node: Node) -> None:
    if node.kind in (SEQ, FB):
        el = ET.SubElement(parent, "Sequence" if node.kind == SEQ else "Fallback")
        for child in node.children:
            _element(el, child)
        return
    kinds = ACTION_PARAMS[node.name] if node.kind == ACT else CONDITION_PARAMS[node.name]
    attrs = {"name": node.name}
    attrs |= {k: _number(v) for k, v in zip(kinds, node.params, strict=True)}
    if node.name in _MODIFIER_PORTS:
        port = _MODIFIER_PORTS[node.name][1]
        attrs[port] = "{" + port + "}"
    elif node.kind == ACT:
        attrs[PORT] = "{" + PORT + "}"
    ET.SubElement(parent, camel(node.name), attrs)


def _model(node: Node) -> ET.Element:
    model = ET.Element("TreeNodesModel")
    leaves = sorted({(n.kind, n.name) for n in node.nodes() if n.kind in (ACT, COND)})
    for kind, name in leaves:
        el = ET.SubElement(model, "Condition" if kind == COND else "Action", ID=camel(name))
        kinds = ACTION_PARAMS[name] if kind == ACT else CONDITION_PARAMS[name]
        for k in kinds:
            type_, help_ = _PORT_HELP[k]
            ET.SubElement(el, "input_port", name=k, type=type_).text = help_
        if name in _MODIFIER_PORTS:
            tag, port, type_, help_ = _MODIFIER_PORTS[name]
            ET.SubElement(el, tag, name=port, type=type_).text = help_
        elif kind == ACT:
            ET.SubElement(el, "inout_port", name=PORT, type=PORT_TYPE).text = PORT_HELP
    return model


def to_btcpp_extended(node: Node, robot: dict | None = None) -> str:
    """The tree as a BehaviorTree.CPP v4 XML document. ``robot`` (the observed world,
    ``World.robot_settings``) is written as a ``<Script name="world">`` first in a
    Sequence around the tree, setting ``speed``, ``tick``, ``sensing``, ``radius`` and
    ``scale`` (the length of a step, speed x tick: ``d`` is in steps, multiply it by it)."""
    root = ET.Element("root", BTCPP_format="4", main_tree_to_execute=MAIN_TREE)
    root.append(ET.Comment(f" swarmrules controller (extended grammar): {node.text} "))
    bt = ET.SubElement(root, "BehaviorTree", ID=MAIN_TREE)
    if robot:
        scale = float(robot["speed"]) * float(robot["tick"])
        root.insert(1, ET.Comment(f" {world_comment(robot)}; d x {scale:.6g} in the world "))
        bt = ET.SubElement(bt, "Sequence")
        code = "; ".join(f"{k}:={robot[k]!r}" for k in WORLD_ENTRIES) + f"; scale:={scale!r}"
        ET.SubElement(bt, "Script", name=WORLD_SCRIPT, code=code)
    _element(bt, node)
    root.append(_model(node))
    ET.indent(root, space="  ")
    body = ET.tostring(root, encoding="unicode", short_empty_elements=True)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + body + "\n"


def to_dot_extended(node: Node) -> str:
    """A ``digraph``: composites drawn "→" (Sequence) and "?" (Fallback), conditions as
    ellipses, actions as boxes, children in tick order."""
    lines = [
        "digraph SwarmController {",
        f"  label={_quote(node.text)};",
        "  labelloc=t;",
        "  ordering=out;",
        '  node [fontname="Helvetica"];',
    ]
    edges: list[str] = []

    def visit(n: Node, ident: str) -> None:
        if n.kind in (SEQ, FB):
            label, tip = ("→", "Sequence") if n.kind == SEQ else ("?", "Fallback")
            lines.append(
                f'  {ident} [label="{label}", shape=box, style="rounded,bold", tooltip="{tip}"];'
            )
            for k, child in enumerate(n.children):
                sub = f"{ident}_{k}"
                edges.append(f"  {ident} -> {sub};")
                visit(child, sub)
            return
        shape = "ellipse" if n.kind == COND else "box"
        lines.append(f"  {ident} [label={_quote(n.text)}, shape={shape}];")

    visit(node, "n")
    return "\n".join(lines + edges + ["}"]) + "\n"
