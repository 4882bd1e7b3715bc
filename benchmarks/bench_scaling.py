"""Speed figure: simulation + metrics time per swarm against the swarm size, one thread.

At the paper's density (20 agents in 8 x 8 m, so the arena's side grows as sqrt(N)),
random 3-leaf trees, 100 ticks, walls (``--boundary periodic`` for tori); prints the
table and the exponent of a least-squares fit of log time on log N above 300 agents::

    .venv/bin/python benchmarks/bench_scaling.py            # 20 ... 10,000 agents
    .venv/bin/python benchmarks/bench_scaling.py --quick    # 20 ... 1,000 (make bench)
    .venv/bin/python benchmarks/bench_scaling.py --crossover

``--crossover`` times both paths of each kernel (brute force and cell lists, the
``GRID_MIN`` / ``PAIRS_MIN`` thresholds) from 64 to 1,024 agents instead.
``--json`` prints the figures as one JSON object; ``--cpu`` times the process's CPU
seconds instead of wall seconds (one thread: the same on a quiet machine, less inflated
by other processes on a loaded one).
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from swarmrules.config import SimConfig  # noqa: E402
from swarmrules.metrics import compute_metrics  # noqa: E402
from swarmrules.metrics import kernels as metric_kernels  # noqa: E402
from swarmrules.simulation import kernels as sim_kernels  # noqa: E402
from swarmrules.simulation import random_initial_positions, simulate  # noqa: E402
from swarmrules.simulation.simulate import _kernel_params  # noqa: E402
from swarmrules.trees import encode_batch, random_trees  # noqa: E402

CLOCK = time.perf_counter  # time.process_time with --cpu
SIZES = (20, 100, 300, 1000, 3000, 10000)
SWARMS = {20: 400, 100: 100, 300: 24, 1000: 8, 3000: 3, 10000: 2}
TICKS = 100


def world(agents: int, boundary: str) -> SimConfig:
    side = 8.0 * np.sqrt(agents / 20)
    return SimConfig(agents=agents, arena=(side, side), boundary=boundary)


def inputs(agents: int, swarms: int, cfg: SimConfig, seed: int = 1):
    rng = np.random.default_rng(seed)
    leaves = encode_batch(random_trees(rng, swarms, 3, cancelling_rule=False))
    init = np.stack([random_initial_positions(rng, agents, cfg) for _ in range(swarms)])
    heads = rng.random((swarms, TICKS, agents)) * 2 * np.pi
    return leaves, init, heads


def per_swarm(agents: int, boundary: str) -> dict:
    """Seconds per swarm for simulation and for metrics (the best of a few runs for the
    small sizes, one run of the batch for the big ones)."""
    swarms = SWARMS[agents]
    cfg = world(agents, boundary)
    leaves, init, heads = inputs(agents, swarms, cfg)
    best_sim = best_met = np.inf
    for _ in range(3 if agents <= 300 else 1):
        t0 = CLOCK()
        pos = simulate(leaves, init, heads, cfg)
        t1 = CLOCK()
        compute_metrics(pos, sensing_distance=cfg.sensing_distance, period=cfg.period)
        t2 = CLOCK()
        best_sim = min(best_sim, (t1 - t0) / swarms)
        best_met = min(best_met, (t2 - t1) / swarms)
    return {"agents": agents, "sim": best_sim, "metrics": best_met, "both": best_sim + best_met}


def exponent(rows: list[dict], key: str = "both", above: int = 300) -> float:
    pts = [(np.log(r["agents"]), np.log(r[key])) for r in rows if r["agents"] >= above]
    if len(pts) < 2:
        return float("nan")
    x, y = np.array(pts).T
    return float(np.polyfit(x, y, 1)[0])


def warm_up(boundary: str) -> None:
    """Compile (or load) both paths of every kernel before timing."""
    for agents in (20, 600):
        cfg = world(agents, boundary)
        leaves, init, heads = inputs(agents, 2, cfg)
        pos = simulate(leaves, init, heads[:, :3], cfg)
        compute_metrics(pos, sensing_distance=cfg.sensing_distance, period=cfg.period)


def crossover(boundary: str) -> list[dict]:
    """Both paths of the simulator and of the metrics' pairwise pass, per swarm."""
    rows = []
    for agents in (64, 128, 256, 512, 1024):
        cfg = world(agents, boundary)
        swarms = max(2, 4096 // agents)
        leaves, init, heads = inputs(agents, swarms, cfg)
        params = _kernel_params(cfg)
        row = {"agents": agents}
        out = np.zeros((swarms, TICKS + 1, agents, 2))
        for use_grid in (False, True):
            t0 = time.perf_counter()
            for b in range(swarms):
                grid = sim_kernels.make_grid(agents, params) if use_grid else None
                sim_kernels.simulate_one(leaves[b], init[b], heads[b], params, out[b],
                                         cfg.period, grid)  # fmt: skip
            row[f"sim_{'grid' if use_grid else 'brute'}"] = (time.perf_counter() - t0) / swarms
        for by_frame in (None, True):
            res = np.zeros((TICKS + 1, 9))
            scratch, order = metric_kernels.make_scratch(TICKS + 1, agents)
            t0 = time.perf_counter()
            for b in range(swarms):
                metric_kernels.trajectory_metrics(out[b], cfg.sensing_distance, 0.1, res,
                                                  scratch, order, cfg.period, by_frame)  # fmt: skip
            row[f"met_{'frames' if by_frame else 'brute'}"] = (time.perf_counter() - t0) / swarms
        rows.append(row)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--boundary", default="walls", choices=("walls", "periodic"))
    parser.add_argument("--quick", action="store_true", help="up to 1,000 agents only")
    parser.add_argument("--crossover", action="store_true", help="time both paths, 64-1,024")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--cpu", action="store_true", help="CPU seconds, not wall seconds")
    args = parser.parse_args()
    if args.cpu:
        global CLOCK
        CLOCK = time.process_time
    warm_up(args.boundary)
    if args.crossover:
        rows = crossover(args.boundary)
        if args.json:
            print(json.dumps({"crossover": rows}))
            return
        head = "| agents | sim brute | sim grid | metrics brute | metrics by frame |"
        print(f"{head}  ({args.boundary})")
        print("|---|---|---|---|---|")
        for r in rows:
            cells = [r["sim_brute"], r["sim_grid"], r["met_brute"], r["met_frames"]]
            print(f"| {r['agents']} | " + " | ".join(f"{1e3 * c:.2f} ms" for c in cells) + " |")
        return
    sizes = [n for n in SIZES if n <= 1000] if args.quick else list(SIZES)
    rows = [per_swarm(n, args.boundary) for n in sizes]
    fit = {key: exponent(rows, key) for key in ("sim", "metrics", "both")}
    if args.json:
        clock = "cpu" if args.cpu else "wall"
        print(json.dumps({"rows": rows, "exponent_above_300": fit, "boundary": args.boundary,
                          "clock": clock}))  # fmt: skip
        return
    print(f"| agents | simulation | metrics | both |  ({args.boundary}, one thread, per swarm)")
    print("|---|---|---|---|")
    for r in rows:
        cells = [r["sim"], r["metrics"], r["both"]]
        print(f"| {r['agents']} | " + " | ".join(f"{1e3 * c:.2f} ms" for c in cells) + " |")
    print("fitted exponent above 300 agents: " + ", ".join(f"{k} {v:.2f}" for k, v in fit.items()))


if __name__ == "__main__":
    main()
