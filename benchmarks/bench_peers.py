"""Other people's swarm models given to `swarmrules extract` (issues 10 and 12).

Each peer is a model written independently of swarmrules' simulator, run with a fixed
seed in its own units, written as a CSV (frame,id,x,y) and extracted as a user would:
`swarmrules extract FILE --fps F --json --no-report`, once under the default extended
grammar and once with `--grammar paper` (the nine actions). Nothing else is given: the
world (tick, speed, radius, arena, walls or torus) is inferred from the file.

- ``boids``: boids 0.2.1 from PyPI (its update functions, driven headless in its own
  loop order; `reference_data.boids_run`), 30 boids in a 400 x 300 px window, 60 fps;
- ``pyvicsek``: pyvicsek 0.3.0, periodic, 40 particles, 8 m square, 0.3 m/step, vectorial
  noise 0.3, reach 1 m; ``pyvicsek-walls``: the same with reflecting walls added;
- ``vicsekerel``: vicsekerel 1.0.0, periodic, 40 entities, 6 x 5 m, 1 m/s, angular noise
  0.4, reach 1 m, 10 fps;
- ``vicsek-walls``: textbook Vicsek (ours, below), reflecting walls, 20 agents;
- ``boids-walls``: textbook Reynolds boids (ours, below) with walls, 20 agents.

The packages are fetched from PyPI into the cache (`reference_data.fetch_package`),
never installed. Prints one JSON line per peer and a table (peer, frame time, agents,
extended tree, fidelity ratio and level; paper tree, ratio, level).

    nice -n 5 .venv/bin/python benchmarks/bench_peers.py -o runs/peers
    nice -n 5 .venv/bin/python benchmarks/bench_peers.py --peers pyvicsek,boids

``--own-rules``: no search; each peer's own update rule written as trees of the extended
grammar (on its parameter grid, and with the peer's exact ranges and noise where they
fall between grid values) and judged by the fidelity, over 3-tick windows as the search
scores (``window 3``) and as free runs from frame 1 to the end (``window none``), with
64 runs and a normaliser fixed by every paper Sequence of 1-2 leaves: what the grammar
can express, apart from what the search finds.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from swarmrules.config import SearchConfig
from swarmrules.metrics.motion import ALL_CHANNELS
from swarmrules.observation import Trajectory, read_trajectory, write_csv_long
from swarmrules.report.fidelity import fidelity
from swarmrules.search.extended import build_ext_evaluator, paper_seeds
from swarmrules.search.extract import _streams
from swarmrules.trees import ACTIONS
from swarmrules.trees.extended import ACT, COND, CONDITIONS, SEQ, Node
from swarmrules.video import reference_data
from swarmrules.world import infer_world
from swarmrules.world.model import given_by_file, to_model


# ----------------------------------------------------------------------- our peers
def vicsek(seed: int, agents=20, ticks=100, arena=8.0, radius=1.0, noise=0.5, speed=0.3):
    """Textbook Vicsek (2D, reflecting walls): each tick a heading is the mean heading of
    the agents within ``radius`` (its own included) plus uniform noise in
    [-noise/2, noise/2]; positions move ``speed`` along it; a wall reflects."""
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0.25, arena - 0.25, (agents, 2))
    theta = rng.uniform(-math.pi, math.pi, agents)
    frames = [pos.copy()]
    for _ in range(ticks):
        d = np.linalg.norm(pos[:, None] - pos[None], axis=-1) <= radius
        mean = np.arctan2((d * np.sin(theta)[None]).sum(1), (d * np.cos(theta)[None]).sum(1))
        theta = mean + rng.uniform(-noise / 2, noise / 2, agents)
        pos = pos + speed * np.stack([np.cos(theta), np.sin(theta)], 1)
        for axis in (0, 1):
            low, high = pos[:, axis] < 0.25, pos[:, axis] > arena - 0.25
            pos[low, axis] = 0.5 - pos[low, axis]
            pos[high, axis] = 2 * (arena - 0.25) - pos[high, axis]
            flip = low | high
            if axis == 0:
                theta[flip] = math.pi - theta[flip]
            else:
                theta[flip] = -theta[flip]
        frames.append(pos.copy())
    return np.stack(frames)


def boids(seed: int, agents=20, ticks=100, arena=8.0, speed=0.3):
    """Textbook Reynolds boids with walls: velocity += cohesion (towards the centroid of
    the flockmates within 2) + alignment (their mean velocity) + separation (away from
    those within 0.6) + a push off the walls within 1; speed clamped to ``speed``."""
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0.5, arena - 0.5, (agents, 2))
    vel = rng.normal(0, speed, (agents, 2))
    frames = [pos.copy()]
    for _ in range(ticks):
        off = pos[None] - pos[:, None]
        dist = np.linalg.norm(off, axis=-1) + np.eye(agents) * 1e9
        near = dist < 2.0
        close = dist < 0.6
        n = np.maximum(near.sum(1, keepdims=True), 1)
        cohesion = (near[..., None] * off).sum(1) / n
        align = (near[..., None] * vel[None]).sum(1) / n - vel
        separate = -(close[..., None] * off / dist[..., None] ** 2).sum(1)
        wall = (pos < 1.0) * 1.0 - (pos > arena - 1.0) * 1.0
        vel = vel + 0.05 * cohesion + 0.1 * align + 0.1 * separate + 0.2 * wall
        s = np.linalg.norm(vel, axis=1, keepdims=True)
        vel = np.where(s > speed, vel * speed / np.maximum(s, 1e-12), vel)
        pos = np.clip(pos + vel, 0.25, arena - 0.25)
        frames.append(pos.copy())
    return np.stack(frames)


# ----------------------------------------------------------------------- the peers
@dataclass(frozen=True)
class Peer:
    what: str
    fps: float
    run: Callable[[int], np.ndarray]  # seed -> (frames, agents, 2), the peer's units


PEERS = {
    "boids": Peer(
        "boids 0.2.1 (PyPI), 30 boids, 400 x 300 px, its defaults",
        60.0,
        lambda seed: reference_data.boids_run(30, 400.0, 300.0, 150, seed),
    ),
    "pyvicsek": Peer(
        "pyvicsek 0.3.0 (PyPI), periodic, 40 particles, 8 m, 0.3 m/step, noise 0.3",
        1.0,
        lambda seed: reference_data.pyvicsek_run(40, 8.0, 0.3, 0.3, 1.0, 100, seed),
    ),
    "pyvicsek-walls": Peer(
        "pyvicsek 0.3.0 (PyPI), reflecting walls added, otherwise as pyvicsek",
        1.0,
        lambda seed: reference_data.pyvicsek_run(40, 8.0, 0.3, 0.3, 1.0, 100, seed, walls=True),
    ),
    "vicsekerel": Peer(
        "vicsekerel 1.0.0 (PyPI), periodic, 40 entities, 6 x 5 m, 1 m/s, noise 0.4, 10 fps",
        10.0,
        lambda seed: reference_data.vicsekerel_run(40, (6.0, 5.0), 1.0, 0.4, 1.0, 0.1, 10.0, seed),
    ),
    "vicsek-walls": Peer(
        "textbook Vicsek (ours), reflecting walls, 20 agents, 8 m, 0.3 m/tick, noise 0.5",
        1.0,
        vicsek,
    ),
    "boids-walls": Peer(
        "textbook Reynolds boids (ours) with walls, 20 agents, 8 m, at most 0.3 m/tick",
        1.0,
        boids,
    ),
}


def _extract(csv: Path, fps: float, grammar: str, out: Path, extra: list[str]) -> dict:
    cli = Path(sys.executable).with_name("swarmrules")  # the console script beside python
    cmd = [str(cli), "extract", str(csv), "--fps", str(fps), "--grammar", grammar]
    cmd += ["--json", "--no-report", "-o", str(out), *extra]
    t0 = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    if done.returncode:
        lines = done.stderr.strip().splitlines() or ["(no message)"]
        return {"error": lines[-1], "command": " ".join(cmd)}
    record = json.loads(done.stdout)
    fid = record["fidelity"]
    return {
        "tree": record["tree"],
        "ratio": fid["ratio"],
        "level": fid["level"],
        "typicality": fid["typicality"],
        "not_reproduced": fid.get("not_reproduced"),
        "verdict": record["verdict"],
        "seconds": wall,
        "world": {
            k: v["value"] for k, v in record["world"].items() if isinstance(v, dict) and "how" in v
        },
    }


def write_peer(name: str, seed: int, folder: Path) -> tuple[Path, np.ndarray]:
    """The peer's run as ``folder/NAME.csv`` (frame,id,x,y; no frame time, no arena)."""
    peer = PEERS[name]
    pos = peer.run(seed)
    csv = folder / f"{name}.csv"
    extent = tuple(float(v) for v in np.ptp(pos, axis=(0, 1)))  # not written: a CSV has none
    write_csv_long(Trajectory(positions=pos, dt=1.0 / peer.fps, arena=extent), csv)
    return csv, pos


def run_peer(name: str, seed: int, folder: Path, extra: list[str]) -> dict:
    peer = PEERS[name]
    csv, pos = write_peer(name, seed, folder)
    out = {"peer": name, "what": peer.what, "frame_time": 1.0 / peer.fps}
    out |= {"frames": int(pos.shape[0]), "agents": int(pos.shape[1]), "seed": seed}
    for grammar in ("extended", "paper"):
        out[grammar] = _extract(csv, peer.fps, grammar, folder / f"{name}-{grammar}", extra)
    return out


def _cell(r: dict) -> str:
    if "error" in r:
        return f"error: {r['error']} | | "
    ratio = "–" if r["ratio"] is None else f"{r['ratio']:.2f}"
    return f"`{r['tree']}` | {ratio} | {r['level']}"


def table(records: list[dict]) -> str:
    rows = [
        "| peer | frame time | agents | extended tree | ratio | level "
        "| paper tree | ratio | level |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in records:
        rows.append(
            f"| {r['peer']} | {r['frame_time']:.4g} s | {r['agents']} | "
            f"{_cell(r['extended'])} | {_cell(r['paper'])} |"
        )
    return "\n".join(rows)


# ------------------------------------------------------------ the peers' own rules
def _leaf(name: str, *params: float) -> Node:
    """A leaf with any parameter values (off the grid too: ``leaf`` checks the grid)."""
    return Node(COND if name in CONDITIONS else ACT, name, tuple(float(p) for p in params))


def _seq(*spec) -> Node:
    return Node(SEQ, children=tuple(_leaf(*leaf) for leaf in spec))


_BOIDS = (("alignment", 16), ("cohesion", 16), ("separation_within", 4), ("avoid_walls", 4))
_TEXTBOOK = (("alignment", 8), ("cohesion", 8), ("separation_within", 2), ("avoid_walls", 3))
# each peer's rule in steps and degrees: its reach / step, its noise
OWN_RULES = {
    "pyvicsek": [  # mean heading (itself included) + 0.3 x a random unit vector
        _seq(*[("alignment", 3)] * 3, ("random",)),
        _seq(*[("alignment", 10 / 3)] * 3, ("random",)),
    ],
    "vicsekerel": [  # reach 10 steps, uniform noise 0.4 rad = 22.9 degrees
        _seq(("alignment", 8), ("noise", 30)),
        _seq(("alignment", 10), ("noise", 22.9)),
    ],
    "vicsek-walls": [  # reach 3.33 steps, uniform noise 0.5 rad = 28.6 degrees
        _seq(("alignment", 3), ("noise", 30)),
        _seq(("alignment", 10 / 3), ("noise", 28.6)),
    ],
    "boids": [  # visual range 15 steps, separation 4, margin 4
        _seq(*_BOIDS, ("noise", 15)),
        _seq(*_BOIDS, ("noise", 30), ("inertia", 0.75)),
    ],
    "boids-walls": [  # flockmates within 6.7 steps, separation 2, walls within 3.3
        _seq(*_TEXTBOOK, ("noise", 15)),
        _seq(*_TEXTBOOK, ("noise", 30), ("inertia", 0.75)),
    ],
}
OWN_RULES["pyvicsek-walls"] = OWN_RULES["pyvicsek"]


def model_observation(name: str, seed: int, folder: Path):
    """The peer's CSV read and its world inferred as `extract` does: (obs, sim)."""
    csv, _ = write_peer(name, seed, folder)
    traj = read_trajectory(csv, fps=PEERS[name].fps)
    world, ticked, _ = infer_world(traj, given_by_file(traj))
    return to_model(world, ticked)


def own_rules(name: str, seed: int, folder: Path, runs: int = 64) -> list[dict]:
    obs, sim = model_observation(name, seed, folder)
    out = []
    for window in (3, None):
        first = build_ext_evaluator(
            obs, SearchConfig(seed=0), sim, _streams(0, 4), ALL_CHANNELS, window
        )
        first(paper_seeds(ACTIONS, 2))  # fixes the normaliser, as a search's first batch
        ev = build_ext_evaluator(
            obs, SearchConfig(seed=0, replicates=runs), sim, _streams(0, runs), ALL_CHANNELS,
            window,
        )  # fmt: skip
        for tree in OWN_RULES[name]:
            fid = fidelity(ev.observed, ev.simulate_metrics([tree])[0], first.norm, ALL_CHANNELS)
            out.append(
                {"peer": name, "tree": tree.text, "window": window, "ratio": fid.ratio,
                 "level": fid.level, "typicality": fid.typicality,
                 "not_reproduced": fid.not_reproduced}
            )  # fmt: skip
            print(json.dumps(out[-1]), flush=True)
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--peers", default=",".join(PEERS), help="comma list (default: all)")
    p.add_argument("--seed", type=int, default=0, help="seed of the peer models (0)")
    p.add_argument("-o", "--output", help="folder for the CSVs, extractions and peers.jsonl")
    p.add_argument("--own-rules", action="store_true", help="judge the peers' own rules")
    p.add_argument("extract_args", nargs="*", help="more options for extract, after --")
    args = p.parse_args(argv)
    names = [n.strip() for n in args.peers.split(",") if n.strip()]
    unknown = [n for n in names if n not in PEERS]
    if unknown:
        p.error(f"unknown peer {unknown[0]}; peers: {', '.join(PEERS)}")
    records = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(args.output or tmp)
        folder.mkdir(parents=True, exist_ok=True)
        if args.own_rules:
            rows = [r for name in names for r in own_rules(name, args.seed, folder)]
            with open(folder / "own_rules.jsonl", "w") as f:
                f.writelines(json.dumps(r) + "\n" for r in rows)
            return 0
        for name in names:
            records.append(run_peer(name, args.seed, folder, args.extract_args))
            print(json.dumps(records[-1]), flush=True)
            with open(folder / "peers.jsonl", "w") as f:
                f.writelines(json.dumps(r) + "\n" for r in records)
    print()
    print(table(records))
    return 0


if __name__ == "__main__":
    sys.exit(main())
