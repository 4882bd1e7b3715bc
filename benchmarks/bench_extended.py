"""Planted extended-grammar targets (issue 12): random trees of the extended grammar
(depth <= 2, <= 6 nodes, conditions included), 20 agents, 100 ticks, the observed
protocol; each extracted with ``extract_extended`` and scored as recovered when the
answer is behaviourally identical to the target: the same canonical form, or the same
motion bit for bit (simulated from the target's start, headings and random streams, and
from 3 more random starts). Prints the share recovered, a per-node-type table (targets
holding each node type, and how many were recovered), the seconds per extraction, and
writes one JSON line per target (with both trees' complexity, the description length
the answer is chosen by); the misses are counted as more complex, as complex or simpler
than their target.

    nice -n 5 .venv/bin/python benchmarks/bench_extended.py --targets 50 -o runs/extended.jsonl

``--paper``: 3-leaf paper targets (the paper's cancelling rule) under the extended
search instead: the issue's "a swarm that follows the paper's grammar still gets the
paper's tree".

Peer models (other people's swarms, and textbook Vicsek and boids with walls) are in
``benchmarks/bench_peers.py``.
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
from swarmrules.search.extended import complexity, extract_extended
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


_DIRECTIONS = ("more complex", "as complex", "simpler")


def _direction(extra: int) -> str:
    """How a missed answer's description length compares with the target's."""
    return _DIRECTIONS[0] if extra > 0 else _DIRECTIONS[1] if extra == 0 else _DIRECTIONS[2]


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
    misses: Counter = Counter()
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
        if not fresh:
            misses[_direction(complexity(res.tree) - complexity(tree))] += 1
        observed_only += here and not fresh
        for kind in node_types(tree):
            holding[kind] += 1
            recovered[kind] += fresh
        line = {
            "target": k,
            "tree": tree.text,
            "found": res.tree.text,
            "complexity": complexity(tree),
            "found_complexity": complexity(res.tree),
            "recovered": fresh,
            "same_form": bool(same_form),
            "same_on_observation": here,
            "fitness": res.fitness,
            "best": res.best.text,
            "best_fitness": res.best_fitness,
            "seed_noise": res.noise,
            "seconds": seconds[-1],
            "cpu_seconds": cpu[-1],
            "fresh_sets": res.fresh_sets,  # the sequential choice's re-scorings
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
    print("  misses: " + ", ".join(f"{misses[k]} {k}" for k in _DIRECTIONS))
    print(f"seconds per extraction: median {np.median(seconds):.1f}, max {max(seconds):.1f}")
    print(f"CPU seconds (user + sys, all threads): median {np.median(cpu):.1f}, max {max(cpu):.1f}")
    print("\nnode type              targets  recovered")
    for kind in [*EXT_ACTIONS, *CONDITIONS, "fallback"]:
        if holding[kind]:
            print(f"{kind:22s} {holding[kind]:7d}  {recovered[kind]:9d}")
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
    p.add_argument(
        "--paper", action="store_true", help="3-leaf paper targets instead of extended ones"
    )
    p.add_argument("-o", "--output")
    args = p.parse_args(argv)
    return run_targets(args)


if __name__ == "__main__":
    sys.exit(main())
