"""One entry point per direction: ``export_tree`` writes any format, ``load_source`` reads
any input ``swarmrules export`` accepts.

Inputs (recognised by content, not by file name):

- an extraction's ``result.json``: a JSON object with ``leaves`` (action names) and/or
  ``tree`` (text form), and optionally ``sim`` (the simulated world, whose sensing is
  used by the py_trees export); with ``"grammar": "extended"`` (``extract --grammar
  extended``) its ``tree`` is of the extended grammar;
- a tree in our JSON, ``{"type": "sequence", "children": [...]}`` (nested, with
  Fallbacks and leaves such as ``"near_wall[1]"``, for the extended grammar);
- a BehaviorTree.CPP XML file (see ``btcpp.from_btcpp``, ``extended_io.node_from_btcpp``);
- a text file, or the argument itself, holding a tree in text form, e.g.
  ``sequence(aggregation, random)``, ``A R`` or ``fallback(alone[2], alignment[2])``.

A tree of the paper's grammar is read as a ``Tree`` (and exported exactly as before);
any other as an extended ``Node``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

from swarmrules.config import SimConfig
from swarmrules.errors import InputError, excerpt
from swarmrules.export._common import exportable
from swarmrules.export.btcpp import from_btcpp, to_btcpp
from swarmrules.export.dot import to_dot
from swarmrules.export.extended import camel, to_btcpp_extended, to_dot_extended
from swarmrules.export.extended_io import node_from_btcpp, node_from_json, node_json
from swarmrules.export.pytrees import Sensing, to_pytrees_script, to_pytrees_script_extended
from swarmrules.trees import Tree, parse_tree
from swarmrules.trees.extended import CONDITIONS, EXT_ACTIONS, Node, parse_node

__all__ = [
    "FORMATS",
    "parse_any_tree",
    "SUFFIXES",
    "Source",
    "export_tree",
    "to_json_text",
    "parse_source_text",
    "load_source",
]

FORMATS: tuple[str, ...] = ("btcpp", "pytrees", "json", "dot")
SUFFIXES: dict[str, str] = {
    ".xml": "btcpp",
    ".py": "pytrees",
    ".json": "json",
    ".dot": "dot",
    ".gv": "dot",
}
_EXTENDED_TAGS = tuple(camel(name) for name in (*EXT_ACTIONS[9:], *CONDITIONS))
_PATH = re.compile(r"[/\\]|\.[A-Za-z]\w*$")
MAX_INPUT_BYTES = 10_000_000  # a tree file is tiny; anything bigger is not one


@dataclass(frozen=True)
class Source:
    """What was read: the tree (a paper ``Tree`` or an extended ``Node``), and the
    simulated world when the input said."""

    tree: Tree | Node
    sim: SimConfig | None = None
    robot: dict | None = None  # the observed world's speed, tick, sensing, radius


# ------------------------------------------------------------------------------ export
def to_json_text(tree: Tree) -> str:
    """Our JSON (``Tree.to_json``), indented, with a final newline."""
    exportable(tree)
    return json.dumps(json.loads(tree.to_json()), indent=2) + "\n"


def export_tree(tree: Tree | Node, fmt: str, sim: Sensing = None, robot: dict | None = None) -> str:
    """The tree as text in ``fmt`` (one of ``FORMATS``); ``sim`` (the sensing ranges, see
    ``pytrees.sensing_ranges``; for an extended ``Node`` a SimConfig or None) is used by
    pytrees only; ``robot`` (the observed world, ``World.robot_settings``) by btcpp and
    pytrees."""
    if isinstance(tree, Node):
        return _export_node(tree, fmt, sim, robot)
    if fmt == "btcpp":
        return to_btcpp(tree, robot)
    if fmt == "pytrees":
        return to_pytrees_script(tree, sim, robot)
    if fmt == "json":
        return to_json_text(tree)
    if fmt == "dot":
        return to_dot(tree)
    raise InputError(f"unknown export format {fmt!r}; choose from {', '.join(FORMATS)}")


def _export_node(node: Node, fmt: str, sim: Sensing, robot: dict | None) -> str:
    if sim is not None and not isinstance(sim, SimConfig):
        raise InputError("an extended tree is exported in a SimConfig's world")
    if fmt == "btcpp":
        return to_btcpp_extended(node, robot)
    if fmt == "pytrees":
        return to_pytrees_script_extended(node, sim, robot)
    if fmt == "json":
        return json.dumps(node_json(node), indent=2) + "\n"
    if fmt == "dot":
        return to_dot_extended(node)
    raise InputError(f"unknown export format {fmt!r}; choose from {', '.join(FORMATS)}")


# ------------------------------------------------------------------------------ import
def load_source(arg: str | Path) -> Source:
    """Read a tree from a file, or take ``arg`` itself as a tree in text form."""
    path = Path(arg)
    if path.is_file():
        return parse_source_text(_read_text(path), origin=str(path))
    if path.exists():
        raise InputError(f"{path} is not a file")
    text = str(arg)
    try:
        return Source(parse_any_tree(text))
    except InputError as exc:
        if _PATH.search(text):  # a path separator or a file suffix: it was a path
            raise InputError(f"file not found: {text}") from None
        raise InputError(f"{excerpt(text, 60)} is neither a file nor a tree: {exc}") from None


_EXTENDED_WORDS = ("fallback", "[", *EXT_ACTIONS[9:], *CONDITIONS)


def parse_any_tree(text: str) -> Tree | Node:
    """A paper ``Tree`` when the text is one, else an extended ``Node``. When neither
    parses, the error is the paper parser's unless the text names extended nodes."""
    try:
        return parse_tree(text)
    except InputError as paper:
        try:
            return parse_node(text)
        except InputError:
            if any(word in text.lower() for word in _EXTENDED_WORDS):
                raise
            raise paper from None


def _read_text(path: Path) -> str:
    try:
        size = path.stat().st_size
        if size > MAX_INPUT_BYTES:
            raise InputError(f"{path} is too large ({size} bytes) to be a tree file")
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror or exc}") from None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise InputError(f"{path} is not a text file (a tree, result.json or XML)") from None


def parse_source_text(text: str, origin: str = "input") -> Source:
    """A tree from the content of a file: XML, JSON (result or tree) or tree text."""
    stripped = text.strip()
    if not stripped:
        raise InputError(f"{origin} is empty")
    if stripped.startswith("<"):
        return Source(_from_xml(stripped))
    if stripped.startswith(("{", "[")):
        return _from_json(stripped, origin)
    try:
        return Source(parse_any_tree(stripped))
    except InputError as exc:
        raise InputError(
            f"{origin} is not a tree (text, our JSON, result.json or BehaviorTree.CPP XML): {exc}"
        ) from None


def _from_xml(text: str) -> Tree | Node:
    """A paper tree's XML as before; else an extended tree's (Fallback, conditions)."""
    try:
        return from_btcpp(text)
    except InputError as paper:
        try:
            return node_from_btcpp(text)
        except InputError:
            if "<Fallback" in text or any(f"<{c}" in text for c in _EXTENDED_TAGS):
                raise
            raise paper from None


def _from_json(text: str, origin: str) -> Source:
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{origin} is not valid JSON: {exc}") from None
    except RecursionError:  # json recurses once per level of nesting
        raise InputError(f"{origin}: the JSON is nested too deeply to be a tree") from None
    if not isinstance(data, dict):
        raise InputError(f"{origin}: expected a JSON object (result.json or a tree)")
    if "type" in data and "children" in data:
        try:
            return Source(Tree.from_json(text))
        except InputError as paper:
            if data.get("type") != "fallback" and "[" not in text:
                raise paper from None
            return Source(node_from_json(data))
    if data.get("grammar", "paper") != "paper":
        return _extended_result(data, origin)
    if "leaves" in data or "tree" in data:
        robot = _result_robot(data.get("robot"), origin)
        return Source(_result_tree(data, origin), _result_sim(data.get("sim"), origin), robot)
    raise InputError(
        f"{origin}: a JSON object with neither 'leaves'/'tree' (result.json) "
        "nor 'type'/'children' (a tree)"
    )


def _extended_result(data: dict, origin: str) -> Source:
    """An ``extract --grammar extended`` result.json: ``tree`` of the extended grammar."""
    if data["grammar"] != "extended":
        raise InputError(f"{origin}: unknown grammar {excerpt(str(data['grammar']))}")
    if not isinstance(data.get("tree"), str):
        raise InputError(f"{origin}: 'tree' must be a tree of the extended grammar in text form")
    try:
        node = parse_node(data["tree"])
    except InputError as exc:
        raise InputError(f"{origin}: 'tree': {exc}") from None
    robot = _result_robot(data.get("robot"), origin)
    return Source(node, _result_sim(data.get("sim"), origin), robot)


def _result_tree(data: dict, origin: str) -> Tree:
    """The tree of a result.json: ``leaves`` and ``tree`` must agree when both exist."""
    trees = []
    if "leaves" in data:
        leaves = data["leaves"]
        if not isinstance(leaves, list) or not all(isinstance(x, str) for x in leaves):
            raise InputError(f"{origin}: 'leaves' must be a list of action names")
        trees.append(Tree.from_names(leaves))
    if "tree" in data:
        if not isinstance(data["tree"], str):
            raise InputError(f"{origin}: 'tree' must be a tree in text form")
        trees.append(parse_tree(data["tree"]))
    if len(trees) == 2 and trees[0] != trees[1]:
        raise InputError(f"{origin}: 'leaves' and 'tree' disagree")
    return trees[0]


def _result_robot(robot: object, origin: str) -> dict | None:
    """The ``robot`` settings of a result.json (speed, tick, sensing, radius), if any."""
    if robot is None:
        return None
    numbers = ("speed", "tick", "sensing", "radius")
    ok = isinstance(robot, dict) and all(
        isinstance(robot.get(k), int | float) and math.isfinite(robot[k]) for k in numbers
    )
    if not ok:
        raise InputError(f"{origin}: 'robot' must hold numbers {', '.join(numbers)}")
    units = ("speed_unit", "tick_unit", "length_unit")
    return {k: robot[k] for k in numbers} | {k: str(robot.get(k, "")) for k in units}


def _result_sim(sim: object, origin: str) -> SimConfig | None:
    """The SimConfig of a result.json's ``sim`` (written by ``config_dict``), if any."""
    if sim is None:
        return None
    if not isinstance(sim, dict):
        raise InputError(f"{origin}: 'sim' must be a JSON object")
    known = {f.name for f in dataclasses.fields(SimConfig)}
    values = {k: v for k, v in sim.items() if k in known}
    if values.get("perception_range", 0) is None:
        values["perception_range"] = math.inf
    try:
        if "arena" in values:
            values["arena"] = tuple(values["arena"])
        return SimConfig(**values)
    except InputError as exc:
        raise InputError(f"{origin}: 'sim': {exc}") from None
    except (TypeError, ValueError) as exc:
        raise InputError(f"{origin}: 'sim' is not a valid simulation config: {exc}") from None
