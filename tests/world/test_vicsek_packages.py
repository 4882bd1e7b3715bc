"""Other people's periodic Vicsek simulators from PyPI (pyvicsek 0.3.0, vicsekerel 1.0.0),
fetched into the cache and run from their files: their output is detected as periodic,
with their period and speed (issue 10); pyvicsek with walls added, and boids 0.2.1 driven
headless (issue 12). Skipped when the registry cannot be reached."""

import math
import random

import numpy as np
import pytest

from swarmrules.observation import Trajectory, read_trajectory, write_csv_long
from swarmrules.video import reference_data
from swarmrules.world import infer_world


def fetched(name: str):
    try:
        return reference_data.fetch_package(name)
    except OSError as exc:
        pytest.skip(f"{name} {reference_data.PACKAGES[name]} cannot be fetched: {exc}")


def world_of(tmp_path, positions, fps, arena):
    path = tmp_path / "flock.csv"  # a CSV holds neither the frame rate nor the arena
    write_csv_long(Trajectory(positions=positions, dt=1.0 / fps, arena=arena), path)
    world, _, _ = infer_world(read_trajectory(path, fps=fps))
    return world


def test_pyvicsek_flock_is_periodic_with_its_box_and_speed(tmp_path):
    fetched("pyvicsek")
    pos = reference_data.pyvicsek_run(60, 10.0, 0.3, 0.3, 1.0, 150, seed=0)
    assert pos.min() >= 0 and pos.max() < 10.0  # pyvicsek wraps onto [0, L)
    world = world_of(tmp_path, pos, 1.0, (10.0, 10.0))
    assert world.boundary.value == "periodic"
    np.testing.assert_allclose(world.arena.value, (10.0, 10.0), rtol=1e-3)
    assert world.speed.value == pytest.approx(0.3, rel=1e-3)
    assert world.tick.value == 1.0  # a new heading every step


def test_vicsekerel_flock_is_periodic_with_its_arena_and_speed(tmp_path):
    fetched("vicsekerel")
    # 40 entities at 1 m/s on a 6 x 5 m torus, one frame every 0.1 s for 8 s
    pos = reference_data.vicsekerel_run(40, (6.0, 5.0), 1.0, 0.4, 1.0, 0.1, 8.0, seed=0)
    assert pos.shape == (80, 40, 2)
    world = world_of(tmp_path, pos, 10.0, (6.0, 5.0))
    assert world.boundary.value == "periodic"
    np.testing.assert_allclose(world.arena.value, (6.0, 5.0), rtol=1e-3)
    assert world.speed.value == pytest.approx(1.0, rel=1e-3)
    assert world.tick.value == pytest.approx(0.1)  # headings change every frame


def test_pyvicsek_with_walls_stays_inside_and_reflects(tmp_path):
    fetched("pyvicsek")
    pos = reference_data.pyvicsek_run(30, 5.0, 0.3, 0.3, 1.0, 60, seed=1, walls=True)
    assert pos.min() >= 0.0 and pos.max() <= 5.0
    steps = np.linalg.norm(np.diff(pos, axis=0), axis=-1)
    assert steps.max() <= 0.3 + 1e-12  # a reflected step is shorter, never longer
    assert (steps < 0.3 - 1e-9).any()  # and some were reflected
    world = world_of(tmp_path, pos, 1.0, (5.0, 5.0))
    assert world.boundary.value == "walls"
    assert world.speed.value == pytest.approx(0.3, rel=1e-3)


def test_boids_run_drives_the_package_rules_one_boid_after_the_other():
    fetched("boids")
    pos = reference_data.boids_run(2, 400.0, 300.0, 1, seed=3, visual_range=1000.0)
    draw = random.Random(3)
    b = [[draw.uniform(0, 400), draw.uniform(0, 300), draw.uniform(-5, 5), draw.uniform(-5, 5)]
         for _ in range(2)]  # fmt: skip
    np.testing.assert_array_equal(pos[0], [[b[0][0], b[0][1]], [b[1][0], b[1][1]]])
    for i, j in ((0, 1), (1, 0)):  # boid 1 sees boid 0 already moved
        me, other = b[i], b[j]
        for k in (0, 1):  # cohesion 0.01 towards the centre of both (itself included)
            me[2 + k] += ((me[k] + other[k]) / 2 - me[k]) * 0.01
        if math.dist(me[:2], other[:2]) < 20:
            for k in (0, 1):
                me[2 + k] += (me[k] - other[k]) * 0.05
        for k in (0, 1):  # alignment 0.05 towards the mean velocity of both
            me[2 + k] += ((me[2 + k] + other[2 + k]) / 2 - me[2 + k]) * 0.05
        speed = math.hypot(me[2], me[3])
        if speed > 5:
            me[2], me[3] = me[2] / speed * 5, me[3] / speed * 5
        for k, size in ((0, 400), (1, 300)):  # margin 20, turning speed 1
            me[2 + k] += 1 if me[k] < 20 else -1 if me[k] > size - 20 else 0
        me[0] += me[2]
        me[1] += me[3]
    np.testing.assert_allclose(pos[1], [b[0][:2], b[1][:2]], rtol=0, atol=1e-9)
