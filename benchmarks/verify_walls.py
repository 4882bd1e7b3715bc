"""Verification, not a speed figure: walls simulation and metrics are bit for bit as before.

Builds many (tree, start, headings, world) cases, simulates them with the code of a
git revision (``--base``, default ``main``; its ``src`` is unpacked into a temporary
folder and run in a subprocess) and with the working tree, and compares the
trajectories and their metrics with ``np.array_equal``::

    .venv/bin/python benchmarks/verify_walls.py --cases 2000 --base d5983ea

Cases: 1-6 leaves over the nine actions (and the internal failing leaf), 1-150 agents,
random starts, packed piles against a wall or in a corner, overlapping starts, other
radii, arenas, speeds, ticks, sensing and perception ranges. Every world is walls (the
default of both revisions). Exits 1 when any case differs.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
WORLDS = [  # the fields both revisions know
    {},
    {"radius": 0.1},
    {"radius": 0.4, "arena": [12.0, 6.0]},
    {"speed": 0.5, "tick": 0.5},
    {"speed": 2.3, "arena": [20.0, 20.0]},
    {"sensing": 0.2, "perception_range": 2.0},
    {"tick": 1.7, "perception_range": 3.5, "radius": 0.15},
]


def _start(rng: np.random.Generator, agents: int, world: dict) -> np.ndarray:
    """A random, packed or overlapping start inside the world's walls."""
    r = world.get("radius", 0.25)
    w, h = world.get("arena", [8.0, 8.0])
    kind = rng.integers(3)
    if kind == 0:  # uniform, overlaps allowed (the relaxation repairs them)
        return np.column_stack([rng.uniform(r, w - r, agents), rng.uniform(r, h - r, agents)])
    per_row = max(1, int((w - 2 * r) // (2 * r)))
    idx = np.arange(agents)
    grid = np.column_stack([r + 2 * r * (idx % per_row), r + 2 * r * (idx // per_row)])
    if kind == 1:  # packed pile in the south-west corner, exactly touching
        return np.minimum(grid, [w - r, h - r])
    jitter = rng.normal(0.0, 0.2 * r, grid.shape)  # a pile against the north wall, jostled
    pile = np.column_stack([grid[:, 0], h - grid[:, 1]]) + jitter
    return np.clip(pile, [r, r], [w - r, h - r])


def build_cases(count: int, seed: int) -> list[dict]:
    rng = np.random.default_rng(seed)
    cases = []
    for k in range(count):
        world = WORLDS[k % len(WORLDS)]
        r = world.get("radius", 0.25)
        w, h = world.get("arena", [8.0, 8.0])
        cap = max(1, int(0.25 * w * h / (2 * r) ** 2))
        agents = int(min(cap, rng.choice([1, 2, 3, 5, 8, 13, 20, 20, 40, 60, 100, 150])))
        leaves = rng.integers(0, 9, int(rng.integers(1, 7)))
        if rng.random() < 0.03:
            leaves[rng.integers(len(leaves))] = 9  # the failing leaf
        ticks = int(rng.integers(5, 101))
        cases.append(
            {
                "world": world,
                "leaves": np.pad(leaves, (0, 6 - len(leaves)), constant_values=-1),
                "initial": _start(rng, agents, world),
                "headings": rng.random((ticks, agents)) * 2 * np.pi,
            }
        )
    return cases


def run_cases(path: Path, target: Path) -> None:
    """Simulate the cases saved at ``path`` with the importable swarmrules into ``target``."""
    from swarmrules.config import SimConfig
    from swarmrules.metrics import compute_metrics
    from swarmrules.simulation import simulate

    data = np.load(path)
    worlds = json.loads(str(data["worlds"]))
    out = {}
    for k, world in enumerate(worlds):
        cfg = SimConfig(**{key: tuple(v) if key == "arena" else v for key, v in world.items()})
        leaves = data[f"leaves{k}"][None]
        traj = simulate(leaves, data[f"initial{k}"][None], data[f"headings{k}"][None], cfg)
        out[f"out{k}"] = traj
        out[f"met{k}"] = compute_metrics(traj, sensing_distance=cfg.sensing_distance)
    np.savez(target, **out)


def _save(cases: list[dict], path: Path) -> None:
    arrays = {"worlds": json.dumps([c["world"] for c in cases])}
    for k, c in enumerate(cases):
        for key in ("leaves", "initial", "headings"):
            arrays[f"{key}{k}"] = c[key]
    np.savez(path, **arrays)


def base_parser(doc: str) -> argparse.ArgumentParser:
    """The options every verification script has: --base, and --run (subprocess mode)."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--base", default="main", help="git revision to compare with (main)")
    parser.add_argument("--run", type=Path, nargs=2, help=argparse.SUPPRESS)  # subprocess mode
    return parser


def run_base(revision: str, script: str, cases: Path, target: Path, tmp: Path) -> None:
    """Run ``script --run cases target`` with the ``src`` of a git revision (unpacked into
    ``tmp``) as the importable swarmrules."""
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", revision, "src"], check=True, capture_output=True
    ).stdout
    folder = tmp / "base"
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "src.tar").write_bytes(archive)
    with tarfile.open(folder / "src.tar") as tar:
        tar.extractall(folder, filter="data")
    env = {"PYTHONPATH": str(folder / "src"), "PATH": "/usr/bin:/bin"}
    subprocess.run([sys.executable, script, "--run", str(cases), str(target)], check=True, env=env)


def main() -> None:
    parser = base_parser(__doc__)
    parser.add_argument("--cases", type=int, default=2000, help="number of cases (default 2000)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the cases (default 0)")
    args = parser.parse_args()
    if args.run:
        run_cases(*args.run)
        return
    cases = build_cases(args.cases, args.seed)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        _save(cases, tmp / "cases.npz")
        run_base(args.base, __file__, tmp / "cases.npz", tmp / "before.npz", tmp)
        before = np.load(tmp / "before.npz")
        run_cases(tmp / "cases.npz", tmp / "after.npz")
        after = np.load(tmp / "after.npz")
        same = sum(np.array_equal(before[f"out{k}"], after[f"out{k}"]) for k in range(len(cases)))
        metrics = sum(
            np.array_equal(before[f"met{k}"], after[f"met{k}"]) for k in range(len(cases))
        )
    agents = [c["initial"].shape[0] for c in cases]
    print(f"trajectories: {same} of {len(cases)} cases bit for bit equal to {args.base}")
    print(f"their nine metric channels: {metrics} of {len(cases)} bit for bit equal")
    print(f"(agents {min(agents)}-{max(agents)}, {len(WORLDS)} worlds, seed {args.seed})")
    sys.exit(0 if same == metrics == len(cases) else 1)


if __name__ == "__main__":
    main()
