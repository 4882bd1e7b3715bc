"""Alternatives on fresh seeds, the verdict and fidelity."""

import dataclasses
import json

import numpy as np
import pytest

from swarmrules.errors import InputError
from swarmrules.fitness import Normaliser
from swarmrules.metrics import compute_metrics
from swarmrules.report import assess, confidence, equivalent_trees, motion_signature
from swarmrules.report.confidence import (
    GAP_FLOOR,
    Alternative,
    compare,
    confidence_seeds,
    fidelity,
    fresh_inputs,
    verdict,
)
from swarmrules.search import Evaluator, prepare_observation
from swarmrules.search.extract import _streams, build_evaluator
from swarmrules.simulation import simulate
from swarmrules.trees import all_trees, encode_batch, parse_tree

from .conftest import small_case

# --- same motion -------------------------------------------------------------------


@pytest.mark.parametrize(
    ("a", "b"),
    [("NE NE NE", "NE NW SE"), ("C C C", "C NE SW"), ("R R R", "R A D"), ("A S", "A A S S")],
)
def test_same_motion_is_proportional_leaf_vectors(a, b):
    assert motion_signature(parse_tree(a)) == motion_signature(parse_tree(b))


@pytest.mark.parametrize(("a", "b"), [("A S", "A A S"), ("NE NW", "NE NE"), ("A R", "D R")])
def test_different_motion(a, b):
    assert motion_signature(parse_tree(a)) != motion_signature(parse_tree(b))


def test_equivalent_trees_by_hand():
    # NE plus a cancelling pair, or NE NE SW (= one NE): worked out by hand
    found = [t.codes for t in equivalent_trees(parse_tree("NE NE NE"))]
    assert found == ["A-D-NE", "NE-NE-SW", "NE-NW-SE"]  # canonical order
    assert equivalent_trees(parse_tree("A S R")) == []


@pytest.mark.parametrize("leaves", [1, 2, 3])
def test_equivalent_trees_match_a_full_enumeration(leaves):
    for tree in all_trees(leaves):
        key = motion_signature(tree)
        expected = [t for t in all_trees(leaves) if t != tree and motion_signature(t) == key]
        assert equivalent_trees(tree) == expected, tree.codes


def test_equivalent_trees_of_a_long_tree_are_quick():
    found = equivalent_trees(parse_tree("C " * 12))
    assert len(found) > 0 and all(len(t.leaves) == 12 for t in found)


# --- comparison rule ---------------------------------------------------------------


def test_compare_deterministic_gap_has_no_noise():
    gap, se, noise, apart = compare(np.zeros(8), np.full(8, 0.5))
    assert (gap, se, noise, apart) == (0.5, 0.0, 0.0, True)


def test_compare_float_rounding_is_not_a_gap():
    assert not compare(np.zeros(8), np.full(8, GAP_FLOOR / 10))[3]
    assert not compare(np.ones(8), np.ones(8))[3]


def test_compare_needs_two_standard_errors():
    rng = np.random.default_rng(0)
    base = rng.normal(size=16)
    noise = rng.normal(size=16)
    noise -= noise.mean()  # exact mean 0, sd ~1
    sd = noise.std(ddof=1)
    se = sd / 4
    assert not compare(base, base + noise + 1.9 * se)[3]
    assert compare(base, base + noise + 2.1 * se)[3]
    assert not compare(base, base + noise - 3 * se)[3]  # better than the chosen: not apart


def _alt(codes, scores, **kw):
    return Alternative(parse_tree(codes), None, np.asarray(scores, float), **kw)


def test_verdict_words():
    chosen = _alt("A S R", [1.0, 1.1])
    apart = _alt("A S S", [2.0, 2.1], gap=1.0, gap_se=0.01, distinguishable=True)
    close = _alt("A R R", [1.0, 1.2], gap=0.05, gap_se=0.1, distinguishable=False)
    assert verdict([chosen, apart], [])[0] == "unique"
    text, why = verdict([chosen, apart, close], [])
    assert text == (
        "ambiguous between sequence(aggregation, separation, random) and "
        "sequence(aggregation, random, random)"
    )
    assert "A-R-R scores within the noise between seeds" in why
    better = _alt("S S R", [0.5, 0.6], gap=-0.5, gap_se=0.01, distinguishable=False)
    text, why = verdict([chosen, better], [])
    assert text.endswith("and sequence(separation, separation, random)")
    assert "S-S-R scores better on fresh seeds" in why
    text, why = verdict([chosen], [parse_tree("A S R R")])
    assert text.startswith("ambiguous between") and "moves exactly like it" in why
    assert verdict([chosen], [])[0] == "untested"


# --- fidelity ------------------------------------------------------------------------


def _series(rng, n, shift=0.0):
    return rng.normal(size=(n, 20, 9)) + shift


def test_fidelity_levels():
    rng = np.random.default_rng(1)
    norm = Normaliser(lo=np.zeros(9), scale=np.ones(9))
    runs = _series(rng, 40)
    assert fidelity(_series(rng, 1)[0], runs, norm).level == "faithful"
    far = fidelity(_series(rng, 1, shift=1.0)[0], runs, norm)
    assert far.level == "not faithful" and far.ratio > 1.1 and not far.good
    same = np.repeat(runs[:1], 5, axis=0)
    assert fidelity(runs[0], same, norm).level == "exact"
    assert fidelity(runs[1], same, norm).level == "not exact"
    assert fidelity(runs[1], same, norm).ratio is None
    # identical long runs of large values: exactly no spread (no rounding from a Gram matrix)
    big = np.repeat(rng.normal(size=(1, 101, 9)) * 30 + 100, 4, axis=0)
    assert fidelity(big[0], big, norm).level == "exact"


# --- against the search --------------------------------------------------------------


@pytest.mark.parametrize(
    "search", [{}, {"method": "exhaustive"}, {"protocol": "paper"}, {"score": "distance"}]
)
def test_search_normaliser_reproduces_the_search_fitness(search):
    obs, result, _ = small_case("C R", **({"leaves": 2} | search))
    prepared, _ = prepare_observation(obs, result.sim)
    norm = result.normaliser
    rngs = _streams(result.search.seed, result.search.replicates)
    ev = build_evaluator(prepared, result.search, result.sim, rngs)
    fresh = Evaluator(ev.observed, ev.initial, ev.headings, ev.config, score=ev.score)
    fresh.norm = norm
    for tree, fit in result.ranking[:5]:
        assert fresh([tree])[0] == fit


@pytest.mark.parametrize("noise", [0.0, 0.01])
def test_fresh_starts_are_drawn_like_the_search_starts(noise):
    obs, result, _ = small_case("C R", leaves=2)
    search = dataclasses.replace(result.search, start_noise=noise, replicates=3)
    prepared, _ = prepare_observation(obs, result.sim)
    first = prepared.positions[0]
    sets = [fresh_inputs(prepared, search, result.sim, s) for s in confidence_seeds(0, 2)]
    for initial, heads in sets:
        assert heads.shape[0] == 3
        assert initial.shape == ((3,) if noise else (1,)) + first.shape
        off = (initial - first).ravel()
        assert off.std() == pytest.approx(noise, rel=0.3, abs=1e-15)
    # a measured start: each seed set draws its own starts
    assert np.array_equal(sets[0][0], sets[1][0]) == (noise == 0)


def test_fresh_seeds_are_not_the_search_streams():
    _, _, heads = _streams(0, 4)
    search_first = heads[0].random(5)
    fresh = np.random.default_rng(confidence_seeds(0, 3)[0]).random(5)
    assert not np.array_equal(search_first, fresh)
    # asking for more seed sets keeps the first ones
    assert confidence_seeds(0, 2)[1].spawn_key == confidence_seeds(0, 5)[1].spawn_key


def test_deterministic_target_is_unique_and_exact():
    _, result, judged = small_case("A A S", method="exhaustive")
    conf = judged.confidence
    assert result.tree.canonical == parse_tree("A A S").canonical
    assert conf.verdict == "unique" and conf.fidelity.level == "exact"
    chosen = conf.alternatives[0]
    assert chosen.mean == 0.0 and chosen.sd == 0.0  # no seed noise: deterministic
    assert all(a.distinguishable for a in conf.alternatives[1:])


def test_behaviourally_identical_trees_are_ambiguous():
    # NW and SE cancel: sequence(NE, NW, SE) moves exactly like sequence(NE, NE, NE)
    _, result, judged = small_case("NE NE NE", method="exhaustive")
    text = judged.confidence.verdict
    assert text.startswith("ambiguous between ")
    for tree in ("north_east, north_east, north_east", "north_east, north_west, south_east"):
        assert f"sequence({tree})" in text


def test_stochastic_target(stochastic_case):
    obs, result, judged = stochastic_case
    conf = judged.confidence
    assert result.tree.canonical == parse_tree(obs.tree).canonical
    assert len(conf.alternatives) == 5 and conf.seeds == 8
    chosen = conf.alternatives[0]
    assert chosen.sd > 0  # `random`: the score varies between seed sets
    # the search fitness is one more draw of the same distribution
    assert abs(chosen.search_fitness - chosen.mean) < 4 * chosen.sd
    assert judged.run_metrics.shape == (8 * 4, 31, 9)
    assert judged.run_positions.shape == (31, 10, 2)
    assert conf.fidelity.good


def test_assessment_is_deterministic_and_json_ready(stochastic_case):
    obs, result, judged = stochastic_case
    again = assess(result, obs, seeds=8)
    assert json.dumps(again.confidence.to_dict()) == json.dumps(judged.confidence.to_dict())


def test_too_few_seeds_is_an_input_error(stochastic_case):
    obs, result, _ = stochastic_case
    with pytest.raises(InputError, match="at least 2"):
        assess(result, obs, seeds=1)


# --- the pooled verdict ------------------------------------------------------------


def _seed_set_evaluators(obs, result, search, seeds):
    prepared, _ = prepare_observation(obs, result.sim)
    observed = build_evaluator(prepared, search, result.sim).observed
    for seq in confidence_seeds(search.seed, seeds):
        initial, heads = fresh_inputs(prepared, search, result.sim, seq)
        yield Evaluator(observed, initial, heads, result.sim, score=search.score)


@pytest.mark.parametrize(("noise", "batch"), [(0.0, 64), (0.0, 1), (0.0, 7), (0.01, 5)])
def test_pooled_verdict_equals_one_seed_set_at_a_time(stochastic_case, monkeypatch, noise, batch):
    """Seed sets pooled into batches of any size, a tree without `random` simulated once
    for all of them: the scores and the chosen tree's runs of one seed set at a time, bit
    for bit (I = 1 shares the fixed trees' runs; a noisy start, I = k, shares none)."""
    obs, result, _ = stochastic_case
    search = dataclasses.replace(result.search, start_noise=noise)
    trees = [parse_tree(t) for t in ("A NE R", "A NE NE", "A R R", "NE NE NE")]
    norm, seeds = result.normaliser, 5
    alone = []
    for ev in _seed_set_evaluators(obs, result, search, seeds):
        ev.norm = norm
        alone.append(ev.scores_and_metrics(trees))
    monkeypatch.setattr(confidence, "POOLED_RUNS", batch)
    pooled = list(_seed_set_evaluators(obs, result, search, seeds))
    calls = []
    scores, runs = confidence.replicate_scores(trees, pooled, norm, lambda: calls.append(1))
    assert np.array_equal(scores, np.stack([s for s, _ in alone], axis=1))
    assert np.array_equal(runs, np.concatenate([m[0] for _, m in alone]))
    assert len(calls) == seeds  # one progress step per seed set
    k = search.replicates
    simulated = sum(ev.runs for ev in pooled)  # 2 trees hold random: k runs per seed set
    assert simulated == (2 * k * seeds + 2 if noise == 0 else 4 * k * seeds)


def test_rounding_is_reproduced_when_no_run_varies():
    """Runs that do not vary: an observation 1e-6 off in max_shift (float rounding) is
    exact and reproduced; 1e-2 off (above EXACT_TOLERANCE) is neither."""
    rng = np.random.default_rng(2)
    norm = Normaliser(lo=np.zeros(9), scale=np.ones(9))
    runs = np.repeat(_series(rng, 1), 4, axis=0)
    for off, ok in ((1e-6, True), (1e-2, False)):
        obs = runs[0].copy()
        obs[5, 2] += off  # channel 2: max_shift
        fid = fidelity(obs, runs, norm)
        assert fid.level == ("exact" if ok else "not exact")
        assert fid.not_reproduced == ([] if ok else ["max_shift"])


def test_animation_run_is_the_verdicts_first_run(stochastic_case):
    """The report's run of the chosen tree is the first fresh seed set's first run, kept
    from the verdict rather than simulated again: the same positions and metrics."""
    obs, result, judged = stochastic_case
    prepared, _ = prepare_observation(obs, result.sim)
    initial, heads = fresh_inputs(prepared, result.search, result.sim, confidence_seeds(3, 1)[0])
    rows = encode_batch([result.tree])
    again = simulate(rows, initial[:1], heads[:1], result.sim)[0]
    assert np.array_equal(judged.run_positions, again)
    sensing, period = result.sim.sensing_distance, result.sim.period
    metrics = compute_metrics(again, sensing_distance=sensing, period=period)
    assert np.array_equal(judged.run_metrics[0], metrics)


# --- the sequential verdict ----------------------------------------------------------


def test_interim_margin_is_the_t_quantile_at_p_0001():
    # two-sided t quantiles at p = 0.001, from a table: 3 and 7 degrees of freedom
    assert confidence.interim_margin(4) == pytest.approx(12.924, abs=1e-3)
    assert confidence.interim_margin(8) == pytest.approx(5.408, abs=1e-3)


def test_settled_only_when_surely_distinguishable_or_same_motion():
    trees = [parse_tree(t) for t in ("A S R", "A C R", "A C C", "A A S S R R")]
    decided = confidence.settled(trees)
    chosen = np.array([1.0, 1.0, 1.0, 1.0])
    # paired gaps 1, 1.1, 0.9, 1.0: mean 1.0, se 0.0408, 24.5 standard errors > 12.9
    assert decided(chosen, np.array([2.0, 2.1, 1.9, 2.0]), 1)
    # gaps 1, 0.2, 0.5, 0.1: mean 0.45, se 0.202, 2.2 standard errors: not yet
    assert not decided(chosen, np.array([2.0, 1.2, 1.5, 1.1]), 2)
    # worse by less than the noise, but it moves like the chosen tree: decided anyway
    assert decided(chosen, np.array([1.0, 1.1, 0.9, 1.0]), 3)


def test_sequential_verdict_equals_the_full_one_on_the_seed_sets_it_scores(stochastic_case):
    """Alternatives settled at a look keep the full verdict's scores on the first seed
    sets and its verdict (distinguishable); the others, and the chosen tree's runs and
    animation, are the full verdict's bit for bit."""
    obs, result, judged = stochastic_case
    full = assess(result, obs, seeds=8, sequential=False)
    seq, alts = judged.confidence, full.confidence.alternatives
    settled = [a for a in seq.alternatives if len(a.scores) < 8]
    assert [len(a.scores) for a in settled] == [4] * len(settled) and settled
    for a, b in zip(seq.alternatives, alts, strict=True):
        assert np.array_equal(a.scores, b.scores[: len(a.scores)])
        if len(a.scores) == 8:
            assert a.to_dict() == b.to_dict()
        else:
            assert a.distinguishable and b.distinguishable
    assert np.array_equal(judged.run_metrics, full.run_metrics)
    assert np.array_equal(judged.run_positions, full.run_positions)
    assert seq.fidelity == full.confidence.fidelity and seq.verdict == full.confidence.verdict
    assert seq.to_dict()["confidence"]["looks"] == [4]
