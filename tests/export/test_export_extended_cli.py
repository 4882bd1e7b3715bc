"""`swarmrules export` of extended-grammar trees: result.json of `extract --grammar
extended`, tree text, JSON and XML, in every format, and the error contract."""

import dataclasses
import importlib.util
import json
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

from swarmrules.config import SimConfig, config_dict
from swarmrules.export import export_tree, parse_source_text
from swarmrules.export.extended import to_btcpp_extended, to_dot_extended
from swarmrules.trees import parse_tree
from swarmrules.trees.extended import parse_node

TEXT = "fallback(sequence(near_wall[1], avoid_walls[1]), limit_turn[22.5], alignment[2])"
TREE = parse_node(TEXT)
TORUS = SimConfig(boundary="periodic", arena=(10.0, 10.0))


def one_error(code, out, err, match=""):
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2 and out == "", err
    assert len(lines) == 1 and lines[0].startswith("error:"), err
    assert match.lower() in lines[0].lower(), lines[0]


@pytest.fixture
def result_json(tmp_path, robot):
    """What `extract --grammar extended -o` writes, less what export does not read."""
    path = tmp_path / "result.json"
    record = {"grammar": "extended", "tree": TEXT, "fitness": 0.5, "sim": config_dict(TORUS)}
    path.write_text(json.dumps(record | {"robot": robot}))
    return path


@pytest.mark.parametrize("fmt", ["btcpp", "pytrees", "json", "dot"])
def test_every_format_from_tree_text(cli, fmt):
    code, out, err = cli("export", TEXT, "--format", fmt)
    assert code == 0, err
    assert out == export_tree(TREE, fmt)
    if fmt in ("json", "btcpp"):  # they read back to the same tree
        assert parse_source_text(out).tree == TREE


def test_xml_and_dot_are_the_extended_writers(cli):
    assert cli("export", TEXT, "--format", "btcpp")[1] == to_btcpp_extended(TREE)
    assert cli("export", TEXT, "--format", "dot")[1] == to_dot_extended(TREE)


def test_paper_trees_are_exported_exactly_as_before(cli):
    code, out, _ = cli("export", "sequence(aggregation, random)", "--format", "btcpp")
    assert code == 0 and out == export_tree(parse_tree("A R"), "btcpp")
    assert "<Fallback" not in out and "TreeNodesModel" in out


def test_result_json_carries_the_world_into_xml_and_script(cli, result_json, tmp_path):
    code, xml, err = cli("export", result_json, "--format", "btcpp")
    assert code == 0, err
    seq = ET.fromstring(xml).find("BehaviorTree/Sequence")
    assert seq[0].tag == "Script" and seq[1].tag == "Fallback"
    assert seq[0].get("code") == (
        "speed:=0.3; tick:=0.5; sensing:=0.1; radius:=0.05; scale:=0.15"
    )  # a step is 0.3 m/s x 0.5 s: d = 1 is 0.15 m
    path = tmp_path / "controller.xml"
    path.write_text(xml)
    code, back, _ = cli("export", path, "--format", "json")  # the Script is no node
    assert code == 0 and parse_source_text(back).tree == TREE
    code, script, _ = cli("export", result_json, "--format", "pytrees")
    assert "\nSPEED = 0.3\nTICK = 0.5\nSCALE = 0.15" in script
    # 10 model units x 0.05 m radius / the model's 0.25
    assert "\nARENA = (2.0, 2.0)\nPERIODIC = True\n" in script
    assert "\nSENSING = 0.2  #" in script  # 0.1 m edge to edge + 2 x 0.05 m


def load(path):
    spec = importlib.util.spec_from_file_location("exported_extended", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_script_runs_standalone_and_imports_only_py_trees(cli, tmp_path):
    path = tmp_path / "controller.py"
    code, _, err = cli("export", TEXT, "-o", path)
    assert code == 0, err
    script = path.read_text()
    imports = sorted({ln for ln in script.splitlines() if ln.startswith(("import ", "from "))})
    assert imports == ["from __future__ import annotations", "import math", "import py_trees",
                       "import random"]  # fmt: skip
    run = subprocess.run([sys.executable, "-I", str(path)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert "alignment[2]" in run.stdout and "SUCCESS" in run.stdout


def test_script_controller_ticks_like_the_library_one(tmp_path):
    from swarmrules.export.pytrees import build_pytrees_extended, to_pytrees_script_extended

    path = tmp_path / "controller.py"
    path.write_text(to_pytrees_script_extended(TREE, TORUS))
    script = load(path).build(namespace="/script")
    library = build_pytrees_extended(TREE, TORUS, namespace="/library")
    others, facing = [(9.6, 5.0), (1.0, 5.5), (4.0, 4.0)], [(0, 1), (1, 0), (-1, 0)]
    for position in [(0.3, 5.0), (5.0, 5.0), (9.9, 9.9)]:
        got = script.tick_agent(position, others, (1.0, 0.0), facing, 0.5)
        want = library.tick_agent(position, others, (1.0, 0.0), facing, 0.5)
        assert got[1] == want[1] and got[0].value == want[0].value


def test_sensing_and_radius_change_the_default_world(cli):
    code, out, _ = cli("export", TEXT, "--format", "pytrees", "--sensing", 0.3, "--radius", 0.1)
    assert code == 0 and "\nSENSING = 0.5  #" in out and "\nSCALE = 1.0" in out
    code, out, err = cli("export", TEXT, "--format", "pytrees", "--sensing-distance", 2)
    assert code == 0 and "\nSENSING = 2.0  #" in out and "deprecated" in err


def test_json_of_a_paper_tree_is_the_paper_json(cli):
    code, out, _ = cli("export", "sequence(aggregation, random)", "--format", "json")
    assert json.loads(out) == {"type": "sequence", "children": ["aggregation", "random"]}


@pytest.mark.parametrize(
    ("content", "match"),
    [
        ('{"grammar": "extended", "tree": "fallback(flying[1])"}', "unknown node 'flying'"),
        ('{"grammar": "extended", "tree": "near_wall[5]"}', "not one of 1, 2, 3, 4, 8, 16"),
        ('{"grammar": "extended"}', "'tree' must be"),
        ('{"grammar": "cellular", "tree": "A"}', "unknown grammar"),
        ('{"grammar": "extended", "tree": "alone[1]", "sim": {"radius": -1}}', "radius"),
        ('{"type": "fallback", "children": []}', "non-empty list"),
        ('{"type": "fallback", "children": ["alone[7]"]}', "not one of"),
        ('{"type": "fallback", "children": [{"type": "loop", "children": ["A"]}]}', "loop"),
        ("<root><BehaviorTree><Fallback><Fly/></Fallback></BehaviorTree></root>", "<fly>"),
        ("<root><BehaviorTree><Fallback><NearWall/></Fallback></BehaviorTree></root>", "d"),
        ('<root><BehaviorTree><Fallback><Alone d="x"/></Fallback></BehaviorTree></root>', "numb"),
        ("fallback(alone[2], ", "expected ')'"),
    ],
)
def test_bad_extended_inputs(cli, tmp_path, content, match):
    path = tmp_path / "input.txt"
    path.write_text(content)
    target = tmp_path / "out.py"
    code, out, err = cli("export", path, "--format", "pytrees", "-o", target)
    one_error(code, out, err, match)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["input.txt"]


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["fallback(alone[5], stop)", "--format", "json"], "not one of 1, 2, 3, 4, 8, 16"),
        (["fallback(alone, stop)", "--format", "json"], "takes 1 parameter"),
        (["alone[2]", "--format", "pytrees", "--sensing", "-1"], "positive"),
        (["ext/result.json", "--format", "json"], "not found"),
    ],
)
def test_bad_extended_arguments(cli, tmp_path, monkeypatch, args, match):
    monkeypatch.chdir(tmp_path)
    one_error(*cli("export", *args), match)
    assert list(tmp_path.iterdir()) == []


def test_world_of_the_script_is_the_simulator_world():
    """Without a result the tree runs in SimConfig(): 8 x 8 m walls, model units."""
    script = export_tree(TREE, "pytrees", dataclasses.replace(SimConfig(), sensing=0.2))
    assert "\nARENA = (8.0, 8.0)\nPERIODIC = False\n" in script
    assert "\nSENSING = 0.7  #" in script
