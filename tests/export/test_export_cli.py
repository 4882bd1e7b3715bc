"""`swarmrules export`: inputs, formats, stdout versus -o, and the error contract."""

import json
import xml.etree.ElementTree as ET

import pytest

from swarmrules.config import SearchConfig, SimConfig
from swarmrules.export import FORMATS, export_tree, to_btcpp
from swarmrules.search.extract import ExtractionResult
from swarmrules.trees import parse_tree

TREE = parse_tree("sequence(aggregation, north_east, random)")


def assert_one_error(code, out, err, match=""):
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith("error:"), err
    assert "Traceback" not in err and out == ""
    assert match.lower() in lines[0].lower(), lines[0]


@pytest.fixture
def result_json(tmp_path):
    """A result.json as `extract -o` writes it (ExtractionResult.to_dict)."""
    result = ExtractionResult(
        tree=TREE,
        fitness=0.25,
        evaluations=10,
        cache_hits=0,
        runs=10,
        seconds=0.1,
        history=[],
        ranking=[(TREE, 0.25)],
        search=SearchConfig(),
        sim=SimConfig(sensing=0.2, perception_range=3.0),
    )
    path = tmp_path / "result.json"
    path.write_text(json.dumps(result.to_dict(), indent=2))
    return path


@pytest.mark.parametrize("fmt", FORMATS)
def test_stdout_and_file_hold_the_same_export(cli, tmp_path, fmt):
    code, out, err = cli("export", "A NE R", "--format", fmt)
    assert code == 0, err
    assert out == export_tree(TREE, fmt)
    target = tmp_path / f"tree.{fmt}"
    code, out2, err = cli("export", "A NE R", "--format", fmt, "-o", target)
    assert code == 0, err
    assert target.read_text(encoding="utf-8") == out
    assert out2.startswith(f"wrote {target}") and TREE.text in out2


@pytest.mark.parametrize(("suffix", "fmt"), [(".xml", "btcpp"), (".py", "pytrees"), (".gv", "dot")])
def test_format_from_output_suffix(cli, tmp_path, suffix, fmt):
    target = tmp_path / f"tree{suffix}"
    code, _, err = cli("export", "A NE R", "-o", target)
    assert code == 0, err
    assert target.read_text(encoding="utf-8") == export_tree(TREE, fmt)


def test_from_result_json(cli, result_json):
    code, out, err = cli("export", result_json, "--format", "btcpp")
    assert code == 0, err
    seq = ET.fromstring(out).find("BehaviorTree/Sequence")
    assert [leaf.tag for leaf in seq] == ["Aggregation", "NorthEast", "Random"]


def test_pytrees_takes_sensing_from_result(cli, result_json):
    code, out, _ = cli("export", result_json, "--format", "pytrees")
    assert code == 0
    assert "\nSENSING = 0.7\n" in out and "\nPERCEPTION = 3.0\n" in out
    code, out, _ = cli("export", result_json, "--format", "pytrees", "--sensing-distance", 2)
    assert "\nSENSING = 2.0\n" in out and "\nPERCEPTION = 3.0\n" in out
    code, out, _ = cli("export", "A", "--format", "pytrees")
    assert "\nSENSING = 1.0\n" in out and "\nPERCEPTION = math.inf\n" in out


def test_from_xml_and_json_files(cli, tmp_path):
    xml = tmp_path / "tree.xml"
    xml.write_text(to_btcpp(TREE))
    code, out, err = cli("export", xml, "--format", "json")
    assert code == 0, err
    tree_json = tmp_path / "tree.json"
    tree_json.write_text(out)
    code, back, err = cli("export", tree_json, "--format", "btcpp")
    assert code == 0, err
    assert back == xml.read_text()


def test_from_text_file(cli, tmp_path):
    path = tmp_path / "tree.txt"
    path.write_text("A ne RANDOM\n")
    code, out, _ = cli("export", path, "--format", "json")
    assert code == 0 and json.loads(out)["children"] == TREE.names


def test_help(cli):
    code, out, _ = cli("export", "--help")
    assert code == 0 and "--format" in out and "btcpp" in out


@pytest.mark.parametrize(
    ("name", "content", "match"),
    [
        ("garbage.bin", b"\x89PNG\r\n\x1a\n" + bytes(range(256)), "not a text file"),
        ("garbage.txt", b"hello world\n", "unknown action 'hello'"),
        ("empty.json", b"", "is empty"),
        ("blank.txt", b"  \n", "is empty"),
        ("broken.json", b'{"tree": ', "not valid json"),
        ("list.json", b'["aggregation"]', "expected a json object"),
        ("other.json", b'{"fitness": 1.0}', "neither"),
        ("bad_leaves.json", b'{"leaves": "A"}', "list of action names"),
        ("unknown.json", b'{"leaves": ["flocking"]}', "unknown action 'flocking'"),
        ("disagree.json", b'{"tree": "A", "leaves": ["dispersion"]}', "disagree"),
        ("bad_sim.json", b'{"tree": "A", "sim": {"radius": -1}}', "radius"),
        ("bad_arena.json", b'{"tree": "A", "sim": {"arena": 5}}', "sim"),
        ("tree.json", b'{"type": "selector", "children": ["A"]}', "type"),
        (
            "tree.xml",
            b"<root><BehaviorTree><Sequence><Fly/></Sequence></BehaviorTree></root>",
            "<fly>",
        ),
        ("broken.xml", b"<root><BehaviorTree>", "not an xml file"),
    ],
)
def test_bad_input_file(cli, tmp_path, name, content, match):
    path = tmp_path / name
    path.write_bytes(content)
    target = tmp_path / "out.xml"
    code, out, err = cli("export", path, "--format", "btcpp", "-o", target)
    assert_one_error(code, out, err, match)
    assert not target.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]  # no temporary left behind


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["missing/result.json", "--format", "json"], "not found"),
        (["result.json", "--format", "json"], "not found"),
        (["flocking", "--format", "json"], "unknown action 'flocking'"),
        (["A", "--format", "yaml"], "invalid choice"),
        (["A"], "give --format"),
        (["A", "-o", "{tmp}/tree.txt"], "give --format"),
        (["A", "--format", "json", "-o", "{tmp}/no/such/tree.json"], "does not exist"),
        (["A", "--format", "json", "-o", "{tmp}"], "folder"),
        (["{tmp}", "--format", "json"], "not a file"),
        (["A", "--format", "pytrees", "--sensing-distance", "-1"], "positive"),
    ],
)
def test_bad_arguments(cli, tmp_path, monkeypatch, args, match):
    monkeypatch.chdir(tmp_path)
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    code, out, err = cli("export", *args)
    assert_one_error(code, out, err, match)
    assert list(tmp_path.iterdir()) == []


def test_failed_export_keeps_an_existing_file(cli, tmp_path):
    target = tmp_path / "tree.json"
    target.write_text("old")
    code, out, err = cli("export", "flocking", "--format", "json", "-o", target)
    assert_one_error(code, out, err, "flocking")
    assert target.read_text() == "old"


def test_exports_carry_the_observed_world(cli, result_json, robot):
    data = json.loads(result_json.read_text())
    result_json.write_text(json.dumps(data | {"robot": robot}))
    code, out, err = cli("export", result_json, "--format", "btcpp")
    assert code == 0, err
    seq = ET.fromstring(out).find("BehaviorTree/Sequence")
    script = seq[0]
    assert script.tag == "Script" and script.get("name") == "world"
    assert script.get("code") == "speed:=0.3; tick:=0.5; sensing:=0.1; radius:=0.05"
    assert "speed 0.3 m/s, tick 0.5 s, sensing 0.1 m edge to edge" in out
    xml = result_json.with_suffix(".xml")
    xml.write_text(out)
    code, back, _ = cli("export", xml, "--format", "json")  # the Script is not an action
    assert code == 0 and parse_tree("A NE R").to_json() == json.dumps(json.loads(back))
    code, out, _ = cli("export", result_json, "--format", "pytrees")
    # separation senses centres within sensing + 2 radii = 0.2 m
    assert "\nSENSING = 0.2\n" in out and "\nSPEED = 0.3\nTICK = 0.5\n" in out
    code, out, _ = cli("export", result_json, "--format", "pytrees", "--sensing", 0.3)
    assert "\nSENSING = 0.4\n" in out and "\nSENSING_EDGE = 0.3\n" in out


def test_sensing_is_edge_to_edge_and_the_old_option_still_works(cli):
    code, out, _ = cli("export", "S", "--format", "pytrees", "--sensing", 0.5, "--radius", 0.1)
    assert code == 0 and "\nSENSING = 0.7\n" in out
    code, out, err = cli("export", "S", "--format", "pytrees", "--sensing-distance", 2)
    assert code == 0 and "\nSENSING = 2.0\n" in out
    assert "warning: --sensing-distance is deprecated" in err
