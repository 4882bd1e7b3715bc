import numpy as np
import pytest

from swarmrules.config import SearchConfig, SimConfig
from swarmrules.fitness import fitness
from swarmrules.metrics import compute_metrics
from swarmrules.search import Evaluator, extract
from swarmrules.simulation import draw_headings, random_initial_positions
from swarmrules.synthetic import observe
from swarmrules.trees import Tree, parse_tree

CFG = SimConfig(agents=8, ticks=20)


def make_evaluator(score="energy", k=3, starts=1, obs_tree="A NE"):
    obs = observe(parse_tree(obs_tree), CFG, seed=1)
    rng = np.random.default_rng(9)
    init = np.stack([random_initial_positions(rng, 8, CFG) for _ in range(starts)])
    if starts == 1:
        init = obs.positions[:1].copy()
    heads = np.stack([draw_headings(rng, 20, 8) for _ in range(k)])
    return Evaluator(compute_metrics(obs.positions), init, heads, CFG, score=score)


def test_cache_counts_hits_and_distinct_simulations():
    ev = make_evaluator()
    trees = [parse_tree(t) for t in ("A NE", "NE A", "R S", "S R", "A NE")]
    first = ev(trees)
    assert ev.evaluations == 2 and ev.hits == 3
    # a deterministic tree runs once, a tree holding `random` runs k = 3 times
    assert ev.runs == 1 + 3
    assert first[0] == first[1] == first[4] and first[2] == first[3]
    again = ev([parse_tree("NE A"), parse_tree("C")])
    assert ev.evaluations == 3 and ev.hits == 4 and ev.runs == 5
    assert again[0] == first[0]


def test_the_observed_tree_scores_zero_when_deterministic():
    ev = make_evaluator()
    fit = ev([parse_tree("A NE"), parse_tree("A NW")])
    assert fit[0] == 0.0 and fit[1] > 0


def test_normalisation_is_fixed_by_the_first_batch():
    ev = make_evaluator()
    ev([parse_tree("A"), parse_tree("D")])
    lo = ev.norm.lo.copy()
    ev([parse_tree("NE NE"), parse_tree("SW")])
    np.testing.assert_array_equal(ev.norm.lo, lo)


def test_energy_score_by_hand():
    ev = make_evaluator(score="energy", k=3)
    tree = parse_tree("R A")
    ev([parse_tree("C")])  # fix the normalisation first
    runs = ev.simulate_metrics([tree])[0]
    assert runs.shape[0] == 3
    d = fitness(ev.observed, runs, ev.norm)
    z = ev.norm.apply(runs)
    pair = [np.sqrt(((z[a] - z[b]) ** 2).sum()) for a, b in ((0, 1), (0, 2), (1, 2))]
    expected = d.mean() - 0.5 * np.mean(pair)
    assert ev([tree])[0] == pytest.approx(expected, rel=1e-12)
    assert 0 <= expected < d.mean()


def test_distance_score_averages_replicates():
    ev = make_evaluator(score="distance", k=3)
    tree = parse_tree("R A")
    ev([parse_tree("C")])
    runs = ev.simulate_metrics([tree])[0]
    assert ev([tree])[0] == pytest.approx(fitness(ev.observed, runs, ev.norm).mean())


def test_one_start_per_replicate_makes_every_tree_stochastic():
    ev = make_evaluator(k=3, starts=3)
    ev([parse_tree("A NE")])
    assert ev.runs == 3


def test_extract_is_deterministic_and_batch_independent():
    obs = observe(parse_tree("S R NW"), CFG, seed=4)
    a = extract(obs, SearchConfig(generations=6, seed=3))
    b = extract(obs, SearchConfig(generations=6, seed=3))
    assert a.tree == b.tree and a.fitness == b.fitness and a.history == b.history
    assert a.ranking == b.ranking


def test_ranking_is_sorted_and_starts_with_the_result():
    obs = observe(parse_tree("C SE"), CFG, seed=2)
    res = extract(obs, SearchConfig(leaves=2, method="exhaustive"))
    fits = [f for _, f in res.ranking]
    assert fits == sorted(fits) and len(res.ranking) == 45
    assert res.ranking[0][0] == res.tree
    assert isinstance(res.tree, Tree)


def test_start_noise_makes_every_tree_stochastic_and_stays_deterministic():
    obs = observe(parse_tree("A NE"), CFG, seed=1)
    search = SearchConfig(leaves=2, method="exhaustive", start_noise=0.01, seed=2)
    a, b = extract(obs, search), extract(obs, search)
    assert a.fitness == b.fitness and a.ranking == b.ranking
    assert a.runs == 4 * a.evaluations  # deterministic trees get 4 noisy starts too
    exact = extract(obs, SearchConfig(leaves=2, method="exhaustive", seed=2))
    assert exact.runs < 4 * exact.evaluations
    assert dict(a.ranking)[parse_tree("A NE")] > 0.0  # no exact replay from a noisy start
