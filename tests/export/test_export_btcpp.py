"""BehaviorTree.CPP v4 XML: export, import, round trips and validation errors."""

import re
import xml.etree.ElementTree as ET

import pytest

from swarmrules.errors import InputError
from swarmrules.export import CAMEL_NAMES, from_btcpp, to_btcpp
from swarmrules.trees import ACTIONS, FAILING_LEAF, Tree, parse_tree, random_trees

ALL_NINE = Tree(tuple(range(len(ACTIONS))))
TREES = [ALL_NINE, parse_tree("A A A"), parse_tree("R")] + random_trees(
    11, 40, 5, cancelling_rule=False
)


def sequence_of(root: ET.Element) -> ET.Element:
    (bt,) = root.findall("BehaviorTree")
    (seq,) = list(bt)
    return seq


def test_camel_names():
    assert CAMEL_NAMES == (
        "Aggregation",
        "Dispersion",
        "Separation",
        "Clustering",
        "Random",
        "NorthEast",
        "NorthWest",
        "SouthEast",
        "SouthWest",
    )


def test_exported_xml_is_btcpp_v4():
    root = ET.fromstring(to_btcpp(parse_tree("A NE R")))
    assert root.tag == "root"
    assert root.get("BTCPP_format") == "4"
    assert root.get("main_tree_to_execute") == "SwarmController"
    assert root.find("BehaviorTree").get("ID") == "SwarmController"
    assert sequence_of(root).tag == "Sequence"


def test_exported_xml_starts_with_declaration_and_is_indented():
    text = to_btcpp(parse_tree("A NE"))
    assert text.startswith('<?xml version="1.0" encoding="UTF-8"?>\n<root ')
    assert "\n      <NorthEast " in text  # one leaf a line, indented under <Sequence>
    assert text.endswith("</root>\n")


@pytest.mark.parametrize("tree", TREES, ids=lambda t: t.codes)
def test_exported_xml_names_every_action_in_order(tree):
    seq = sequence_of(ET.fromstring(to_btcpp(tree)))
    assert [leaf.tag for leaf in seq] == [CAMEL_NAMES[i] for i in tree.leaves]
    assert [leaf.get("name") for leaf in seq] == tree.names
    assert all(leaf.get("desired") == "{desired}" and len(leaf) == 0 for leaf in seq)


def test_all_nine_actions_are_named():
    seq = sequence_of(ET.fromstring(to_btcpp(ALL_NINE)))
    assert {leaf.tag for leaf in seq} == set(CAMEL_NAMES)


@pytest.mark.parametrize("tree", TREES, ids=lambda t: t.codes)
def test_tree_nodes_model_declares_each_distinct_action_once(tree):
    model = ET.fromstring(to_btcpp(tree)).find("TreeNodesModel")
    ids = [node.get("ID") for node in model]
    assert all(node.tag == "Action" for node in model)
    assert sorted(ids) == sorted({CAMEL_NAMES[i] for i in tree.leaves})
    for node in model:
        (port,) = list(node)
        assert port.tag == "inout_port"
        assert port.get("name") == "desired" and port.get("type") == "Vector2D"
        assert "desired motion" in port.text


@pytest.mark.parametrize("tree", TREES, ids=lambda t: t.codes)
def test_round_trips_are_exact(tree):
    xml = to_btcpp(tree)
    assert from_btcpp(xml) == tree  # Tree -> XML -> Tree
    assert to_btcpp(from_btcpp(xml)) == xml  # XML -> Tree -> XML
    assert from_btcpp(xml.encode()) == tree


def test_import_hand_written_xml():
    xml = """<?xml version="1.0"?>
    <!-- written by hand, v3 style: no BTCPP_format -->
    <root main_tree_to_execute="Main">
      <BehaviorTree ID="Other"><Sequence><Random/></Sequence></BehaviorTree>
      <BehaviorTree ID="Main">
        <Sequence name="swarm">
          <Aggregation name="go to the others"/>
          <!-- a comment between leaves -->
          <Action ID="NorthEast" name="drift"/>
          <SouthWest/>
        </Sequence>
      </BehaviorTree>
    </root>"""
    assert from_btcpp(xml) == parse_tree("A NE SW")


def test_import_single_tree_without_main():
    xml = '<root BTCPP_format="4"><BehaviorTree ID="X"><Sequence><Separation/></Sequence>'
    assert from_btcpp(xml + "</BehaviorTree></root>") == parse_tree("S")


def bt(body: str, attrs: str = 'BTCPP_format="4"') -> str:
    return f'<root {attrs}><BehaviorTree ID="T">{body}</BehaviorTree></root>'


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("not xml at all", "not an XML file"),
        ("<root><BehaviorTree>", "not an XML file"),
        ("", "not an XML file"),
        ("<html><body/></html>", "not <root>"),
        ('<root BTCPP_format="4"/>', "no <BehaviorTree>"),
        (bt("<Sequence><Flocking/></Sequence>"), "unknown node <Flocking>"),
        (bt('<Sequence><Action ID="Flocking"/></Sequence>'), 'unknown node <Action ID="Flocking">'),
        (bt("<Sequence><aggregation/></Sequence>"), "unknown node"),
        (bt("<Fallback><Aggregation/></Fallback>"), "exactly one <Sequence>, found <Fallback>"),
        (bt(""), "exactly one <Sequence>, found nothing"),
        (bt("<Sequence><Random/></Sequence><Sequence><Random/></Sequence>"), "exactly one"),
        (bt("<Aggregation/>"), "exactly one <Sequence>"),
        (bt("<Sequence/>"), "no children"),
        (bt("<Sequence><Sequence><Random/></Sequence></Sequence>"), "unknown node <Sequence>"),
        (bt("<Sequence><Random><Random/></Random></Sequence>"), "must not have children"),
        (bt("<Sequence><Random/></Sequence>", 'BTCPP_format="5"'), "not supported"),
        (bt("<Sequence><Random/></Sequence>", 'main_tree_to_execute="Nope"'), "'Nope'"),
        (
            '<root><BehaviorTree ID="a"><Sequence><Random/></Sequence></BehaviorTree>'
            '<BehaviorTree ID="b"><Sequence><Random/></Sequence></BehaviorTree></root>',
            "no main_tree_to_execute",
        ),
    ],
)
def test_import_errors(text, match):
    with pytest.raises(InputError, match=re.escape(match)):
        from_btcpp(text)


def test_unknown_node_error_lists_the_actions():
    with pytest.raises(InputError) as info:
        from_btcpp(bt("<Sequence><Flocking/></Sequence>"))
    assert all(name in str(info.value) for name in CAMEL_NAMES)


def test_failing_leaf_is_not_exported():
    with pytest.raises(InputError, match="failing leaf"):
        to_btcpp(Tree((0, FAILING_LEAF)))
