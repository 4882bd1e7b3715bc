"""Genetic programming over the extended grammar: operators, parsimony, and a paper
swarm extracted as its paper tree."""

import numpy as np
import pytest

from swarmrules.config import SearchConfig, SimConfig
from swarmrules.observation import Trajectory
from swarmrules.search.extended import (
    _by_size,
    candidates,
    choose,
    complexity,
    extract_extended,
    nodes_and_params,
    outscores,
    parsimonious,
    polish_starts,
    small_seeds,
    width,
)
from swarmrules.search.gp import (
    GPConfig,
    mutate_node,
    neighbours,
    prune,
    removals,
    replace_at,
    subtree_crossover,
)
from swarmrules.simulation import random_initial_positions, simulate_trees
from swarmrules.simulation.extended import simulate_nodes, unit_headings
from swarmrules.trees import parse_tree
from swarmrules.trees.extended import DISTANCES, canonical, parse_node, random_node


def test_replace_at_counts_in_preorder():
    tree = parse_node("sequence(alone[1], fallback(near_wall[2], A), NE)")
    assert replace_at(tree, 3, parse_node("C").children[0]).text == (
        "sequence(alone[1], fallback(clustering, aggregation), north_east)"
    )
    assert replace_at(tree, 5, parse_node("R").children[0]).text.endswith("random)")


def test_operators_keep_node_types_and_limits():
    cfg = GPConfig(max_size=6, max_depth=2)
    rng = np.random.default_rng(0)
    pop = [random_node(rng, max_size=6) for _ in range(30)]
    for _ in range(400):
        a, b = pop[rng.integers(30)], pop[rng.integers(30)]
        c, d = subtree_crossover(rng, a, b, cfg)
        e = mutate_node(rng, c, cfg)
        for t in (c, d, e):
            assert t.size <= 6 and t.depth <= 2 and t.kind in (0, 1)
            assert canonical(canonical(t)) == canonical(t)
        pop[rng.integers(30)] = e
    tree = parse_node("sequence(alone[1], NE)")
    for n in neighbours(tree, cfg):
        # a condition is only ever replaced by a condition, an action by an action
        if n.size == tree.size and n.kind == tree.kind:
            assert n.children[0].kind == 3 and n.children[1].kind == 2


def test_removals_drop_one_child_of_any_composite():
    tree = parse_node("fallback(misaligned[45,3], sequence(alone[1], NE), NW)")
    assert [t.text for t in removals(tree)] == [
        "fallback(sequence(alone[1], north_east), north_west)",
        "fallback(misaligned[45,3], north_west)",
        "fallback(misaligned[45,3], sequence(alone[1], north_east))",
        "fallback(misaligned[45,3], sequence(north_east), north_west)",
        "fallback(misaligned[45,3], sequence(alone[1]), north_west)",
    ]
    assert set(map(str, removals(tree))) <= {str(n) for n in neighbours(tree, GPConfig())}
    assert removals(parse_node("sequence(NE)")) == []


def test_prune_scores_every_tree_the_removals_reach_once():
    # from fallback(a, b, c): the three pairs (two conditions alone never act: stop),
    # then the singles not seen yet (north_west; the conditions alone are stop again);
    # canonical forms, in breadth-first batches
    batches = []

    def evaluate(trees):
        batches.append([t.text for t in trees])
        return np.zeros(len(trees))

    tree = parse_node("fallback(misaligned[45,3], near_wall[2], NW)")
    assert prune(evaluate, [tree], GPConfig()) == 4
    assert batches == [
        [
            "fallback(near_wall[2], north_west)",
            "fallback(misaligned[45,3], north_west)",
            "sequence(stop)",
        ],
        ["sequence(north_west)"],
    ]
    assert prune(evaluate, [parse_node("sequence(NE)")], GPConfig()) == 0


def test_parsimony_takes_the_simplest_tree_within_the_tolerance():
    ranking = [
        (parse_node("sequence(cohesion[4], NE, R)"), 1.70),
        (parse_node("sequence(A, NE, R)"), 1.79),
        (parse_node("sequence(A, NE, R, fallback(near_wall[4], alignment[2]))"), 1.79),
        (parse_node("sequence(NE)"), 3.0),
    ]
    # a parameter costs the bits naming its value: cohesion[4] is 1 + 3 (one of 6 distances)
    assert complexity(ranking[0][0]) == 7 and complexity(ranking[1][0]) == 4
    assert complexity(parse_node("sequence(clustering, noise[60])")) == 5  # 4 noises: 2 bits
    assert complexity(parse_node("sequence(neighbours_at_least[2, 3], stop)")) == 3 + 2 + 3
    assert parsimonious(ranking, 0.2)[0].text == "sequence(aggregation, north_east, random)"
    assert parsimonious(ranking, 0.05)[0].text == "sequence(cohesion[4], north_east, random)"
    assert parsimonious(ranking, 5.0)[0].text == "sequence(north_east)"


@pytest.fixture(scope="module")
def paper_swarm():
    cfg = SimConfig(ticks=30)
    init = random_initial_positions(3, 12, cfg)
    pos = simulate_trees([parse_tree("A NE")], init[None], [4], cfg)[0]
    return Trajectory(positions=pos, dt=1.0, arena=(8.0, 8.0)), cfg


def test_a_paper_swarm_gets_its_paper_tree(paper_swarm):
    obs, cfg = paper_swarm
    gp = GPConfig(population=12, generations=2)
    res = extract_extended(obs, SearchConfig(seed=0), cfg, gp, polish=0)
    assert res.tree.text == "sequence(aggregation, north_east)"
    assert res.fitness == 0.0 and res.noise == 0.0
    again = extract_extended(obs, SearchConfig(seed=0), cfg, gp, polish=0)
    assert again.ranking == res.ranking  # deterministic given the seed
    d = res.to_dict()
    assert d["grammar"] == "extended" and d["fit_by_size"][0]["complexity"] >= 2


def test_small_seeds_are_every_sequence_of_one_or_two_actions():
    seeds = small_seeds(("north_east", "alignment"))  # 1 + one leaf per range
    n = 1 + len(DISTANCES)
    assert len(seeds) == n + n * (n + 1) // 2  # the singles, every multiset of two
    texts = {canonical(t).text for t in seeds}
    assert len(texts) == len(seeds)
    assert "sequence(alignment[1], alignment[4])" in texts
    assert "sequence(alignment[2], north_east)" in texts


def test_the_answer_is_chosen_on_fresh_seeds():
    ranking = [
        (parse_node("sequence(cohesion[4], NE, R)"), 1.2),  # lucky on the search's seeds
        (parse_node("sequence(NE, R)"), 1.5),
        (parse_node("sequence(NE)"), 3.0),
    ]
    fresh = np.array([[1.9, 1.6, 3.0], [2.1, 1.4, 3.0], [1.8, 1.5, 3.0], [2.2, 1.7, 3.0]])
    ref, answer, noise = choose(ranking, fresh)
    # the reference is the lowest fresh mean (1.55), not the search's best (2.0)
    assert ref == 1 and answer == 1
    assert noise == pytest.approx(np.std([1.6, 1.4, 1.5, 1.7], ddof=1))
    # a simpler tree within two standard errors of the difference of the means is
    # preferred: se = sqrt((var_i + var_ref) / 4), var_ref = 0.0167
    fresh[:, 2] = [1.6, 1.7, 1.8, 1.7]  # 1.70 <= 1.55 + 2 x 0.0764
    assert choose(ranking, fresh)[1] == 2
    fresh[:, 2] = [1.9, 1.9, 1.9, 1.9]  # 1.9 > 1.55 + 2 x 0.0645
    assert choose(ranking, fresh)[1] == 1
    # within two of the reference's noises (1.808), not two standard errors (1.679)
    fresh[:, 2] = [1.75, 1.75, 1.75, 1.75]
    assert choose(ranking, fresh)[1] == 1
    # the same mean with a spread of its own: 1.75 <= 1.55 + 2 x 0.135
    fresh[:, 2] = [1.5, 2.0, 1.6, 1.9]
    assert choose(ranking, fresh)[1] == 2
    # deterministic trees (no spread) only tie: the simpler one must score as well
    fresh = np.array([[2.0, 2.0, 2.0]] * 4)
    fresh[:, 0] = 1.999
    assert choose(ranking, fresh)[1] == 0


def test_width_shares_the_tail_among_the_trees_the_extra_bits_name():
    assert width(0) == pytest.approx(2.0)
    assert width(-3) == pytest.approx(2.0)  # a simpler rival: the plain two
    # P(Z > w) = P(Z > 2) / 2**bits: 0.02275 / 2 and / 2**17
    assert width(1) == pytest.approx(2.27760, abs=1e-5)
    assert width(17) == pytest.approx(5.09587, abs=1e-5)


def test_a_more_complex_tree_must_buy_each_extra_bit():
    ranking = [
        # complexity 1 + 4 + 4 + 4 + 1 + 1 = 15: eleven bits more than the truth
        (parse_node("sequence(cohesion[4], near_wall[2], alignment[2], NE, R)"), 1.0),
        (parse_node("sequence(C, NE, R)"), 1.1),  # complexity 4, the truth
        (parse_node("sequence(NE, R)"), 1.2),  # 3
    ]
    sd = np.array([-1.5, -0.5, 0.5, 1.5]) / np.std([-1.5, -0.5, 0.5, 1.5], ddof=1)
    fresh = np.column_stack([1.0 + 0.1 * sd, 1.28 + 0.1 * sd, 1.6 + 0.1 * sd])
    # se of every difference: sqrt(2 x 0.01 / 4) = 0.0707; the truth is 0.28 = 3.96 se
    # worse than the complex tree: more than 2, less than width(11) = 4.24
    assert choose(ranking, fresh)[:2] == (0, 1)
    fresh[:, 1] = 1.32 + 0.1 * sd  # 4.53 se: the eleven bits are bought
    assert choose(ranking, fresh)[1] == 0
    # the simpler `sequence(NE, R)` lies within width(12) = 4.39 of the complex tree
    # (0.25 / 0.0707 = 3.54), but the truth, one bit more, beats it by more than
    # width(1) = 2.28 (0.2 / 0.0707 = 2.83): every candidate is a rival, not only the best
    fresh[:, 2] = 1.25 + 0.1 * sd
    fresh[:, 1] = 1.05 + 0.1 * sd
    assert choose(ranking, fresh)[1] == 1


# each column's deviation over the 4 sets is exactly 0.1 (and over 8, 16 repeats of it)
_SD = 0.1 * np.array([-1.5, -0.5, 0.5, 1.5]) / np.std([-1.5, -0.5, 0.5, 1.5], ddof=1)


def _sequential(gaps: list[float], later_gap=None):
    """choose() on the pyvicsek pair: `sequence(alignment[4], noise[60])` (8) against
    `sequence(keep_heading, noise[15])` (5, three bits fewer), and a far worse
    deterministic `sequence(NE)`; the simpler tree is gaps[0] worse on the first 4 sets
    and later_gap (default the same) on every later 4. Returns (answer, calls, the
    answer of the first 4 sets alone)."""
    ranking = [
        (parse_node("sequence(alignment[4], noise[60])"), 1.0),
        (parse_node("sequence(keep_heading, noise[15])"), 1.1),
        (parse_node("sequence(NE)"), 3.0),
    ]
    later = gaps[0] if later_gap is None else later_gap
    calls = []

    def more(which, first, end):
        calls.append((which, first, end))
        block = {0: 1.0 + _SD, 1: 1.0 + later + _SD, 2: np.full(4, 3.0)}
        return np.column_stack([np.tile(block[i], (end - first) // 4) for i in which])

    fresh = np.column_stack([1.0 + _SD, 1.0 + gaps[0] + _SD, np.full(4, 3.0)])
    return choose(ranking, fresh, more)[1], calls, choose(ranking, fresh)[1]


def test_undecided_pairs_get_more_fresh_sets():
    w = width(3)  # 2.765: P(Z > w) = P(Z > 2) / 8
    assert w == pytest.approx(2.7653, abs=1e-4)
    se4 = np.sqrt(2 * 0.01 / 4)  # 0.0707
    # 0.15 = 2.12 se: short of width(3) (kept on 4 sets alone), but the simpler tree
    # is worse on the means (undecided): 12 more sets for the pair alone (not the far
    # worse third tree), then se = sqrt(2 x (0.12 / 15) / 16) = 0.0316, 4.74 se: aside
    answer, calls, first = _sequential([0.15])
    assert 0.15 / se4 == pytest.approx(2.121, abs=1e-3) and first == 1
    assert calls == [([0, 1], 4, 16)] and answer == 0
    # the same start, but the later sets show no gap: 0.0275 better on 16 sets, with
    # se = sqrt((0.01042 + 0.008) / 16) = 0.0339, 0.81 se: the simpler tree is kept
    answer, calls, _ = _sequential([0.11], later_gap=0.0)
    assert answer == 1 and calls == [([0, 1], 4, 16)]
    # clear on 4 sets either way: decided as before, nothing re-scored
    for gap, expected in ((-0.05, 1), (0.25, 0)):  # no worse; 3.54 se (> 2.77)
        answer, calls, first = _sequential([gap])
        assert calls == [] and answer == first == expected


def test_deterministic_candidates_cost_no_more_sets():
    ranking = [(parse_node("sequence(alignment[4], NE)"), 0.0), (parse_node("sequence(NE)"), 0.1)]

    def more(which, first, end):
        raise AssertionError("re-scored a pair without spread")

    fresh = np.array([[0.0, 0.1]] * 4)
    assert choose(ranking, fresh, more)[1] == 0


def test_outscores_is_width_standard_errors():
    assert outscores(2.28 * 0.1, 0.1, 1) and not outscores(2.27 * 0.1, 0.1, 1)
    assert outscores(1e-9, 0.0, 5) and not outscores(0.0, 0.0, 5)
    assert outscores(2.01, 1.0, -2) and not outscores(1.99, 1.0, -2)  # a simpler rival: 2


def test_candidates_hold_the_best_of_each_smaller_complexity():
    ranking = [
        (parse_node("sequence(cohesion[4], NE, R)"), 1.0),  # complexity 7
        (parse_node("sequence(A, NE, R)"), 1.1),  # 4
        (parse_node("sequence(alignment[2], NE)"), 1.2),  # 6
        (parse_node("sequence(cohesion[2], NE)"), 1.25),  # 6, not the best of its complexity
        (parse_node("sequence(NE, R)"), 1.3),  # 3
        (parse_node("sequence(A, C, NE, R, D, NW)"), 1.4),  # 7: not below the best's
        (parse_node("sequence(NE)"), 3.0),  # 2
    ]
    assert candidates(ranking, top=1) == [0, 1, 2, 4, 6]
    assert candidates(ranking, top=2) == [0, 1, 2, 4, 6]
    assert candidates(ranking, top=6) == [0, 1, 2, 3, 4, 5, 6]


def test_a_guarded_action_is_recovered_by_a_small_search():
    # `sequence(alone[2], north_east)` is one edit (a condition inserted first) from the
    # best one-action tree, where the polish starts
    cfg = SimConfig(ticks=30, agents=12)
    init = random_initial_positions(3, 12, cfg)
    target = parse_node("sequence(alone[2], north_east)")
    h0 = unit_headings(np.random.default_rng(1).random(12) * 2 * np.pi)
    pos = simulate_nodes([target], init[None], h0[None], np.zeros((1, 30, 12)), cfg)[0]
    obs = Trajectory(positions=pos, dt=1.0, arena=(8.0, 8.0))
    gp = GPConfig(population=12, generations=2)
    res = extract_extended(obs, SearchConfig(seed=0), cfg, gp, polish=1)
    assert res.fitness == 0.0
    found = simulate_nodes([res.tree], init[None], h0[None], np.zeros((1, 30, 12)), cfg)[0]
    assert np.array_equal(found, pos)  # the same motion bit for bit
    starts = [t.text for t, _ in polish_starts(res.ranking, 1)]
    best_short = {}
    for t, _ in res.ranking:
        best_short.setdefault(nodes_and_params(t), t.text)
    assert starts[0] == res.ranking[0][0].text and len(starts) == len(set(starts))
    assert {best_short[c] for c in best_short if c <= 4} <= set(starts)
    assert polish_starts(res.ranking, 0) == []
    again = extract_extended(obs, SearchConfig(seed=0), cfg, gp, polish=1)
    assert (again.tree, again.noise, again.ranking) == (res.tree, res.noise, res.ranking)


def test_an_exact_fit_keeps_only_the_short_polish_starts():
    # a deterministic tree at 0 fits exactly: the worse long tree is no longer a start,
    # the short one is; a noisy tree at 0 or below fits nothing exactly
    noisy = parse_node("sequence(fallback(neighbours_at_least[3,1], north_west), noise[120])")
    fit = parse_node("sequence(north_west, north_west, separation)")
    long = parse_node("sequence(fallback(neighbours_at_least[5,2], keep_heading), inertia[0.9])")
    short = parse_node("sequence(north_west)")

    def starts(ranking):
        return [t.text for t, _ in polish_starts(ranking, 3)]

    rest = [(long, 0.6), (short, 2.4)]
    assert starts([(noisy, -0.02), (fit, 0.0), *rest]) == [noisy.text, fit.text, short.text]
    assert long.text in starts([(noisy, -0.02), (fit, 0.1), *rest])
    assert long.text in starts([(noisy, 0.0), *rest])


def test_a_random_target_is_chosen_on_fresh_seeds():
    # `sequence(random)` is the answer though a bigger noisy tree scores better on the
    # search's seeds; the answer and its noise come from 4 fresh seed sets
    cfg = SimConfig(ticks=30, agents=12)
    init = random_initial_positions(5, 12, cfg)
    pos = simulate_trees([parse_tree("R")], init[None], [7], cfg)[0]
    obs = Trajectory(positions=pos, dt=1.0, arena=(8.0, 8.0))
    gp = GPConfig(population=12, generations=2)
    res = extract_extended(obs, SearchConfig(seed=0), cfg, gp, polish=0)
    assert res.tree.text == "sequence(random)" and res.noise > 0.0
    again = extract_extended(obs, SearchConfig(seed=0), cfg, gp, polish=0)
    assert (again.tree, again.noise, again.fitness) == (res.tree, res.noise, res.fitness)
    other = extract_extended(obs, SearchConfig(seed=1), cfg, gp, polish=0)
    assert other.noise != res.noise  # other seeds, other fresh sets


def test_fit_against_complexity_is_the_best_score_of_each_complexity():
    ranking = [
        (parse_node("sequence(cohesion[4], NE, R)"), 1.0),
        (parse_node("sequence(A, NE, R)"), 1.1),
        (parse_node("sequence(alignment[2], NE)"), 1.2),
        (parse_node("sequence(NE, R)"), 1.3),
        (parse_node("sequence(NE)"), 3.0),
    ]
    assert _by_size(ranking) == [
        {"complexity": 2, "fitness": 3.0, "tree": "sequence(north_east)"},
        {"complexity": 3, "fitness": 1.3, "tree": "sequence(north_east, random)"},
        {"complexity": 4, "fitness": 1.1, "tree": "sequence(aggregation, north_east, random)"},
        {"complexity": 6, "fitness": 1.2, "tree": "sequence(alignment[2], north_east)"},
        {"complexity": 7, "fitness": 1.0, "tree": "sequence(cohesion[4], north_east, random)"},
    ]
