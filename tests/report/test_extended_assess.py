"""Verdict and fidelity of extended-grammar extractions (report/extended.py): the paper
path's judgement with the extended search's evaluator, and the parsimony rule."""

import dataclasses

import numpy as np
import pytest

from swarmrules.config import SearchConfig, SimConfig
from swarmrules.observation import Trajectory
from swarmrules.report.confidence import Alternative, _verdict, confidence_seeds, verdict_kind
from swarmrules.report.extended import (
    assess_extended,
    fresh_evaluator,
    one_run_fidelity,
    signature,
)
from swarmrules.search import prepare_observation
from swarmrules.search.extended import complexity, extract_extended
from swarmrules.search.gp import GPConfig
from swarmrules.simulation import draw_headings, random_initial_positions
from swarmrules.simulation.extended import simulate_nodes, unit_headings
from swarmrules.trees.extended import canonical, parse_node

CFG = SimConfig(agents=12, ticks=40)
NOISY = (
    "fallback(sequence(neighbour_within[1], separation_within[2]), sequence(alignment[4], random))"
)
FIXED = "fallback(sequence(near_wall[1], avoid_walls[1]), alignment[2])"


def planted(text: str, seed: int = 5) -> Trajectory:
    tree = parse_node(text)
    rng = np.random.default_rng(seed)
    init = random_initial_positions(rng, CFG.agents, CFG)
    h0 = unit_headings(rng.random(CFG.agents) * 2 * np.pi)
    heads = draw_headings(rng, CFG.ticks, CFG.agents)
    pos = simulate_nodes([tree], init[None], h0[None], heads[None], CFG)[0]
    return Trajectory(positions=pos, dt=1.0, arena=CFG.arena, tree=tree.text)


@pytest.fixture(scope="module")
def noisy():
    obs = planted(NOISY)
    gp = GPConfig(population=16, generations=2)
    result = extract_extended(obs, SearchConfig(seed=0), CFG, gp, polish=0)
    return obs, result, assess_extended(result, obs, seeds=6)


def as_result(result, text: str):
    """``result`` as if the search had chosen ``text`` (its ranking kept after it)."""
    tree = canonical(parse_node(text))
    ranking = [(tree, 0.0)] + [(t, f) for t, f in result.ranking if t.text != tree.text]
    return dataclasses.replace(result, tree=tree, ranking=ranking)


def test_a_planted_tree_gets_a_verdict_and_fidelity(noisy):
    obs, result, judged = noisy
    conf = judged.confidence
    assert conf.chosen.text == result.tree.text
    assert verdict_kind(conf.verdict) in ("unique", "ambiguous", "no good fit")
    assert len(conf.alternatives) == 5 and all(len(a.scores) == 6 for a in conf.alternatives)
    # the search's parsimony measure: nodes plus the bits naming each parameter's value
    assert [a.complexity for a in conf.alternatives[:1]] == [complexity(result.tree)]
    # 13 channels over 13 windows of 3 ticks (frames 1..40), 4 frames each
    assert judged.observed_metrics.shape == (13 * 4, 13)
    assert judged.metric_frames[:5].tolist() == [1, 2, 3, 4, 4]
    assert judged.run_positions.shape == obs.positions.shape
    assert np.array_equal(judged.run_positions[0], obs.positions[0])
    record = conf.to_dict()
    assert {"verdict", "verdict_kind", "alternatives", "fidelity", "confidence"} <= set(record)
    assert "more complex tree" in record["confidence"]["rule"]
    again = assess_extended(result, obs, seeds=6).confidence
    assert again.verdict == conf.verdict and again.fidelity == conf.fidelity


def test_a_fresh_score_is_the_search_evaluator_on_fresh_streams(noisy):
    obs, result, judged = noisy
    prepared, _ = prepare_observation(obs, result.sim)
    ev = fresh_evaluator(prepared, result, confidence_seeds(0, 6)[2], result.window)
    ev.norm = result.normaliser
    chosen = judged.confidence.alternatives[0]
    assert ev([result.tree])[0] == chosen.scores[2]


def test_its_own_tree_is_a_faithful_fit_and_a_wrong_one_is_not(noisy):
    obs, result, _ = noisy
    own = assess_extended(as_result(result, NOISY), obs, seeds=8).confidence.fidelity
    assert own.level == "faithful" and 0.8 < own.ratio < 1.25
    wrong = assess_extended(as_result(result, "sequence(north_east)"), obs, seeds=8)
    assert not wrong.confidence.fidelity.good
    assert wrong.confidence.verdict == "no good fit"
    # the same on one run from frame 1 to the end (the paper grammar's measure)
    own = one_run_fidelity(as_result(result, NOISY), obs, seeds=8)
    assert own.level == "faithful" and own.runs == 8 * result.search.replicates
    assert not one_run_fidelity(as_result(result, "sequence(north_east)"), obs, seeds=8).good


def test_a_deterministic_tree_replays_exactly():
    obs = planted(FIXED, seed=2)
    gp = GPConfig(population=8, generations=1)
    result = extract_extended(obs, SearchConfig(seed=0), CFG, gp, polish=0)
    fid = assess_extended(as_result(result, FIXED), obs, seeds=3).confidence.fidelity
    assert fid.level == "exact" and fid.to_observation == 0.0
    assert one_run_fidelity(as_result(result, FIXED), obs, seeds=3).level == "exact"


def alt(text, gap, se, complexity, sd=0.1, same=False):
    scores = np.full(4, 1.0)
    scores[:2] += sd
    return Alternative(parse_node(text), 1.0, scores, gap, se, 0.0, same, gap > 2 * se, complexity)


def test_parsimony_sets_more_complex_trees_aside_unless_clearly_better():
    chosen = alt("sequence(A, R)", 0.0, 0.0, 3, sd=0.1)
    sd = chosen.sd  # 0.0577
    bigger = alt("sequence(A, R, keep_heading)", -1.5 * sd, 0.01, 4)
    text, why = _verdict([chosen, bigger], [])
    assert text == "unique" and "1 more complex tree fits no better" in why
    much = alt("sequence(A, R, keep_heading)", -3 * sd, 0.01, 4)
    text, why = _verdict([chosen, much], [])
    assert text.startswith("ambiguous between") and "scores better on fresh seeds" in why
    level = alt("sequence(C, R)", -0.001, 0.01, 3)  # as simple, within the noise
    text, _ = _verdict([chosen, level, bigger], [])
    pair = "sequence(aggregation, random) and sequence(clustering, random)"
    assert text == f"ambiguous between {pair}"


def test_paper_trees_move_alike_by_their_leaf_vectors():
    assert signature(parse_node("sequence(NE, NW, SE)")) == signature(parse_node("NE"))
    assert signature(parse_node("sequence(NE, R)")) != signature(parse_node("NE"))
    a, b = parse_node("fallback(alone[1], A)"), parse_node("fallback(alone[2], A)")
    assert signature(a) != signature(b) and signature(a) == signature(canonical(a))


def test_the_report_of_an_extended_extraction(noisy):
    from swarmrules.report.html import EXTENDED_FIGURES, render_figures, render_html

    obs, result, judged = noisy
    record = result.to_dict() | judged.confidence.to_dict()
    record |= {"input": "obs.npz", "true_tree": obs.tree, "paper_tree": None, "versions": {}}
    pngs = render_figures(judged, record)  # the true tree is an extended one: drawn too
    assert set(pngs) == set(EXTENDED_FIGURES)
    assert all(png.startswith(b"\x89PNG") for png in pngs.values())
    page = render_html(judged, record, pngs)
    assert "Not a tree of the paper's grammar" in page
    assert f"<code>{result.best.text}</code> ({result.best_fitness:.4f};" in page
    assert page.count("<h2>Fit against complexity</h2>") == 1
    for row in record["fit_by_size"]:
        assert f"<code>{row['tree']}</code>" in page
    for c in record["channels"]:
        assert f"<td>{c}</td>" in page  # every chosen channel in the fidelity table
