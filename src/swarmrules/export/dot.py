"""Graphviz dot: the Sequence node above its leaves, drawn left to right in tick order."""

from __future__ import annotations

from swarmrules.export._common import exportable
from swarmrules.trees import Tree

__all__ = ["to_dot"]


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def to_dot(tree: Tree) -> str:
    """A ``digraph``: node ``sequence`` (label "→"), one box per leaf, one edge per leaf.

    ``ordering=out`` makes dot keep the children in tick order.
    """
    exportable(tree)
    lines = [
        "digraph SwarmController {",
        f"  label={_quote(tree.text)};",
        "  labelloc=t;",
        "  ordering=out;",
        '  node [fontname="Helvetica"];',
        '  sequence [label="→", shape=box, style="rounded,bold", tooltip="Sequence"];',
    ]
    for k, name in enumerate(tree.names):
        lines.append(f"  leaf{k} [label={_quote(name)}, shape=box];")
    for k in range(len(tree.leaves)):
        lines.append(f"  sequence -> leaf{k};")
    lines.append("}")
    return "\n".join(lines) + "\n"
