"""The machine-readable verdict includes the fit; each channel's share of the distance."""

import numpy as np
import pytest

from swarmrules.config import SearchConfig, SimConfig
from swarmrules.fitness import Normaliser
from swarmrules.metrics import CHANNELS
from swarmrules.observation import Trajectory
from swarmrules.report import assess
from swarmrules.report.confidence import verdict_kind
from swarmrules.report.fidelity import _pair_sums, channel_shares
from swarmrules.search import extract


def test_shares_are_hand_computed():
    norm = Normaliser(lo=np.zeros(9), scale=np.ones(9))
    observed = np.zeros((2, 9))
    observed[:, 0] = 1.0  # com_x off by 1 in both frames
    observed[1, 7] = 1.0  # nn_distance off by 1 in one frame
    runs = np.zeros((3, 2, 9))
    runs[1, 0, 7] = 0.5  # the runs differ a little in nn_distance only
    shares = {c["channel"]: c for c in channel_shares(observed, runs, norm)}
    # squared distances: com_x 2 per run; nn_distance (1 + 1 + 0.25 + 1 + 1 + 1) / 3
    nn = (1.0 + (0.25 + 1.0) + 1.0) / 3
    assert shares["com_x"]["share"] == pytest.approx(2.0 / (2.0 + nn))
    assert shares["nn_distance"]["share"] == pytest.approx(nn / (2.0 + nn))
    assert sum(c["share"] for c in shares.values()) == pytest.approx(1.0)
    assert shares["com_x"]["ratio"] is None and not shares["com_x"]["reproduced"]
    between = np.sqrt((0.25 + 0.25 + 0.0) / 3)
    assert shares["nn_distance"]["ratio"] == pytest.approx(np.sqrt(nn) / between)
    assert shares["com_y"]["reproduced"] and shares["com_y"]["share"] == 0.0


def test_pair_sums_equal_all_pairs_at_once_bit_for_bit():
    # the run-by-run loop (bounded memory) against the pairs' differences all at once
    z = np.random.default_rng(3).normal(size=(7, 50, 9))
    i, j = np.triu_indices(len(z), 1)
    at_once = ((z[i] - z[j]) ** 2).sum(axis=1)
    assert np.array_equal(_pair_sums(z), at_once)
    assert np.array_equal(_pair_sums(z).mean(axis=0), at_once.mean(axis=0))


def test_a_planted_target_is_unique_and_its_shares_sum_to_one(stochastic_case):
    _, _, judged = stochastic_case
    record = judged.confidence.to_dict()
    assert record["verdict"] == "unique" and record["verdict_kind"] == "unique"
    channels = record["fidelity"]["channels"]
    assert [c["channel"] for c in channels] == list(CHANNELS)
    assert sum(c["share"] for c in channels) == pytest.approx(1.0)
    assert record["fidelity"]["not_reproduced"] == []


def _zigzag(frames=31, agents=10):
    """Agents that step east and west in turn: no Sequence of the nine actions does that
    (their motion is a function of the positions, and these repeat every two ticks)."""
    rng = np.random.default_rng(5)
    start = np.column_stack([rng.uniform(1, 7, agents), rng.uniform(1, 7, agents)])
    start = start[np.argsort(start[:, 1])]
    start[:, 1] = np.linspace(0.5, 7.5, agents)  # 0.78 m apart: never touching
    swing = np.where(np.arange(frames) % 2 == 1, 0.9, 0.0)
    pos = np.repeat(start[None], frames, axis=0)
    pos[:, :, 0] = np.clip(pos[:, :, 0], 0.5, 6.5) + swing[:, None]
    return Trajectory(positions=pos, dt=1.0, arena=(8.0, 8.0))


def test_a_swarm_outside_the_grammar_gets_no_good_fit():
    obs = _zigzag()
    search = SearchConfig(population=20, generations=6, seed=3)
    result = extract(obs, search, SimConfig(agents=10))
    conf = assess(result, obs, seeds=8).confidence
    assert conf.verdict == "no good fit" and verdict_kind(conf.verdict) == "no good fit"
    assert not conf.fidelity.good
    assert "not reproduced well" in conf.explanation  # the old explanation is kept
    assert "max_shift" in conf.fidelity.not_reproduced


def _pair(gap: float, bits: int):
    """The chosen `sequence(NE, R)` (complexity 3) and a rival ``bits`` more complex,
    ``gap`` better on 4 fresh sets, each with a deviation of 0.1 over them (the
    differences constant, so the paired standard error is 0)."""
    from swarmrules.report.confidence import Alternative
    from swarmrules.trees.extended import parse_node

    sd = 0.1 * np.array([-1.5, -0.5, 0.5, 1.5]) / np.std([-1.5, -0.5, 0.5, 1.5], ddof=1)
    rival = (
        "sequence(alignment[4], NE, R)" if bits == 4 else "sequence(cohesion[4], C, NE, R)"
    )  # 7, 8
    chosen = Alternative(parse_node("sequence(NE, R)"), 1.0, 1.0 + sd, complexity=3)
    other = Alternative(
        parse_node(rival), 1.0, 1.0 - gap + sd, -gap, 0.0, 0.0, False, False, 3 + bits
    )
    return chosen, other


def test_rivals_follow_the_search_rule():
    from swarmrules.report.confidence import _rivals
    from swarmrules.search.extended import choose, complexity, width

    se = np.sqrt(2 * 0.01 / 4)  # 0.0707: each tree's own spread, as choose has it
    for bits in (4, 5):
        for gap in (0.15, 0.205, 0.215, 0.22, 0.23, 0.35):
            chosen, other = _pair(gap, bits)
            rivals, aside = _rivals([chosen, other])
            # the report lists the rival exactly when choose would answer it instead
            fresh = np.column_stack([other.scores, chosen.scores])
            ranking = [(other.tree, 1.0), (chosen.tree, 1.0)]
            assert (rivals == [other]) == (gap > width(bits) * se)
            assert (rivals == [other]) == (choose(ranking, fresh)[1] == 0)
            assert (aside == [other]) != (rivals == [other])
    # hand-computed: width(4) x se = 2.9841 x 0.0707 = 0.2110; width(5): 3.1902, 0.2256.
    # Before, 2 deviations of the chosen tree (0.2): 0.205 was a rival at 4 and 5 bits
    assert complexity(_pair(0.2, 5)[1].tree) == 8
    assert not _rivals(list(_pair(0.205, 4)))[0] and _rivals(list(_pair(0.215, 4)))[0]
    assert not _rivals(list(_pair(0.22, 5)))[0] and _rivals(list(_pair(0.23, 5)))[0]
