from collections import Counter

import numpy as np
import pytest

from swarmrules.config import SearchConfig
from swarmrules.search import (
    GeneticAlgorithm,
    crossover,
    exhaustive_search,
    genetic_search,
    mutate,
    tournaments,
)
from swarmrules.trees import Tree, all_trees


def planted(target: Tree):
    """A landscape whose unique optimum is `target`: 1 - multiset Jaccard, plus a tiny
    tie-breaker so every tree has its own value."""
    counts = target.counts

    def evaluate(trees):
        out = []
        for t in trees:
            c = t.counts
            keys = set(c) | set(counts)
            j = sum(min(c[k], counts[k]) for k in keys) / sum(max(c[k], counts[k]) for k in keys)
            out.append(1 - j + 1e-6 * sum(t.canonical))
        return np.array(out)

    return evaluate


def test_tournament_picks_the_fittest_entrant():
    rng = np.random.default_rng(0)
    fit = np.array([5.0, 1.0, 3.0, 4.0, 2.0])
    assert set(tournaments(rng, fit, 5, 20)) == {1}  # everyone entered: the best wins
    wins = Counter(tournaments(rng, fit, 3, 3000).tolist())
    # without replacement the two worst can never win a tournament of 3 out of 5
    assert 0 not in wins and 3 not in wins
    # P(win) by hand: best 1 in 6/10 subsets, 4 in 3/10, 2 in 1/10
    assert abs(wins[1] / 3000 - 0.6) < 0.04 and abs(wins[4] / 3000 - 0.3) < 0.04


def test_crossover_swaps_tails_at_one_cut():
    rng = np.random.default_rng(1)
    a, b = np.zeros((400, 4), int), np.ones((400, 4), int)
    c, d = crossover(rng, a, b, 0.5)
    swapped = c.any(axis=1)
    assert abs(swapped.mean() - 0.5) < 0.08  # the rate is per pair
    for row_c, row_d in zip(c[swapped], d[swapped], strict=True):
        cut = int(np.argmax(row_c))
        assert cut in (1, 2, 3)
        assert (row_c == np.r_[np.zeros(cut), np.ones(4 - cut)]).all()
        assert (row_d == 1 - row_c).all()
    assert set(np.argmax(c[swapped], axis=1)) == {1, 2, 3}
    assert (c[~swapped] == 0).all() and (d[~swapped] == 1).all()


def test_mutation_changes_exactly_one_leaf_to_another_action():
    rng = np.random.default_rng(2)
    parents = np.full((3000, 3), 4)
    children = mutate(rng, parents, 0.3)
    changed = (children != parents).sum(axis=1)
    assert set(changed) == {0, 1}
    assert abs((changed == 1).mean() - 0.3) < 0.03
    assert set(children[children != 4]) == set(range(9)) - {4}


def test_mutate_one_equals_mutate_at_rate_one_draw_for_draw():
    from swarmrules.search.ga import mutate_one

    a, b = np.random.default_rng(7), np.random.default_rng(7)
    child = np.array([0, 4, 8])
    for _ in range(2000):  # the same children and the same streams after every call
        expected = mutate(a, child[None], 1.0)[0]
        mutate_one(b, child)
        assert np.array_equal(child, expected)
    assert a.random() == b.random()


def test_elitism_keeps_the_best_unchanged():
    cfg = SearchConfig(population=20, generations=5, elitism=3)
    ga = GeneticAlgorithm(cfg, 3)
    evaluate = planted(Tree((0, 5, 4)))
    for _ in range(4):
        pop = ga.ask()
        fit = evaluate(pop)
        ga.tell(fit)
        best3 = [pop[i].leaves for i in np.argsort(fit, kind="stable")[:3]]
        assert [t.leaves for t in ga.ask()[:3]] == best3
        assert min(evaluate(ga.ask())) <= min(fit)


def test_ga_rates_are_what_the_config_says():
    # crossover 0 and mutation 0: the next generation only holds copies of parents
    cfg = SearchConfig(population=30, generations=2, crossover=0.0, mutation=0.0, novelty=False)
    ga = GeneticAlgorithm(cfg, 4)
    before = {t.leaves for t in ga.ask()}
    ga.tell(planted(Tree((1, 2, 3)))(ga.ask()))
    assert {t.leaves for t in ga.ask()} <= before


def test_ga_is_deterministic_and_counts_generations():
    cfg = SearchConfig(population=50, generations=30)
    runs = [genetic_search(planted(Tree((2, 2, 7))), cfg, 11) for _ in range(2)]
    assert runs[0] == runs[1]
    tree, fit, history = runs[0]
    assert len(history) == 30 and history[0]["generation"] == 1
    assert tree.canonical == (2, 2, 7)
    best = [h["best"] for h in history]
    assert all(b1 >= b2 for b1, b2 in zip(best, best[1:], strict=False))


@pytest.mark.parametrize("leaves", [1, 3, 4])
def test_exhaustive_finds_the_planted_optimum(leaves):
    target = all_trees(leaves)[-7]
    tree, fit, history = exhaustive_search(planted(target), leaves)
    assert tree.canonical == target.canonical
    assert history[0]["best"] == fit


def test_tell_checks_sizes_and_one_generation_run_is_done():
    ga = GeneticAlgorithm(SearchConfig(population=4, generations=1), 0)
    ga.tell(np.zeros(4))
    assert ga.done
    with pytest.raises(RuntimeError):
        ga.tell(np.zeros(4))
    with pytest.raises(ValueError):
        GeneticAlgorithm(SearchConfig(population=4), 0).tell(np.zeros(3))


def test_novelty_spends_every_slot_on_an_unseen_tree():
    # 6 leaves: 3003 trees, far more than 10 generations of 47 children can exhaust
    cfg = SearchConfig(leaves=6, population=50, generations=10)
    ga = GeneticAlgorithm(cfg, 5)
    evaluate = planted(Tree((0, 0, 1, 2, 3, 4)))
    seen = set()
    for _ in range(9):
        pop = ga.ask()
        children = {t.canonical for t in pop[cfg.elitism :]}
        if seen:
            assert not children & seen  # no child repeats a tree asked for before
            assert len(children) == cfg.population - cfg.elitism
        seen |= {t.canonical for t in pop}
        ga.tell(evaluate(pop))
    plain = GeneticAlgorithm(SearchConfig(leaves=6, generations=10, novelty=False), 5)
    repeats = 0
    plain_seen = set()
    for _ in range(9):
        pop = plain.ask()
        repeats += sum(t.canonical in plain_seen for t in pop[3:])
        plain_seen |= {t.canonical for t in pop}
        plain.tell(evaluate(pop))
    assert repeats > 50  # without novelty the GA keeps asking for trees it has seen
