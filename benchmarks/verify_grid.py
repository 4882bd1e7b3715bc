"""Verification, not a speed figure: the cell-list paths of big swarms are bit for bit the
brute-force loops.

For many (tree, start, headings, world) cases, on walls and on tori, simulates each
swarm with the simulator's pair searches through cell lists (``grid=make_grid(...)``)
and by brute force (``grid=None``, the code every swarm ran before), and measures each
trajectory with the metrics' pairwise pass frame by frame (``by_frame=True``) and over
all frames at once (``by_frame=None``); compares with ``np.array_equal``::

    .venv/bin/python benchmarks/verify_grid.py --cases 600

Both paths are forced on every case, whatever its size, so that small swarms (rings of
cells that wrap on small tori, a single cell) are covered too. Cases: 1-6 leaves over
the nine actions (and the failing leaf), 1-1,500 agents at densities from sparse to
packed, random, packed and overlapping starts, other radii, speeds, sensing and
perception ranges; trajectories for the metrics also on lattices (exact ties) and
uniform random points. Exits 1 when any case differs.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from swarmrules.config import SimConfig  # noqa: E402
from swarmrules.metrics import close, pairs  # noqa: E402
from swarmrules.metrics import kernels as metric_kernels  # noqa: E402
from swarmrules.simulation import kernels as sim_kernels  # noqa: E402
from swarmrules.simulation.simulate import _kernel_params  # noqa: E402
from verify_walls import WORLDS, _start  # noqa: E402

SIZES = [1, 2, 3, 5, 8, 20, 40, 64, 100, 150, 300, 600, 1000, 1500]


def _world(rng: np.random.Generator, agents: int, k: int) -> dict:
    """One of the walls worlds, scaled to hold the agents at a random density."""
    world = dict(WORLDS[k % len(WORLDS)])
    r = world.get("radius", 0.25)
    w, h = world.get("arena", [8.0, 8.0])
    fill = rng.choice([0.02, 0.1, 0.25])  # area of the discs over the arena's
    scale = max(1.0, np.sqrt(agents * (2 * r) ** 2 / (fill * w * h)))
    world["arena"] = [float(w * scale), float(h * scale)]
    if k % 2:
        world["boundary"] = "periodic"
    return world


def _case(rng: np.random.Generator, k: int) -> tuple[SimConfig, np.ndarray, np.ndarray, np.ndarray]:
    agents = int(rng.choice(SIZES))
    world = _world(rng, agents, k)
    cfg = SimConfig(**{key: tuple(v) if key == "arena" else v for key, v in world.items()})
    initial = _start(rng, agents, world)
    if cfg.period is not None:
        initial = initial % np.array(cfg.period)
    leaves = rng.integers(0, 9, int(rng.integers(1, 7)))
    if rng.random() < 0.03:
        leaves[rng.integers(len(leaves))] = 9  # the failing leaf
    ticks = int(rng.integers(5, 61))
    headings = rng.random((ticks, agents)) * 2 * np.pi
    return cfg, np.pad(leaves, (0, 6 - len(leaves)), constant_values=-1), initial, headings


def _metrics(traj: np.ndarray, cfg: SimConfig, by_frame: bool | None) -> np.ndarray:
    frames, agents = traj.shape[:2]
    out = np.zeros((frames, 9))
    scratch, order = metric_kernels.make_scratch(frames, agents)
    args = (traj, cfg.sensing_distance, 0.1, out, scratch, order, cfg.period, by_frame)
    metric_kernels.trajectory_metrics(*args)
    return out


def _close_equal(traj: np.ndarray, cfg: SimConfig) -> bool:
    """The close pairs of beta_index by groups (``close.close_pairs``, used from
    ``GROUPS_MIN`` agents) equal the pass over all pairs, on any swarm size, at the
    metrics' own threshold (frame 0's mean pair distance)."""
    frames, agents = traj.shape[:2]
    fp = metric_kernels.padded_frames(frames)
    rows = np.pad(traj, ((0, fp - frames), (0, 0), (0, 0)), mode="edge").transpose(1, 0, 2)
    x, y = np.ascontiguousarray(rows[..., 0]), np.ascontiguousarray(rows[..., 1])
    i, j = np.triu_indices(agents, 1)
    d = traj[0, j] - traj[0, i]
    if cfg.period is not None:
        d -= np.array(cfg.period) * np.floor(d / np.array(cfg.period) + 0.5)
    beta2 = metric_kernels.sq_bound_lt(np.sqrt((d**2).sum(-1)).mean()) if agents > 1 else 0.0
    counts = []
    for kernel in (pairs.close_pairs, close.close_pairs):
        out = np.zeros(fp)
        kernel(x, y, agents, fp, beta2, out, cfg.period)
        counts.append(out)
    return np.array_equal(*counts)


def _points(rng: np.random.Generator, k: int) -> tuple[np.ndarray, SimConfig]:
    """A trajectory of random or lattice points (exact ties) for the metrics alone."""
    agents = int(rng.choice(SIZES))
    side = 8.0 * np.sqrt(max(agents, 20) / 20)
    cfg = SimConfig(arena=(side, side), boundary="periodic" if k % 2 else "walls")
    pos = rng.uniform(0, side, (int(rng.integers(1, 30)), agents, 2))
    if k % 4 < 2:
        pos = np.round(pos * 10) / 10 % side  # a lattice of 0.1 m: many equal distances
    return pos, cfg


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=600, help="number of cases (default 600)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the cases (default 0)")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    same_sim = same_met = same_pts = same_close = 0
    sizes = []
    start = time.perf_counter()
    for k in range(args.cases):
        cfg, leaves, initial, headings = _case(rng, k)
        sizes.append(initial.shape[0])
        params = _kernel_params(cfg)
        runs = []
        for grid in (None, sim_kernels.make_grid(initial.shape[0], params)):
            out = np.zeros((headings.shape[0] + 1, *initial.shape))
            sim_kernels.simulate_one(leaves, initial, headings, params, out, cfg.period, grid)
            runs.append(out)
        same_sim += np.array_equal(runs[0], runs[1])
        same_met += np.array_equal(_metrics(runs[0], cfg, None), _metrics(runs[0], cfg, True))
        pos, pcfg = _points(rng, k)
        same_pts += np.array_equal(_metrics(pos, pcfg, None), _metrics(pos, pcfg, True))
        same_close += _close_equal(runs[0], cfg) + _close_equal(pos, pcfg)
    n = args.cases
    print(f"trajectories: {same_sim} of {n} cases bit for bit equal, cell lists vs brute force")
    print(f"their nine metric channels: {same_met} of {n} equal, frame by frame vs all at once")
    print(f"metrics of random and lattice points: {same_pts} of {n} equal")
    print(f"close pairs by groups against all pairs: {same_close} of {2 * n} equal")
    print(f"(agents {min(sizes)}-{max(sizes)}, walls and tori, seed {args.seed}, "
          f"{time.perf_counter() - start:.0f} s)")  # fmt: skip
    sys.exit(0 if same_sim == same_met == same_pts == n and same_close == 2 * n else 1)


if __name__ == "__main__":
    main()
