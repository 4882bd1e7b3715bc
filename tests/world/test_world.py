"""The world from the observation: planted worlds recovered, units and axes, periodic
arenas, warnings and overrides (docs/model.md, "The world from the observation")."""

import json
import os

import numpy as np
import pytest

from swarmrules.config import SearchConfig, SimConfig
from swarmrules.observation import read_trajectory, write_csv_long, write_trajectory
from swarmrules.search import build_evaluator
from swarmrules.synthetic import observe
from swarmrules.trees import parse_tree
from swarmrules.world import extract_in_world, given_by_file, infer_world
from swarmrules.world.estimate import (
    closest_approach_radius,
    tick_frames,
    unwrap,
    wall_sides,
    wrap_jumps,
)
from swarmrules.world.extraction import sensing_confidence
from swarmrules.world.sensing import RangedEvaluator, tied_span

EXHAUSTIVE = SearchConfig(method="exhaustive", leaves=3)


def camera(ticks: np.ndarray, k: int) -> np.ndarray:
    """k frames per tick, positions linear between ticks."""
    a, b = ticks[:-1], ticks[1:]
    f = (np.arange(k) / k)[None, :, None, None]
    inner = (a[:, None] + f * (b - a)[:, None]).reshape(-1, *ticks.shape[1:])
    return np.concatenate([inner, ticks[-1:]])


def csv_file(path, positions, arena):
    from swarmrules.observation import Trajectory

    write_csv_long(Trajectory(positions=positions, dt=1.0, arena=arena), path)
    return path


@pytest.fixture(scope="module")
def planted():
    """A swarm in a small, slow world: radius 5 cm, 0.3 m/s, ticks of 0.5 s."""
    world = {"radius": 0.05, "sensing": 0.1, "speed": 0.3, "tick": 0.5}
    cfg = SimConfig(arena=(1.6, 1.6), agents=12, ticks=40, **world)
    return cfg, observe(parse_tree("aggregation, north_east, random"), cfg, 3)


def test_tick_frames_of_interpolated_ticks():
    rng = np.random.default_rng(0)
    ticks = np.cumsum(rng.normal(size=(41, 6, 2)), axis=0)  # a new heading every tick
    k, phase, conf, _ = tick_frames(camera(ticks, 5)[2:])  # the file starts mid-tick
    assert (k, phase) == (5, 3) and conf == "high"
    assert tick_frames(ticks)[0] == 1


def test_wall_sides_by_hand():
    x = np.array([0.25, 0.25, 0.25, 3.0, 5.0])  # three at the low wall, none at the high
    (lo, hi), how = wall_sides(x, 0.25, zero=0.0)
    assert (lo, hi) == (0.0, 5.25)
    assert "low side touched" in how and "lower bound" in how
    (lo, hi), how = wall_sides(np.array([1.0, 2.0, 6.0]), 0.25, zero=0.0)
    assert (lo, hi) == (0.0, 6.25) and "file's zero" in how


def test_planted_world_inferred_from_csv_at_4_frames_per_tick(planted, tmp_path):
    cfg, truth = planted
    path = csv_file(tmp_path / "o.csv", camera(truth.positions, 4), cfg.arena)
    traj = read_trajectory(path, fps=8.0)  # 4 frames per 0.5 s tick
    world, ticked, warnings = infer_world(traj)
    assert warnings == []
    assert world.tick_frames == 4 and world.tick.value == pytest.approx(0.5)
    assert world.speed.value == pytest.approx(0.3, rel=0.02)
    assert world.radius.value == pytest.approx(0.05, rel=0.02)
    w, h = world.arena.value
    assert w == pytest.approx(1.6, rel=0.05) and h == pytest.approx(1.6, rel=0.05)
    assert world.boundary.value == "walls"
    np.testing.assert_allclose(ticked.positions, truth.positions, atol=1e-12)


def test_same_tree_in_m_mm_and_px(planted, tmp_path):
    cfg, truth = planted
    found = []
    for name, factor in (("m", 1.0), ("mm", 1000.0)):
        path = csv_file(tmp_path / f"{name}.csv", truth.positions * factor, cfg.arena)
        found.append(extract_in_world(read_trajectory(path, fps=2.0), EXHAUSTIVE))
    for px_per_m in (20.0, 200.0):  # idtracker.ai: pixels, y down from the top wall
        px = truth.positions * px_per_m
        px[..., 1] = cfg.arena[1] * px_per_m - px[..., 1]
        path = tmp_path / f"px{px_per_m:g}.npy"
        np.save(path, px)
        os.chmod(path, 0o600)
        found.append(extract_in_world(read_trajectory(path, fps=2.0), EXHAUSTIVE))
    trees = {f.result.tree.canonical for f in found}
    assert trees == {parse_tree("aggregation, north_east, random").canonical}
    radii = [f.world.radius.value for f in found]
    np.testing.assert_allclose(radii, [0.05, 50.0, 1.0, 10.0], rtol=1e-6)


def vicsek(seed=0, n=60, size=10.0, speed=0.3, noise=0.3, reach=1.0, steps=150):
    """A tiny Vicsek flock in a periodic square: each step every particle takes the mean
    heading of those within ``reach`` (minimum image), plus uniform noise."""
    rng = np.random.default_rng(seed)
    pos = rng.random((n, 2)) * size
    theta = rng.uniform(-np.pi, np.pi, n)
    out = [pos.copy()]
    for _ in range(steps):
        d = pos[:, None] - pos[None]
        d -= size * np.round(d / size)
        near = (d**2).sum(axis=2) <= reach**2
        theta = np.arctan2(near @ np.sin(theta), near @ np.cos(theta))
        theta += rng.uniform(-noise / 2, noise / 2, n)
        pos = np.mod(pos + speed * np.column_stack([np.cos(theta), np.sin(theta)]), size)
        out.append(pos.copy())
    return np.stack(out)


def test_vicsek_flock_is_periodic(tmp_path):
    path = csv_file(tmp_path / "v.csv", vicsek(), (10.0, 10.0))
    world, _, _ = infer_world(read_trajectory(path, fps=1.0))
    assert world.boundary.value == "periodic"
    w, h = world.arena.value
    assert w == pytest.approx(10.0, rel=0.05) and h == pytest.approx(10.0, rel=0.05)
    assert world.speed.value == pytest.approx(0.3, rel=0.02)


def test_simulated_npz_carries_its_world(tmp_path):
    cfg = SimConfig(agents=8, ticks=10, speed=0.5, tick=2.0, radius=0.2, sensing=0.7)
    traj = observe(parse_tree("R"), cfg, 1)
    back = read_trajectory(write_trajectory(traj, tmp_path / "o.npz"))
    assert back == traj
    assert back.world == {
        "tick": 2.0,
        "speed": 0.5,
        "radius": 0.2,
        "sensing": 0.7,
        "boundary": "walls",
    }
    world, _, _ = infer_world(back, given_by_file(back))
    assert {world.speed.value, world.radius.value, world.sensing.value} == {0.5, 0.2, 0.7}
    assert world.tick.confidence == "exact" and world.tick.value == 2.0


def test_csv_without_fps_warns_and_counts_frames(cli, planted, tmp_path):
    cfg, truth = planted
    path = csv_file(tmp_path / "o.csv", truth.positions, cfg.arena)
    code, out, err = cli("extract", path, "--search", "exhaustive", "--leaves", 1, "--json")
    assert code == 0, err
    assert "warning: the file holds no frame rate" in err
    world = json.loads(out)["world"]
    assert world["units"]["time"] == "frame" and world["frame_interval"]["confidence"] == "none"
    assert world["speed"]["value"] == pytest.approx(0.15, rel=0.02)  # 0.3 m/s x 0.5 s


def test_flags_override_inferred_values(cli, planted, tmp_path):
    cfg, truth = planted
    path = csv_file(tmp_path / "o.csv", truth.positions, cfg.arena)
    args = ("--search", "exhaustive", "--leaves", 1, "--json", "--fps", 2)
    code, out, err = cli("extract", path, *args, "--radius", 0.04, "--sensing", 0.3)
    assert code == 0, err
    world = json.loads(out)["world"]
    assert world["radius"] == {
        "value": 0.04,
        "unit": "file unit",
        "how": "--radius",
        "confidence": "exact",
    }
    assert world["sensing"]["value"] == 0.3 and world["sensing"]["how"] == "--sensing"
    assert world["speed"]["confidence"] != "exact"  # still inferred


def test_sizes_that_do_not_fit_are_refused_before_search(cli, planted, tmp_path):
    cfg, truth = planted
    path = csv_file(tmp_path / "o.csv", truth.positions, cfg.arena)
    code, _, err = cli("extract", path, "--fps", 2, "--radius", 0.5)
    assert code == 2
    assert err.startswith("error: 12 agents of radius 0.5 file unit do not fit")


def test_overlapping_start_warns(planted, tmp_path):
    cfg, truth = planted
    pos = truth.positions.copy()
    pos[0, 1] = pos[0, 0] + [0.03, 0.0]  # two agents 3 cm apart: radius 5 cm
    path = csv_file(tmp_path / "o.csv", pos, cfg.arena)
    traj = read_trajectory(path, fps=2.0)
    _, _, warnings = infer_world(traj, {"radius": (0.05, "--radius")})
    assert any("overlap in the first frame" in w for w in warnings)


# --- periodic worlds and the sensing range ------------------------------------------


@pytest.fixture(scope="module")
def torus():
    """A planted periodic world: radius 4 cm, 0.2 m/s, ticks of 0.4 s, a 1.2 m torus."""
    world = {"radius": 0.04, "sensing": 0.08, "speed": 0.2, "tick": 0.4}
    cfg = SimConfig(arena=(1.2, 1.2), agents=20, ticks=60, boundary="periodic", **world)
    return cfg, observe(parse_tree("north_east, random, clustering"), cfg, 5)


def periodic_camera(ticks: np.ndarray, k: int, period: float) -> np.ndarray:
    """k frames per tick on a torus: linear the short way round, wrapped."""
    d = np.diff(ticks, axis=0)
    d -= period * np.round(d / period)
    f = (np.arange(k) / k)[None, :, None, None]
    inner = (ticks[:-1, None] + f * d[:, None]).reshape(-1, *ticks.shape[1:])
    return np.concatenate([np.mod(inner, period), ticks[-1:]])


def test_planted_periodic_world_inferred_from_csv_in_mm(torus, tmp_path):
    cfg, truth = torus
    frames = periodic_camera(truth.positions, 3, 1.2) * 1000.0
    path = csv_file(tmp_path / "t.csv", frames, (1200.0, 1200.0))
    world, ticked, _ = infer_world(read_trajectory(path, fps=7.5))  # 3 frames per 0.4 s
    assert world.boundary.value == "periodic"
    assert world.tick_frames == 3 and world.tick.value == pytest.approx(0.4)
    np.testing.assert_allclose(world.arena.value, (1200.0, 1200.0), rtol=1e-9)
    assert world.speed.value == pytest.approx(200.0, rel=1e-6)  # mm/s
    # contacts across the seam count: minimum-image approaches
    assert world.radius.value == pytest.approx(40.0, rel=0.01)


def test_closest_approach_across_the_seam_by_hand():
    pos = np.array([[[0.1, 5.0], [9.7, 5.0], [5.0, 1.0]]] * 3)  # 0.4 apart across x = 0
    assert closest_approach_radius(pos)[0] == pytest.approx(np.hypot(4.7, 4.0) / 2)
    assert closest_approach_radius(pos, (10.0, 10.0))[0] == pytest.approx(0.2)


def test_a_fast_agent_wraps_far_into_the_other_side():
    """An agent that moves a fifth of the torus per frame leaves 5% from one edge and
    lands 15% into the other: a jump (the others stand still across the extent)."""
    x = np.array([0.0, 2.0, 4.0, 6.0, 8.0, 9.5, 1.5, 3.5])
    still = np.linspace(0.0, 9.5, 9)
    pos = np.empty((8, 10, 2))
    pos[:, 1:] = np.column_stack([still, still])
    pos[:, 0] = np.column_stack([x, np.full(8, 5.0)])
    jumps = wrap_jumps(pos)
    assert jumps[5, 0, 0] and jumps.sum() == 1
    steps = np.diff(unwrap(pos, (10.0, 10.0))[:, 0, 0])
    np.testing.assert_allclose(steps, [2.0, 2.0, 2.0, 2.0, 1.5, 2.0, 2.0])


def test_ranged_evaluator_leaves_trees_without_separation_as_searched(planted):
    cfg, truth = planted
    search = SearchConfig(method="exhaustive", leaves=1)
    plain = build_evaluator(truth, search, cfg)
    ranged = RangedEvaluator(build_evaluator(truth, search, cfg), [0.05, 0.2])
    trees = [parse_tree(a) for a in ("random", "north_east", "separation", "clustering")]
    got, want = ranged(trees), plain(trees)
    keep = [0, 1, 3]
    np.testing.assert_array_equal(got[keep], want[keep])  # bit for bit
    sep = ranged.tried[parse_tree("separation").canonical]
    assert sorted(sep) == [0.05, 0.1, 0.2] and got[2] == min(sep.values())


def test_separation_range_fitted_with_the_tree(tmp_path):
    """A planted `separation` at 2.5 body lengths (the search starts at one): the tree
    and the range within 5% come back from a CSV in mm."""
    world = {"radius": 0.05, "sensing": 0.25, "speed": 0.04, "tick": 1.0}
    cfg = SimConfig(arena=(1.6, 1.6), agents=30, ticks=60, **world)
    tree = parse_tree("separation, north_east")
    truth = observe(tree, cfg, 2)
    path = csv_file(tmp_path / "s.csv", truth.positions * 1000.0, (1600.0, 1600.0))
    found = extract_in_world(
        read_trajectory(path, fps=1.0), SearchConfig(method="exhaustive", leaves=2)
    )
    assert found.result.tree.canonical == tree.canonical
    assert found.world.sensing.value == pytest.approx(250.0, rel=0.05)
    assert found.world.sensing.confidence != "none"


def test_same_tree_and_world_on_a_torus_in_m_mm_and_px(torus, tmp_path):
    cfg, truth = torus
    frames = periodic_camera(truth.positions, 2, 1.2)
    found = []
    for name, factor in (("m", 1.0), ("mm", 1000.0)):
        path = csv_file(tmp_path / f"{name}.csv", frames * factor, cfg.arena)
        found.append(extract_in_world(read_trajectory(path, fps=5.0), EXHAUSTIVE))
    px = frames * 150.0  # idtracker.ai: 150 px/m, y down
    px[..., 1] = 1.2 * 150.0 - px[..., 1]
    path = tmp_path / "px.npy"
    np.save(path, px)
    os.chmod(path, 0o600)
    found.append(extract_in_world(read_trajectory(path, fps=5.0), EXHAUSTIVE))
    assert {f.result.tree.canonical for f in found} == {
        parse_tree("north_east, random, clustering").canonical
    }
    assert {f.world.boundary.value for f in found} == {"periodic"}
    periods = np.array([f.world.arena.value for f in found]) / [[1.0], [1000.0], [150.0]]
    np.testing.assert_allclose(periods, periods[[0]].repeat(3, axis=0), rtol=1e-9)
    np.testing.assert_allclose(periods, 1.2, rtol=1e-3)


def drift(frames: int = 61, k: int = 3) -> np.ndarray:
    """(frames, 6, 2) in mm: six agents drifting one way and never turning, two of them
    side by side 40 mm apart (centre to centre), the others far apart; sampled at k
    frames per tick of a 7 mm step, so their heading changes are round-off only."""
    start = np.array([[100, 100], [100, 140], [400, 100], [137.3, 491.1], [400, 493.7], [252, 440]])
    t = np.arange(frames)[:, None, None] / k
    return start[None] + t * np.array([5.3, 4.6])[None, None]


def test_a_pure_drift_has_no_observable_tick():
    pos = drift()
    assert np.abs(np.diff(pos, 2, axis=0)).max() > 0  # round-off, as a file holds it
    k, phase, conf, how = tick_frames(pos)
    assert (k, phase, conf) == (1, 0, "none") and "not observable" in how


def test_a_pair_drifting_side_by_side_is_one_contact():
    """The two agents 40 mm apart at every tick are the closest approach 401 times over
    but one contact: the radius is an upper bound, of low confidence."""
    r, conf, how = closest_approach_radius(drift(401, 1))
    assert r == pytest.approx(20.0) and conf == "low"
    assert how.startswith("1 contact (1 pair)")


def test_contacts_counted_by_episode_by_hand():
    """One pair touching at every other tick, 12 times in 24 ticks, a third agent far
    off: 12 episodes of one pair, enough for high confidence; 2 of them are medium."""
    d = np.where(np.arange(24) % 2 == 0, 0.5, 2.0)
    pos = np.zeros((24, 3, 2))
    pos[:, 1, 0] = d
    pos[:, 2] = [50.0, 50.0]
    r, conf, how = closest_approach_radius(pos)
    assert r == pytest.approx(0.25) and conf == "high" and how.startswith("12 contacts (1 pair)")
    assert closest_approach_radius(pos[:6])[1] == "medium"  # 3 contacts
    assert closest_approach_radius(pos[:4])[1] == "low"  # 2


def test_a_drifting_swarm_reports_what_it_cannot_show(tmp_path):
    path = csv_file(tmp_path / "drift.csv", drift(), (1000.0, 1000.0))
    world, _, _ = infer_world(read_trajectory(path, fps=3.0))
    assert world.tick.confidence == "none" and "not observable" in world.tick.how
    assert world.radius.confidence == "low" and "upper bound" in world.radius.how
    assert world.radius.value == pytest.approx(20.0)


def test_tied_ranges_by_hand():
    """Scores within 5% of the best tie: the span is 1.0 to 1.5, not the best alone."""
    assert tied_span({1.0: 1.00, 1.2: 1.04, 1.5: 1.049, 2.0: 1.051, 0.8: 1.2}) == (1.0, 1.5)
    assert tied_span({1.0: 0.0, 1.1: 1e-10, 1.2: 1e-8}) == (1.0, 1.1)  # a perfect fit


def test_sensing_is_no_surer_than_an_inferred_radius():
    assert sensing_confidence(1.0, 1.2, "exact") == "high"
    assert sensing_confidence(1.0, 1.2, "high") == "high"
    assert sensing_confidence(1.0, 1.2, "low") == "low"  # the radius is an upper bound
    assert sensing_confidence(1.0, 3.0, "high") == "low"  # the span decides
    assert sensing_confidence(1.0, 1.5, "medium") == "medium"
