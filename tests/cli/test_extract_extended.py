"""`extract` under its default, the extended grammar: the same verdict, fidelity, report
and record keys as the paper grammar, and its own errors before any work."""

import json

import pytest

from swarmrules.report.html import EXTENDED_FIGURES

QUICK = ("--generations", 2, "--population", 10, "--polish", 0, "--confidence-seeds", 3)


@pytest.fixture(scope="module")
def paper_swarm(tmp_path_factory):
    """A deterministic swarm of the paper's grammar (A NE), 10 agents, 30 ticks."""
    from swarmrules.cli.main import main

    path = tmp_path_factory.mktemp("ext") / "obs.npz"
    assert main(["simulate", "A NE", "--agents", "10", "--ticks", "30", "-o", str(path)]) == 0
    return path


def test_the_default_is_the_extended_grammar_with_verdict_and_report(cli, paper_swarm, tmp_path):
    out = tmp_path / "res"
    code, stdout, err = cli("extract", paper_swarm, "--json", "-o", out, *QUICK)
    assert code == 0, err
    record = json.loads(stdout)
    assert record["grammar"] == "extended"
    # a swarm of the paper's grammar gets its paper tree, in both notations
    assert record["tree"] == "sequence(aggregation, north_east)" and record["fitness"] == 0.0
    assert record["paper_tree"] == record["tree"] and record["codes"] == "A-NE"
    assert record["leaves"] == ["aggregation", "north_east"]
    # it replays the observation exactly: the fidelity says so, and nothing as simple ties
    assert record["fidelity"]["level"] == "exact" and record["verdict"] == "unique"
    assert record["fidelity_one_run"]["level"] == "exact"
    assert record["verdict_kind"] == "unique"
    assert record["alternatives"][0]["tree"] == record["tree"]
    assert record["alternatives"][0]["complexity"] == 3
    assert {c["channel"] for c in record["fidelity"]["channels"]} == set(record["channels"])
    saved = json.loads((out / "result.json").read_text())
    assert saved["verdict"] == record["verdict"] and saved["fidelity"] == record["fidelity"]
    for name in ("report.html", "controller.xml", "tree.dot", "observation.npz"):
        assert (out / name).exists(), name
    assert {p.stem for p in out.glob("*.png")} == set(EXTENDED_FIGURES)
    page = (out / "report.html").read_text()
    assert "<h2>Fit against complexity</h2>" in page and "In the paper's grammar" in page
    assert "On one run from frame 1 (no windows): exact" in page
    assert "windows of 3 ticks" in page and "<td>persistence</td>" in page


def test_one_vocabulary_with_the_paper_grammar(cli, paper_swarm):
    code, stdout, err = cli("extract", paper_swarm, "--json", *QUICK)
    assert code == 0, err
    extended = json.loads(stdout)
    code, stdout, err = cli("extract", paper_swarm, "--json", *QUICK, "--grammar", "paper")
    assert code == 0, err
    paper = json.loads(stdout)
    assert paper["grammar"] == "paper" and paper["paper_tree"] == paper["tree"]
    assert set(paper) - set(extended) == {"cache_hits"}
    assert set(extended["fidelity_one_run"]) == set(paper["fidelity"])
    assert set(paper["alternatives"][0]) <= set(extended["alternatives"][0])
    assert set(paper["fidelity"]) == set(extended["fidelity"])


def test_the_ga_flags_reach_the_search_of_either_grammar(cli, paper_swarm):
    flags = ("--elitism", 1, "--tournament", 2, "--crossover", 0.25, "--mutation", 0.75)
    given = {"elitism": 1, "tournament": 2, "crossover": 0.25, "mutation": 0.75}
    code, stdout, err = cli("extract", paper_swarm, "--json", *QUICK, *flags)
    assert code == 0, err
    gp = json.loads(stdout)["gp"]
    assert {k: gp[k] for k in given} == given
    assert (gp["population"], gp["generations"]) == (10, 2)
    code, stdout, err = cli("extract", paper_swarm, "--json", *QUICK, *flags, "--grammar", "paper")
    assert code == 0, err
    search = json.loads(stdout)["search"]
    assert {k: search[k] for k in given} == given
    # unset, each grammar keeps its own defaults: GPConfig's, not the paper GA's
    code, stdout, err = cli("extract", paper_swarm, "--json", *QUICK)
    gp = json.loads(stdout)["gp"]
    assert (gp["elitism"], gp["tournament"], gp["crossover"], gp["mutation"]) == (3, 3, 0.6, 0.5)


def test_text_output(cli, paper_swarm):
    code, out, err = cli("extract", paper_swarm, *QUICK)
    assert code == 0, err
    assert "extracted tree: sequence(aggregation, north_east)  (the simplest" in out
    assert "paper notation: A-NE" in out and "fit against complexity:" in out
    assert "verdict:        unique (" in out and "fidelity:       exact:" in out
    assert "  one run:      exact:" in out


def test_exhaustive_search_means_the_paper_grammar(cli, paper_swarm, tmp_path):
    code, out, err = cli("extract", paper_swarm, "--json", "--search", "exhaustive", "--leaves", 2)
    assert code == 0, err
    assert json.loads(out)["grammar"] == "paper"
    out_dir = tmp_path / "res"
    argv = ("extract", paper_swarm, "--search", "exhaustive", "--grammar", "extended")
    code, out, err = cli(*argv, "-o", out_dir)
    assert code == 2 and out == "" and not out_dir.exists()
    assert err.startswith("error: --search exhaustive enumerates the paper grammar")
    assert len(err.strip().splitlines()) == 1


def test_output_paths_are_checked_before_the_search(cli, paper_swarm, tmp_path):
    taken = tmp_path / "taken"
    taken.write_text("keep me")
    code, _, err = cli("extract", paper_swarm, "-o", taken, *QUICK)
    assert code == 2 and err.startswith("error: ") and "not a folder" in err
    assert taken.read_text() == "keep me"
    blocked = tmp_path / "res"
    (blocked / "controller.xml").mkdir(parents=True)  # an output of the extended grammar
    code, _, err = cli("extract", paper_swarm, "-o", blocked, *QUICK)
    assert code == 2 and "controller.xml: it is a folder" in err
    assert [p.name for p in blocked.iterdir()] == ["controller.xml"]
