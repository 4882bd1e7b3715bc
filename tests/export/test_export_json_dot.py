"""Our JSON (exact round trips) and Graphviz dot (well formed, one box per leaf)."""

import json
import re
import shutil
import subprocess

import pytest

from swarmrules.errors import InputError
from swarmrules.export import export_tree, parse_source_text, to_dot, to_json_text
from swarmrules.trees import FAILING_LEAF, Tree, parse_tree, random_trees

RANDOM = [t for leaves in (1, 2, 3, 6, 9) for t in random_trees(leaves, 60, leaves)]


# -------------------------------------------------------------------------------- json
def test_json_is_our_tree_json_pretty():
    text = to_json_text(parse_tree("A NE R"))
    assert text.endswith("}\n") and "\n  " in text
    assert json.loads(text) == {
        "type": "sequence",
        "children": ["aggregation", "north_east", "random"],
    }
    assert json.loads(text) == json.loads(parse_tree("A NE R").to_json())


def test_json_round_trip_is_exact_for_random_trees():
    for tree in RANDOM:
        text = to_json_text(tree)
        back = parse_source_text(text).tree
        assert back == tree  # same leaves in the same order
        assert Tree.from_json(text) == tree
        assert to_json_text(back) == text


def test_json_round_trip_through_other_formats():
    for tree in RANDOM[:50]:
        via_xml = parse_source_text(export_tree(tree, "btcpp")).tree
        assert to_json_text(via_xml) == to_json_text(tree)


def test_json_of_failing_leaf_is_refused():
    with pytest.raises(InputError, match="failing leaf"):
        to_json_text(Tree((FAILING_LEAF,)))


# --------------------------------------------------------------------------------- dot
NODE = re.compile(r"^  (\w+) \[(.*)\];$")
EDGE = re.compile(r"^  (\w+) -> (\w+);$")
LABEL = re.compile(r'label="((?:[^"\\]|\\.)*)"')


def parse_dot(text: str) -> tuple[dict[str, str], list[tuple[str, str]]]:
    """Nodes {id: label} and edges of the dot this module writes; fails on anything else."""
    lines = text.splitlines()
    assert lines[0] == "digraph SwarmController {" and lines[-1] == "}"
    assert text.endswith("}\n") and text.count("{") == text.count("}")
    nodes, edges = {}, []
    for line in lines[1:-1]:
        if m := EDGE.match(line):
            edges.append(m.groups())
        elif (m := NODE.match(line)) and m.group(1) not in ("node", "edge", "graph"):
            nodes[m.group(1)] = LABEL.search(m.group(2)).group(1)
        else:
            assert re.match(r"^  [\w ]+(=|\[).*;$", line), line  # graph attribute
    return nodes, edges


@pytest.mark.parametrize("tree", [parse_tree("A"), parse_tree("A NE R A")] + RANDOM[::25])
def test_dot_counts_nodes_and_edges(tree):
    nodes, edges = parse_dot(to_dot(tree))
    leaves = len(tree.leaves)
    assert len(nodes) == leaves + 1 and len(edges) == leaves
    assert nodes["sequence"] == "→"
    assert edges == [("sequence", f"leaf{k}") for k in range(leaves)]
    assert [nodes[f"leaf{k}"] for k in range(leaves)] == tree.names
    assert "ordering=out;" in to_dot(tree)


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz is not installed")
def test_graphviz_accepts_the_dot(tmp_path):
    result = subprocess.run(
        ["dot", "-Tsvg"], input=to_dot(parse_tree("A NE R")), capture_output=True, text=True
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.count('<g id="node') == 4
