"""Genetic programming over the extended grammar: operators, parsimony, and a paper
swarm extracted as its paper tree."""

import numpy as np
import pytest

from swarmrules.config import SearchConfig, SimConfig
from swarmrules.observation import Trajectory
from swarmrules.search.extended import complexity, extract_extended, parsimonious
from swarmrules.search.gp import GPConfig, mutate_node, neighbours, replace_at, subtree_crossover
from swarmrules.simulation import random_initial_positions, simulate_trees
from swarmrules.trees import parse_tree
from swarmrules.trees.extended import canonical, parse_node, random_node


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


def test_parsimony_takes_the_simplest_tree_within_the_tolerance():
    ranking = [
        (parse_node("sequence(cohesion[4], NE, R)"), 1.70),
        (parse_node("sequence(A, NE, R)"), 1.79),
        (parse_node("sequence(A, NE, R, fallback(near_wall[4], alignment[2]))"), 1.79),
        (parse_node("sequence(NE)"), 3.0),
    ]
    assert complexity(ranking[0][0]) == 5 and complexity(ranking[1][0]) == 4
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
