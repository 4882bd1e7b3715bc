"""Exports of extended-grammar trees: BehaviorTree.CPP XML and dot."""

import xml.etree.ElementTree as ET

from swarmrules.export.extended import to_btcpp_extended, to_dot_extended
from swarmrules.trees.extended import parse_node

TREE = parse_node(
    "fallback(sequence(neighbours_at_least[3,2], alignment[2]), "
    "sequence(near_wall[1], avoid_walls[1], stop), limit_turn[45])"
)


def test_btcpp_holds_fallback_conditions_ports_and_their_model():
    root = ET.fromstring(to_btcpp_extended(TREE))
    main = root.find("BehaviorTree")
    assert main.get("ID") == "SwarmController"
    fb = main[0]
    assert fb.tag == "Fallback" and [c.tag for c in fb] == ["Sequence", "Sequence", "LimitTurn"]
    cond = fb[0][0]
    assert cond.tag == "NeighboursAtLeast" and cond.get("k") == "3" and cond.get("d") == "2"
    assert fb[0][1].get("desired") == "{desired}" and fb[1][2].get("stop") == "{stop}"
    assert fb[2].get("t") == "45" and fb[2].get("max_turn") == "{max_turn}"
    model = {el.get("ID"): el for el in root.find("TreeNodesModel")}
    assert model["NeighboursAtLeast"].tag == "Condition"
    assert [p.get("name") for p in model["NeighboursAtLeast"]] == ["k", "d"]
    assert model["Alignment"].tag == "Action"
    assert {p.get("name") for p in model["Alignment"]} == {"d", "desired"}
    assert sorted(model) == sorted(
        ["NeighboursAtLeast", "Alignment", "NearWall", "AvoidWalls", "Stop", "LimitTurn"]
    )


def test_dot_draws_every_node_once_in_tick_order():
    dot = to_dot_extended(TREE)
    assert dot.count("->") == TREE.size - 1
    assert 'label="?"' in dot and dot.count('label="→"') == 2
    assert 'n_0_0 [label="neighbours_at_least[3,2]", shape=ellipse]' in dot


def test_noise_is_a_modifier_with_its_width_port():
    root = ET.fromstring(to_btcpp_extended(parse_node("sequence(alignment[3], noise[30])")))
    noise = root.find("BehaviorTree")[0][1]
    assert noise.tag == "Noise" and noise.get("e") == "30" and noise.get("noise") == "{noise}"
    model = {el.get("ID"): el for el in root.find("TreeNodesModel")}
    assert [p.get("name") for p in model["Noise"]] == ["e", "noise"]
    assert "steps" in model["Alignment"].find("input_port").text
