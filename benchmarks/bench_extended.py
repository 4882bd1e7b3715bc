"""Planted extended-grammar targets (issue 12): random trees of the extended grammar
(depth <= 2, <= 6 nodes, conditions included), 20 agents, 100 ticks, the observed
protocol; each extracted with ``extract_extended`` and scored as recovered when the
answer is behaviourally identical to the target: the same canonical form, or the same
motion bit for bit (simulated from the target's start, headings and random streams, and
from 3 more random starts). Prints the share recovered, a per-node-type table (targets
holding each node type, and how many were recovered), the seconds per extraction, and
writes one JSON line per target.

    nice -n 5 .venv/bin/python benchmarks/bench_extended.py --targets 50 -o runs/extended.jsonl

``--paper``: 3-leaf paper targets (the paper's cancelling rule) under the extended
search instead: the issue's "a swarm that follows the paper's grammar still gets the
paper's tree".

Peer models (``--peer vicsek`` / ``--peer boids``): textbook Vicsek alignment (reflecting
walls) and Reynolds boids loops written here, independent of the simulator, extracted
under the paper grammar and the extended grammar; prints each chosen tree and its score.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections import Counter

import numpy as np

from swarmrules.config import SearchConfig, SimConfig
from swarmrules.observation import Trajectory
from swarmrules.search import extract
from swarmrules.search.extended import extract_extended
from swarmrules.search.gp import GPConfig
from swarmrules.simulation import draw_headings, random_initial_positions
from swarmrules.simulation.extended import simulate_nodes, unit_headings
from swarmrules.trees import random_tree
from swarmrules.trees.extended import CONDITIONS, EXT_ACTIONS, canonical, from_paper, random_node


def planted(seed: int, cfg: SimConfig):
    """(target in canonical form, start, initial headings, random headings)."""
    rng = np.random.default_rng(np.random.SeedSequence([12, seed]))
    while True:
        tree = canonical(random_node(rng, max_depth=2, max_size=6))
        if tree.text != "sequence(stop)" and tree.size <= 6:
            break
    init = random_initial_positions(rng, cfg.agents, cfg)
    h0 = unit_headings(rng.random(cfg.agents) * 2 * math.pi)
    heads = draw_headings(rng, cfg.ticks, cfg.agents)
    return tree, init, h0, heads


def same_motion(a, b, init, h0, heads, cfg, extra: int = 3) -> tuple[bool, bool]:
    """Whether ``a`` and ``b`` move bit for bit alike (1) from the target's own start and
    streams, i.e. they would have produced the very observation, and (2) also from
    ``extra`` more random starts and streams (fixed seed)."""
    rng = np.random.default_rng(99)
    starts = [(init, h0, heads)] + [
        (
            random_initial_positions(rng, cfg.agents, cfg),
            unit_headings(rng.random(cfg.agents) * 2 * math.pi),
            draw_headings(rng, cfg.ticks, cfg.agents),
        )
        for _ in range(extra)
    ]
    same = []
    for i, h, s in starts:
        pos = simulate_nodes([a, b], np.stack([i, i]), np.stack([h, h]), np.stack([s, s]), cfg)
        same.append(bool(np.array_equal(pos[0], pos[1])))
    return same[0], all(same)


def node_types(tree) -> set[str]:
    kinds = {n.name for n in tree.nodes() if n.name}
    kinds |= {"fallback" for n in tree.nodes() if n.kind == 1}
    return kinds


def paper_planted(seed: int, cfg: SimConfig):
    """A 3-leaf paper target (cancelling pairs redrawn), simulated by the paper
    simulator: (target as an extended tree, start, initial headings, random headings)."""
    rng = np.random.default_rng(np.random.SeedSequence([13, seed]))
    tree = random_tree(rng, 3)
    init = random_initial_positions(rng, cfg.agents, cfg)
    heads = draw_headings(rng, cfg.ticks, cfg.agents)
    return canonical(from_paper(tree)), init, np.zeros((cfg.agents, 2)), heads


def gp_config(args) -> GPConfig:
    given = {"population": args.population, "generations": args.generations}
    return GPConfig(**{k: v for k, v in given.items() if v is not None})


def run_targets(args) -> int:
    cfg = SimConfig(agents=args.agents, ticks=args.ticks)
    make = paper_planted if args.paper else planted
    gp = gp_config(args)
    found = 0
    holding: Counter = Counter()
    recovered: Counter = Counter()
    seconds = []
    lines = []
    observed_only = 0
    cpu = []
    polish = {} if args.polish is None else {"polish": args.polish}
    chosen = [int(k) for k in args.only.split(",")] if args.only else range(args.targets)
    for k in chosen:
        tree, *start = make(k, cfg)
        init, h0, heads = start
        pos = simulate_nodes([tree], init[None], h0[None], heads[None], cfg)[0]
        obs = Trajectory(positions=pos, dt=1.0, arena=cfg.arena)
        t0, c0 = time.perf_counter(), time.process_time()
        res = extract_extended(obs, SearchConfig(seed=args.seed), cfg, gp, **polish)
        seconds.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        same_form = canonical(res.tree).text == tree.text
        here, fresh = (True, True) if same_form else same_motion(res.tree, tree, *start, cfg)
        found += fresh
        observed_only += here and not fresh
        for kind in node_types(tree):
            holding[kind] += 1
            recovered[kind] += fresh
        line = {
            "target": k,
            "tree": tree.text,
            "found": res.tree.text,
            "recovered": fresh,
            "same_form": bool(same_form),
            "same_on_observation": here,
            "fitness": res.fitness,
            "best": res.best.text,
            "best_fitness": res.best_fitness,
            "seed_noise": res.noise,
            "seconds": seconds[-1],
            "cpu_seconds": cpu[-1],
        }
        print(json.dumps(line), flush=True)
        lines.append(json.dumps(line) + "\n")
        if args.output:
            with open(args.output, "w") as out:
                out.writelines(lines)
    n = len(chosen)
    print(f"\nrecovered {found}/{n} ({100 * found / n:.0f}%): the same canonical form, or")
    print("  bit-identical motion from the target's start and streams and 3 fresh ones")
    print(f"  {observed_only} more move bit for bit as the target on the observation only")
    print(f"  (the data cannot tell them apart): {found + observed_only}/{n}")
    print(f"seconds per extraction: median {np.median(seconds):.1f}, max {max(seconds):.1f}")
    print(f"CPU seconds (user + sys, all threads): median {np.median(cpu):.1f}, max {max(cpu):.1f}")
    print("\nnode type              targets  recovered")
    for kind in [*EXT_ACTIONS, *CONDITIONS, "fallback"]:
        if holding[kind]:
            print(f"{kind:22s} {holding[kind]:7d}  {recovered[kind]:9d}")
    return 0


# ----------------------------------------------------------------------- peer models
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


def run_peer(args) -> int:
    model = {"vicsek": vicsek, "boids": boids}[args.peer]
    pos = model(args.seed)
    step = 0.3  # the models' speed per tick: the simulator moves this far per tick
    cfg = SimConfig(agents=pos.shape[1], ticks=pos.shape[0] - 1, speed=step)
    obs = Trajectory(positions=pos, dt=1.0, arena=(8.0, 8.0))
    t0 = time.perf_counter()
    paper = extract(obs, SearchConfig(seed=0), cfg)
    t1 = time.perf_counter()
    gp = gp_config(args)
    ext = extract_extended(obs, SearchConfig(seed=0), cfg, gp)
    t2 = time.perf_counter()
    paper_ext = extract_extended(obs, SearchConfig(seed=0), cfg, gp, paper_only=True)
    print(f"{args.peer}: paper grammar {paper.tree.text} ({t1 - t0:.1f} s)")
    print(f"  extended grammar: {ext.tree.text}, score {ext.fitness:.3f} ({t2 - t1:.1f} s)")
    print(f"  paper trees under the same score: {paper_ext.tree.text}, {paper_ext.fitness:.3f}")
    print(f"  score ratio paper/extended: {paper_ext.fitness / max(ext.fitness, 1e-12):.2f}")
    return 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--targets", type=int, default=50)
    p.add_argument("--only", help="comma list of target numbers (instead of --targets)")
    p.add_argument("--agents", type=int, default=20)
    p.add_argument("--ticks", type=int, default=100)
    p.add_argument("--population", type=int, help="default: GPConfig's")
    p.add_argument("--generations", type=int, help="default: GPConfig's")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--polish", type=int, help="steepest-descent starts (0: none; default: the search's)"
    )
    p.add_argument("--peer", choices=("vicsek", "boids"))
    p.add_argument(
        "--paper", action="store_true", help="3-leaf paper targets instead of extended ones"
    )
    p.add_argument("-o", "--output")
    args = p.parse_args(argv)
    return run_peer(args) if args.peer else run_targets(args)


if __name__ == "__main__":
    sys.exit(main())
