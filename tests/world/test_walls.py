"""Reflecting walls against sliding ones, told from the observation (docs/model.md,
"Reflecting walls"): the contacts by hand, planted swarms of both kinds, the flag."""

import math

import numpy as np
import pytest

from swarmrules.config import SimConfig
from swarmrules.errors import InputError
from swarmrules.observation import Trajectory
from swarmrules.simulation import draw_headings, random_initial_positions
from swarmrules.simulation.extended import simulate_nodes, unit_headings
from swarmrules.synthetic import observe
from swarmrules.trees import parse_tree
from swarmrules.trees.extended import parse_node
from swarmrules.world import infer_world
from swarmrules.world.estimate import side_contacts, wall_kind


def test_side_contacts_by_hand():
    # three agents heading (0.8, 0.6) at a full step of 1 fold back off the plane
    # x = 7.75: (x1 + x2 + sqrt(1 - 0.6^2)) / 2 = 7.75 for each; agent 0's end is the
    # extreme, which could be a clamped position, so it is not counted
    x = np.array([[7.0, 7.3, 7.2], [7.7, 7.4, 7.5]])
    y = np.array([[4.0, 4.0, 4.0], [4.6, 4.6, 4.6]])
    slid, folded, cuts, plane = side_contacts(x, y, 7.7, 1.0, 1.0)
    assert (slid, folded, cuts) == (0, 2, 2) and plane == pytest.approx(7.75)
    # the same on the low side, mirrored about x = 0
    low = side_contacts(-x, y, -7.7, -1.0, 1.0)
    assert low[:3] == (0, 2, 2) and low[3] == pytest.approx(-7.75)
    # sliding agents land on the centres' line again and again; their cut steps fold
    # off no plane
    x = np.array([[7.0, 7.5], [7.75, 7.75], [7.75, 7.75]])
    y = np.array([[4.0, 4.0], [4.6, 4.9], [5.4, 5.8]])
    assert side_contacts(x, y, 7.75, 1.0, 1.0)[:3] == (3, 0, 0)


def test_wall_kind_needs_enough_folds():
    assert wall_kind(0, 20, 25)[:2] == ("reflect", "high")
    assert wall_kind(3, 20, 25)[:2] == ("reflect", "medium")
    assert wall_kind(0, 4, 4)[:2] == ("slide", "none")  # too few folds
    assert wall_kind(12, 2, 30)[:2] == ("slide", "high")
    assert wall_kind(12, 10, 30)[:2] == ("slide", "medium")


def planted_ext(walls: str, seed: int = 3, agents: int = 20, ticks: int = 80) -> Trajectory:
    cfg = SimConfig(agents=agents, ticks=ticks, walls=walls)
    init = random_initial_positions(seed, agents, cfg)[None]
    h0 = unit_headings(np.random.default_rng(seed).uniform(-math.pi, math.pi, (1, agents)))
    heads = draw_headings(seed + 1, ticks, agents)[None]
    tree = parse_node("sequence(alignment[4], noise[60])")
    pos = simulate_nodes([tree], init, h0, heads, cfg)[0]
    return Trajectory(positions=pos, dt=1.0, arena=cfg.arena)  # no world settings


def test_inference_tells_reflecting_from_sliding_walls_on_planted_swarms():
    world, _, _ = infer_world(planted_ext("reflect"))
    assert world.walls.value == "reflect", world.walls.how
    # the arena from the planes the bounces fold off: 8 x 8 (the data stop short of it)
    np.testing.assert_allclose(world.arena.value, (8.0, 8.0), rtol=0.01)
    np.testing.assert_allclose(world.origin, (0.0, 0.0), atol=0.05)
    world, _, _ = infer_world(planted_ext("slide"))
    assert world.walls.value == "slide" and world.walls.confidence == "high", world.walls.how
    for k, text in enumerate(["NW S NW", "A NE R", "R R SE"]):  # the paper's simulator
        traj = observe(parse_tree(text), SimConfig(), k)
        world, _, _ = infer_world(Trajectory(positions=traj.positions, dt=1.0, arena=traj.arena))
        assert world.walls.value == "slide", text


def test_walls_given_by_flag_win_and_bad_values_are_refused(cli, tmp_path):
    traj = planted_ext("reflect", agents=8, ticks=30)
    world, _, _ = infer_world(traj, {"walls": ("slide", "--walls")})
    assert (world.walls.value, world.walls.how, world.walls.confidence) == (
        "slide", "--walls", "exact",
    )  # fmt: skip
    with pytest.raises(InputError, match="walls must be 'slide' or 'reflect'"):
        infer_world(traj, {"walls": ("bounce", "--walls")})
    with pytest.raises(InputError, match="walls must be"):
        SimConfig(walls="bounce")
    path = tmp_path / "o.npz"
    assert cli("simulate", "R", "--agents", 6, "--ticks", 10, "-o", path)[0] == 0
    code, out, err = cli("extract", path, "--grammar", "paper", "--walls", "reflect")
    assert code == 2 and out == ""
    assert err.strip().splitlines()[-1].startswith("error: reflecting walls are simulated")
    assert "Traceback" not in err
