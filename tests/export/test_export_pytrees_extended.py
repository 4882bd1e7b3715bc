"""The py_trees controller of extended trees: at every tick of simulated runs (walls and
torus, conditions, several agents) its status and step equal the simulator's."""

import dataclasses
import math

import numpy as np
import py_trees
import pytest

from swarmrules.config import SimConfig
from swarmrules.export.pytrees import build_pytrees_extended
from swarmrules.export.pytrees_extended import next_facing
from swarmrules.simulation import draw_headings, random_initial_positions
from swarmrules.simulation.extended import simulate_nodes, step_headings, unit_headings
from swarmrules.trees.extended import COND, parse_node, random_node

ATOL = 1e-12  # the paper actions are summed in tick order, the kernel's in a fixed one
SUCCESS = py_trees.common.Status.SUCCESS
WALLS = SimConfig(agents=9)
TORUS = SimConfig(agents=9, boundary="periodic", arena=(6.0, 6.0))
# a step of 0.35 x 2 = 0.7 m: the trees' distances are in steps
SLOW = SimConfig(agents=9, speed=0.35, tick=2.0)
# bodies too small to touch (separation's range kept): a tick's displacement is the step
TINY = {"radius": 1e-9}


def run(tree, config, seed, ticks=12):
    """A real run (collisions included): frames (ticks + 1, N, 2), the heading state at
    every frame (ticks + 1, N, 2), random's angles (ticks, N) and each frame's last
    displacement (inertia's state; a full step along the heading at frame 0)."""
    n = config.agents
    start = random_initial_positions(seed, n, config)
    angles = draw_headings(seed + 1, ticks, n)
    facing0 = unit_headings(np.random.default_rng(seed + 2).random(n) * 2 * math.pi)
    frames = simulate_nodes([tree], start[None], facing0[None], angles[None], config)[0]
    step = config.speed * config.tick
    facing, last = [facing0], [facing0 * step]
    for t in range(ticks):
        moved, ok = step_headings(frames[t], frames[t + 1], step, config.period)
        facing.append(np.where(ok[:, None], moved, facing[-1]))
        last.append(image(frames[t + 1] - frames[t], config))
    return frames, np.array(facing), angles, np.array(last)


def tiny(config):
    """The world with bodies too small to touch, separation's centre distance kept."""
    sensing = config.sensing_distance - 2 * TINY["radius"]
    return dataclasses.replace(config, radius=TINY["radius"], sensing=sensing)


def simulator_steps(tree, frame, facing, angles, config):
    """Every agent's step from this state, by the simulator: one tick with tiny bodies,
    as the displacement (minimum image) before the walls' clamp is undone below."""
    out = simulate_nodes([tree], frame[None], facing[None], angles[None, None], tiny(config))
    return out[0, 1]


def controller_positions(controller, frame, facing, angles, config, last=None):
    """(statuses, the positions after every agent takes its step: clamped inside the
    tiny bodies' walls, or wrapped on the torus). ``last``: the agents' last
    displacements (None: a full step along the heading, the simulator's start)."""
    statuses, out = [], []
    for i in range(len(frame)):
        others = np.delete(frame, i, axis=0)
        others_facing = np.delete(facing, i, axis=0)
        status, (dx, dy) = controller.tick_agent(
            frame[i], others, facing[i], others_facing, angles[i],
            None if last is None else last[i],
        )  # fmt: skip
        statuses.append(status == SUCCESS)
        x, y = frame[i, 0] + dx, frame[i, 1] + dy
        if config.period is None:
            lo, (w, h) = TINY["radius"], config.arena
            x, y = min(max(x, lo), w - lo), min(max(y, lo), h - lo)
        out.append((x, y))
    return np.array(statuses), np.array(out)


def image(d, config):
    if config.period is None:
        return d
    period = np.asarray(config.period)
    return d - period * np.round(d / period)


def untouched(frame, config):
    """The agents off the walls and touching no other one in ``frame``: tiny bodies
    still meet where agents clamped onto a wall slide along it or pile into a corner,
    and the collision moves them; elsewhere two centres 2e-9 apart never happen."""
    d = image(frame[:, None] - frame[None], config)
    gap = np.sqrt((d**2).sum(axis=-1)) + np.eye(len(frame))
    free = gap.min(axis=1) > 1e-6
    if config.period is None:
        lo, hi = TINY["radius"] + 1e-6, np.asarray(config.arena) - TINY["radius"] - 1e-6
        free &= np.all((frame > lo) & (frame < hi), axis=1)
    return free


def ticks_compared(tree, config, seed, whole=False):
    """Compare the controller with the simulator at every tick of a run: (how many
    steps were taken, whether the root's status differed between agents at a tick).
    Each tick of a real run is compared with one tick of the simulator from its state,
    whose inertia starts from a full step along the heading; ``whole``: the run is the
    tiny bodies' own, each tick compared with its next frame, inertia's state the real
    last displacement (slowed, coasting, clamped at a wall)."""
    frames, facing, angles, last = run(tree, tiny(config) if whole else config, seed)
    controller = build_pytrees_extended(tree, config)
    steps, mixed = 0, False
    for t in range(len(angles)):
        if whole:
            expected = frames[t + 1]
        else:
            expected = simulator_steps(tree, frames[t], facing[t], angles[t], config)
        ok, got = controller_positions(
            controller, frames[t], facing[t], angles[t], config, last[t] if whole else None
        )
        free = untouched(expected, config) if whole else slice(None)
        np.testing.assert_allclose(image(got - expected, config)[free], 0.0, rtol=0, atol=ATOL)
        steps += int(np.sum(np.abs(image(expected - frames[t], config)) > 1e-9))
        mixed |= bool(ok.any() and not ok.all())
    return steps, mixed


@pytest.mark.parametrize("config", [WALLS, TORUS], ids=["walls", "torus"])
def test_every_tick_of_random_trees_matches_the_simulator(config):
    """Six random trees with conditions whose agents move (depth <= 2, <= 6 nodes)."""
    rng = np.random.default_rng(15)  # 12 until noise and inertia joined the grammar
    done, mixed = 0, 0
    while done < 6:
        tree = random_node(rng, max_depth=2, max_size=6, condition_rate=0.5)
        if not any(n.kind == COND for n in tree.nodes()):
            continue
        steps, varied = ticks_compared(tree, config, seed=done)
        if steps:
            done += 1
            mixed += varied
    assert mixed >= 2  # some trees' conditions told agents apart


@pytest.mark.parametrize("config", [WALLS, TORUS], ids=["walls", "torus"])
def test_every_tick_of_runs_with_noise_and_inertia_matches_the_simulator(config):
    """Six random trees holding noise or inertia, in runs of the simulator itself, so
    that inertia's state is each agent's real last displacement."""
    rng = np.random.default_rng(13)
    done, kinds = 0, set()
    while done < 6:
        tree = random_node(rng, max_depth=2, max_size=6, condition_rate=0.35)
        held = tree.names() & {"noise", "inertia"}
        if not held:
            continue
        steps, _ = ticks_compared(tree, config, seed=done, whole=True)
        if steps:
            done += 1
            kinds |= held
    assert kinds == {"noise", "inertia"}


EVERY_NODE = [  # between them, every action, condition and modifier
    "fallback(sequence(near_wall[1], avoid_walls[1]), "
    "sequence(misaligned[45,2], alignment[2], limit_turn[45]), random)",
    "sequence(fallback(neighbours_at_least[2,2], separation_within[1]), cohesion[4], "
    "clustering, keep_heading)",
    "fallback(sequence(neighbour_within[1], separation, stop), "
    "sequence(alone[2], aggregation, north_east), dispersion, south_west)",
    "sequence(limit_turn[22.5], alignment[4], north_west, south_east, random, "
    "fallback(alone[1], limit_turn[90]))",
]


@pytest.mark.parametrize("config", [WALLS, TORUS, SLOW], ids=["walls", "torus", "slow"])
@pytest.mark.parametrize("text", EVERY_NODE, ids=range(len(EVERY_NODE)))
def test_every_node_type_matches_the_simulator_at_every_tick(text, config):
    steps, _ = ticks_compared(parse_node(text), config, seed=4)
    assert steps > 0


def test_conditions_decide_per_agent_as_in_the_simulator():
    """A Fallback whose condition holds for some agents only: those agents stop, the
    others drift north-east (the simulator's run says which did what)."""
    tree = parse_node("fallback(sequence(neighbour_within[2], stop), north_east)")
    config = WALLS
    frames, facing, angles, _ = run(tree, config, seed=3, ticks=1)
    expected = simulator_steps(tree, frames[0], facing[0], angles[0], config)
    statuses, got = controller_positions(
        build_pytrees_extended(tree, config), frames[0], facing[0], angles[0], config
    )
    np.testing.assert_allclose(got, expected, rtol=0, atol=ATOL)
    still = np.all(expected == frames[0], axis=1)
    assert 0 < still.sum() < config.agents and statuses.all()


# --------------------------------------------------------------------------- by hand
def tick(text, position, others, facing, others_facing, config=WALLS, heading=0.0):
    controller = build_pytrees_extended(parse_node(text), config)
    return controller.tick_agent(position, others, facing, others_facing, heading)


def test_limit_turn_bounds_the_step_towards_the_heading():
    # north (NE + NW) from an agent facing east, at most 45 degrees: the step is north-east
    _, (dx, dy) = tick("sequence(north_east, north_west, limit_turn[45])", (4, 4), [], (1, 0), [])
    assert (dx, dy) == pytest.approx((2**-0.5, 2**-0.5), abs=1e-15)
    _, free = tick("sequence(north_east, north_west)", (4, 4), [], (1, 0), [])
    assert free == pytest.approx((0.0, 1.0), abs=1e-15)


def test_misaligned_and_alignment_read_the_neighbours_headings():
    others, facing = [(4.5, 4.0), (7.0, 7.0)], [(0.0, 1.0), (-1.0, 0.0)]
    text = "fallback(sequence(misaligned[45,1], alignment[1]), stop)"
    status, step = tick(text, (4, 4), others, (1, 0), facing)
    # the near neighbour heads north, 90 degrees from east: misaligned; the mean of east
    # and north (its own included) is north-east
    assert status == SUCCESS and step == pytest.approx((2**-0.5, 2**-0.5), abs=1e-15)
    status, step = tick(text, (4, 4), others, (0, 1), facing)  # aligned already: stop
    assert status == SUCCESS and step == (0.0, 0.0)


def test_near_wall_and_avoid_walls_never_act_on_a_torus():
    text = "sequence(near_wall[1], avoid_walls[1])"
    status, step = tick(text, (0.5, 4.0), [], (1, 0), [])
    assert status == SUCCESS and step == pytest.approx((1.0, 0.0))
    status, step = tick(text, (0.5, 4.0), [], (1, 0), [], config=TORUS)
    assert status == py_trees.common.Status.FAILURE and step == (0.0, 0.0)


def test_neighbours_across_the_seam_of_a_torus():
    # (5.8, 3) is 0.4 from (0.2, 3) across the seam of the 6 m torus
    status, step = tick("sequence(neighbour_within[1], cohesion[1])", (0.2, 3.0),
                        [(5.8, 3.0)], (1, 0), [(1, 0)], config=TORUS)  # fmt: skip
    assert status == SUCCESS and step == pytest.approx((-1.0, 0.0))


def test_next_facing_keeps_the_heading_for_tiny_steps():
    assert next_facing((1.0, 0.0), (0.0, 2e-4), 1.0) == (1.0, 0.0)
    assert next_facing((1.0, 0.0), (0.0, 2e-3), 1.0) == (0.0, 1.0)


def test_nodes_are_py_trees_composites_and_behaviours():
    tree = parse_node("fallback(sequence(alone[2], random), alignment[2])")
    root = build_pytrees_extended(tree).root
    assert isinstance(root, py_trees.composites.Selector) and root.memory is False
    seq, align = root.children
    assert isinstance(seq, py_trees.composites.Sequence) and seq.memory is False
    assert [type(c).__name__ for c in seq.children] == ["Alone", "Random"]
    assert type(align).__name__ == "Alignment" and align.values == (2.0,)


def test_a_node_without_a_behaviour_is_refused():
    from swarmrules.errors import InputError
    from swarmrules.export.pytrees import to_pytrees_script_extended
    from swarmrules.trees.extended import ACT, SEQ, Node

    tree = Node(SEQ, children=(Node(ACT, "flying", (1.0,)),))  # a node added to the grammar
    with pytest.raises(InputError, match="no node 'flying'"):
        to_pytrees_script_extended(tree)


def test_noise_turns_by_the_heading_and_inertia_blends_the_last_step():
    # heading 3 pi / 2: a turn of (3/4 - 1/2) x 120 = 30 degrees left of east
    _, step = tick("sequence(north_east, south_east, noise[120])", (4, 4), [], (1, 0), [],
                   heading=1.5 * math.pi)  # fmt: skip
    assert step == pytest.approx((math.cos(math.pi / 6), 0.5), abs=1e-15)
    controller = build_pytrees_extended(
        parse_node("sequence(inertia[0.75], north_east, north_west)"), WALLS
    )
    # no vector: it coasts, 0.75 x its last step; north: 0.75 x last + 0.25 x (0, 1)
    last = (0.4, -0.2)
    assert controller.tick_agent((4, 4), [], (1, 0), [], 0.0, last)[1] == pytest.approx(
        (0.3, 0.1), abs=1e-15
    )
    coast = build_pytrees_extended(parse_node("sequence(inertia[0.5])"), WALLS)
    assert coast.tick_agent((4, 4), [], (1, 0), [], 0.0, last)[1] == (0.2, -0.1)
    halt = build_pytrees_extended(parse_node("sequence(inertia[0.5], stop)"), WALLS)
    assert halt.tick_agent((4, 4), [], (1, 0), [], 0.0, last)[1] == (0.0, 0.0)
