"""BehaviorTree.CPP v4 XML: export a tree, and read one back (with validation).

The exported file holds one ``<BehaviorTree ID="SwarmController">`` whose only child is
a ``<Sequence>`` of custom action nodes, one element per leaf, named by the CamelCase
action (``<Aggregation name="aggregation" desired="{desired}"/>``), and a
``<TreeNodesModel>`` declaring each distinct action so that Groot can show and edit the
tree. Every action has one port, ``desired`` (``inout``, type ``Vector2D``), mapped to
the blackboard entry ``{desired}``: the C++ node adds its unit vector to it, which is the
Sequence's sum of SPEC §1. The host resets ``desired`` to (0, 0) before each tick.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from swarmrules.errors import InputError, excerpt, excerpts
from swarmrules.export._common import exportable
from swarmrules.trees import ACTIONS, Tree

__all__ = ["MAIN_TREE", "CAMEL_NAMES", "camel_name", "to_btcpp", "from_btcpp"]

MAIN_TREE = "SwarmController"
PORT = "desired"
PORT_TYPE = "Vector2D"
PORT_HELP = "the agent's desired motion; this action adds its unit vector to it"
CAMEL_NAMES: tuple[str, ...] = tuple(
    "".join(part.capitalize() for part in a.split("_")) for a in ACTIONS
)
_BY_CAMEL = {name: i for i, name in enumerate(CAMEL_NAMES)}


WORLD_SCRIPT = "world"  # the Script node that sets the world's blackboard entries
WORLD_ENTRIES = ("speed", "tick", "sensing", "radius")


def camel_name(action: int) -> str:
    """The node ID of an action: ``north_east`` -> ``NorthEast``."""
    return CAMEL_NAMES[action]


# ------------------------------------------------------------------------------ export
def to_btcpp(tree: Tree, robot: dict | None = None) -> str:
    """The tree as a pretty-printed BehaviorTree.CPP v4 XML document. ``robot`` (the
    observed world's speed, tick, sensing and radius, see ``World.robot_settings``) is
    written as a built-in ``<Script name="world">`` first in the Sequence, which sets
    those blackboard entries, so a robot runs the tree at the observed speed and range."""
    exportable(tree)
    root = ET.Element("root", BTCPP_format="4", main_tree_to_execute=MAIN_TREE)
    root.append(ET.Comment(f" swarmrules controller: {tree.text} "))
    if robot:
        root.append(ET.Comment(" " + world_comment(robot) + " "))
    root.append(_behavior_tree(tree, robot))
    root.append(_nodes_model(tree))
    ET.indent(root, space="  ")
    body = ET.tostring(root, encoding="unicode", short_empty_elements=True)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + body + "\n"


def world_comment(robot: dict) -> str:
    """One line: the world a robot should run the tree in, with units."""
    length = robot["length_unit"]
    return (
        f"world: speed {robot['speed']:.6g} {robot['speed_unit']}, tick {robot['tick']:.6g}"
        f" {robot['tick_unit']}, sensing {robot['sensing']:.6g} {length} edge to edge,"
        f" radius {robot['radius']:.6g} {length}"
    )


def _behavior_tree(tree: Tree, robot: dict | None = None) -> ET.Element:
    bt = ET.Element("BehaviorTree", ID=MAIN_TREE)
    seq = ET.SubElement(bt, "Sequence")
    if robot:
        code = "; ".join(f"{k}:={robot[k]!r}" for k in WORLD_ENTRIES)
        ET.SubElement(seq, "Script", name=WORLD_SCRIPT, code=code)
    for leaf in tree.leaves:
        ET.SubElement(seq, camel_name(leaf), {"name": ACTIONS[leaf], PORT: "{" + PORT + "}"})
    return bt


def _nodes_model(tree: Tree) -> ET.Element:
    model = ET.Element("TreeNodesModel")
    for leaf in sorted(set(tree.leaves)):
        action = ET.SubElement(model, "Action", ID=camel_name(leaf))
        port = ET.SubElement(action, "inout_port", name=PORT, type=PORT_TYPE)
        port.text = PORT_HELP
    return model


# ------------------------------------------------------------------------------ import
def from_btcpp(text: str | bytes) -> Tree:
    """Read a tree back from BehaviorTree.CPP XML (v4, or v3 without BTCPP_format).

    The main tree must be a single Sequence whose children are action nodes named by
    their CamelCase ID (``<NorthEast/>``) or written ``<Action ID="NorthEast"/>``.
    Anything else raises InputError saying what is wrong.
    """
    root = _parse(text)
    seq = _main_sequence(_main_tree(root))
    children = list(seq)
    if children and children[0].tag == "Script" and children[0].get("name") == WORLD_SCRIPT:
        children = children[1:]  # the world's settings, not an action
    leaves = tuple(_leaf(child) for child in children)
    if not leaves:
        raise InputError("the Sequence of the BehaviorTree.CPP file has no children")
    return Tree(leaves)


def _parse(text: str | bytes) -> ET.Element:
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise InputError(f"not an XML file: {exc}") from None
    if root.tag != "root":
        tag = excerpt(root.tag, quote=False)
        raise InputError(f"not a BehaviorTree.CPP file: top element is <{tag}>, not <root>")
    version = root.get("BTCPP_format", "4")
    if version not in ("3", "4"):
        raise InputError(f"BTCPP_format {excerpt(version)} is not supported (use 4)")
    return root


def _main_tree(root: ET.Element) -> ET.Element:
    trees = root.findall("BehaviorTree")
    if not trees:
        raise InputError("the BehaviorTree.CPP file holds no <BehaviorTree>")
    wanted = root.get("main_tree_to_execute")
    if wanted is None:
        if len(trees) > 1:
            raise InputError("several <BehaviorTree> and no main_tree_to_execute")
        return trees[0]
    for bt in trees:
        if bt.get("ID") == wanted:
            return bt
    raise InputError(f"main_tree_to_execute {excerpt(wanted)} names no <BehaviorTree>")


def _main_sequence(bt: ET.Element) -> ET.Element:
    children = list(bt)
    if len(children) != 1 or children[0].tag != "Sequence":
        found = excerpts(f"<{c.tag}>" for c in children)
        raise InputError(f"the main tree must hold exactly one <Sequence>, found {found}")
    return children[0]


def _leaf(node: ET.Element) -> int:
    generic = node.tag == "Action"
    node_id = node.get("ID", "") if generic else node.tag
    if node_id not in _BY_CAMEL:
        name = excerpt(node_id if generic else node.tag, quote=False)
        shown = f'<Action ID="{name}">' if generic else f"<{name}>"
        raise InputError(f"unknown node {shown}; the actions are: {', '.join(CAMEL_NAMES)}")
    if len(node):
        raise InputError(f"action node <{excerpt(node.tag, quote=False)}> must not have children")
    return _BY_CAMEL[node_id]
