"""The world from the observation (issue 10): random worlds, written as trackers write
files, extracted with only what each format cannot carry.

Each target: a random 3-leaf tree (cancelling pairs redrawn) in a random world (speed
0.01-2 m/s, tick 0.1-2 s, radius 0.01-0.5 m, sensing 0.2-3 body lengths, 8-100 agents,
a square arena at the paper's density), simulated for 100 ticks with the project's
simulator, sampled at 1-10 frames per tick (linear between ticks, as a camera sees the
agents move), in m, cm, mm or px (20-200 px/m, y down), written as CSV frame,id,x,y, an
idtracker.ai .npy (a dict with frames_per_second, or a bare array) or an .npz holding
positions and dt. It is read back with only what the format cannot carry (--fps for CSV
and bare arrays, --y-down for pixels in a CSV) and extracted in its inferred world,
beside the same target extracted in its true world (the simulator's ticks in metres).

The step per tick (speed x tick) is drawn within 0.5-8 radii: outside it the swarm
barely moves in 100 ticks, or jumps across its own body, and no tree is recoverable in
either world. Boundaries: walls, or periodic when the simulator has them.

    .venv/bin/python benchmarks/bench_world.py --targets 50 -o runs/world
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from swarmrules.config import SearchConfig, SimConfig
from swarmrules.errors import InputError
from swarmrules.observation import read_trajectory
from swarmrules.search import extract
from swarmrules.synthetic import observe
from swarmrules.trees import random_tree
from swarmrules.world import extract_in_world, given_by_file
from swarmrules.world.model import sim_boundary

UNITS = {"m": 1.0, "cm": 100.0, "mm": 1000.0, "px": None}
FORMATS = ("csv", "npy", "npz")
DENSITY = 64.0 / (20 * 0.25**2)  # the paper's arena area per agent, in radii squared


def _log_uniform(rng, lo, hi):
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def draw_world(rng: np.random.Generator, max_agents: int) -> dict:
    """A random world (metres, seconds) whose step per tick is 0.5-8 radii, redrawn
    until the simulator accepts it (a torus needs reaches below half its side)."""
    while True:
        w = _draw(rng, max_agents)
        try:
            sim_config(w)
        except InputError:
            continue
        return w


def _draw(rng: np.random.Generator, max_agents: int) -> dict:
    while True:
        radius = _log_uniform(rng, 0.01, 0.5)
        tick = _log_uniform(rng, 0.1, 2.0)
        speed = _log_uniform(rng, 0.01, 2.0)
        if 0.5 <= speed * tick / radius <= 8.0:
            break
    agents = int(rng.integers(8, max_agents + 1))
    side = radius * math.sqrt(DENSITY * agents)
    boundary = "walls"
    if sim_boundary() and rng.random() < 0.5:
        boundary = "periodic"
    return {
        "radius": radius,
        "tick": tick,
        "speed": speed,
        "sensing": float(rng.uniform(0.2, 3.0)) * 2 * radius,
        "agents": agents,
        "arena": side,
        "boundary": boundary,
        "frames_per_tick": int(rng.integers(1, 11)),
        "unit": str(rng.choice(list(UNITS))),
        "px_per_m": _log_uniform(rng, 20.0, 200.0),
        "format": str(rng.choice(FORMATS)),
        "fps_in_file": bool(rng.random() < 0.5),
    }


def sim_config(w: dict) -> SimConfig:
    extra = {"boundary": w["boundary"]} if sim_boundary() else {}
    return SimConfig(
        arena=(w["arena"], w["arena"]),
        agents=w["agents"],
        radius=w["radius"],
        sensing=w["sensing"],
        speed=w["speed"],
        tick=w["tick"],
        **extra,
    )


def camera(ticks: np.ndarray, k: int, period: float | None = None) -> np.ndarray:
    """(T k + 1, N, 2) positions at k frames per tick, linear between ticks; on a torus
    of side ``period`` along the shortest way, wrapped (a camera sees an agent leave on
    one side and come back on the other, not sweep across the arena)."""
    if k == 1:
        return ticks
    a, b = ticks[:-1], ticks[1:]
    d = b - a
    if period is not None:
        d = d - period * np.round(d / period)
    f = (np.arange(k) / k)[None, :, None, None]
    inner = (a[:, None] + f * d[:, None]).reshape(-1, *ticks.shape[1:])
    if period is not None:
        inner = np.mod(inner, period)
    return np.concatenate([inner, ticks[-1:]])


def write_observation(path: Path, pos_m: np.ndarray, w: dict) -> tuple[Path, dict]:
    """Write as a tracker would; return the file and the read options it needs."""
    factor = w["px_per_m"] if w["unit"] == "px" else UNITS[w["unit"]]
    xy = pos_m * factor
    y_down = w["unit"] == "px"
    if y_down:  # image rows: y grows downward from the top of the arena
        xy = xy.copy()
        xy[..., 1] = w["arena"] * factor - xy[..., 1]
    fps = w["frames_per_tick"] / w["tick"]
    opts: dict = {}
    if w["format"] == "csv":
        path = path.with_suffix(".csv")
        f, a = np.meshgrid(np.arange(xy.shape[0]), np.arange(xy.shape[1]), indexing="ij")
        rows = np.column_stack([f.ravel(), a.ravel(), xy.reshape(-1, 2)])
        np.savetxt(path, rows, delimiter=",", header="frame,id,x,y", comments="", fmt="%.17g")
        opts = {"fps": fps, "y_down": True if y_down else None}
    elif w["format"] == "npy":  # idtracker.ai: pixels, y down, as it always is
        path = path.with_suffix(".npy")
        px = pos_m * w["px_per_m"]
        px[..., 1] = w["arena"] * w["px_per_m"] - px[..., 1]
        w["unit"] = "px"
        if w["fps_in_file"]:
            np.save(path, {"trajectories": px, "frames_per_second": fps}, allow_pickle=True)
            os.chmod(path, 0o600)
        else:
            np.save(path, px)
            opts = {"fps": fps}
    else:  # an .npz of positions and dt (no arena, no world settings)
        path = path.with_suffix(".npz")
        if y_down:
            xy[..., 1] *= -1  # .npz positions are y up: undo the image flip
            xy[..., 1] += w["arena"] * factor
        np.savez(path, positions=xy, dt=np.float64(1.0 / fps))
    return path, opts


def _errors(world, w: dict, factor: float, separation: bool) -> dict:
    """Relative error of each inferred value (lengths back in metres)."""
    err = {
        "tick": world.tick.value / w["tick"] - 1,
        "speed": world.speed.value / factor / w["speed"] - 1,
        "radius": world.radius.value / factor / w["radius"] - 1,
        "arena": max(abs(a / factor / w["arena"] - 1) for a in world.arena.value),
        "boundary": 0.0 if world.boundary.value == w["boundary"] else 1.0,
    }
    if separation:  # the only action that senses at a range: elsewhere not identifiable
        err["sensing"] = world.sensing.value / factor / w["sensing"] - 1
        # centre to centre, what the simulator uses: free of the radius's error
        centre = world.sensing.value + 2 * world.radius.value
        err["sensing_distance"] = centre / factor / (w["sensing"] + 2 * w["radius"]) - 1
    return {k: float(v) for k, v in err.items()}


def run_target(i: int, seed: int, max_agents: int, search: SearchConfig, tmp: Path) -> dict:
    rng = np.random.default_rng([seed, i])
    tree = random_tree(rng, 3)
    w = draw_world(rng, max_agents)
    cfg = sim_config(w)
    truth = observe(tree, cfg, int(rng.integers(2**31)))
    period = w["arena"] if w["boundary"] == "periodic" else None
    frames = camera(truth.positions, w["frames_per_tick"], period)
    path, opts = write_observation(tmp / f"obs{i}", frames, w)
    factor = w["px_per_m"] if w["unit"] == "px" else UNITS[w["unit"]]
    t0 = time.perf_counter()
    known = extract(dataclasses.replace(truth, world=None), search, cfg)
    t1 = time.perf_counter()
    separation = "separation" in tree.names
    try:
        traj = read_trajectory(path, allow_pickle=True, **opts)
        found = extract_in_world(traj, search, given_by_file(traj))
    except InputError as exc:  # counted as a miss, with the message
        return {"index": i, "tree": tree.text, "world": w, "error": str(exc)} | {
            "true_world_exact": known.tree.canonical == tree.canonical,
            "inferred_exact": False,
            "errors": {},
            "seconds_true_world": t1 - t0,
        }
    t2 = time.perf_counter()
    return {
        "index": i,
        "tree": tree.text,
        "world": w,
        "true_world_tree": known.tree.text,
        "true_world_exact": known.tree.canonical == tree.canonical,
        "inferred_tree": found.result.tree.text,
        "inferred_exact": found.result.tree.canonical == tree.canonical,
        "errors": _errors(found.world, w, factor, separation),
        "confidence": {k: v.confidence for k, v in found.world.values().items()},
        "seconds_true_world": t1 - t0,
        "seconds_inferred": t2 - t1,
        "seconds_infer_world": found.infer_seconds,
    }


def _mean(records: list[dict], key: str) -> float:
    return float(np.mean([r[key] for r in records if key in r]))


def summarise(records: list[dict]) -> dict:
    n = len(records)
    names = ("tick", "speed", "radius", "sensing", "sensing_distance", "arena", "boundary")
    errors = {}
    for name in names:
        e = np.array([abs(r["errors"][name]) for r in records if name in r["errors"]])
        if e.size:
            errors[name] = {
                "n": int(e.size),
                "within_5pct": int((e <= 0.05).sum()),
                "median_abs": float(np.median(e)),
                "max_abs": float(e.max()),
            }
    return {
        "targets": n,
        "exact_true_world": sum(r["true_world_exact"] for r in records),
        "exact_inferred_world": sum(r["inferred_exact"] for r in records),
        "errors": errors,
        "boundaries": sorted({r["world"]["boundary"] for r in records}),
        "mean_seconds_true_world": float(np.mean([r["seconds_true_world"] for r in records])),
        "failed": [r["index"] for r in records if "error" in r],
        "mean_seconds_inferred": _mean(records, "seconds_inferred"),
        "mean_seconds_infer_world": _mean(records, "seconds_infer_world"),
        "max_seconds_infer_world": max(r.get("seconds_infer_world", 0.0) for r in records),
    }


def overhead(targets: int, seed: int) -> dict:
    """Seconds that inferring the world adds to an extraction at 20 agents (paper's
    world, 10 frames per tick, CSV in mm): world inference, and the whole extraction in
    the inferred world against the search alone in the known world."""
    search, cfg = SearchConfig(), SimConfig()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(targets):
            rng = np.random.default_rng([seed, 1000 + i])
            tree = random_tree(rng, 3)
            truth = observe(tree, cfg, int(rng.integers(2**31)))
            w = {"unit": "mm", "arena": 8.0, "tick": 1.0, "frames_per_tick": 10}
            w |= {"format": "csv", "px_per_m": 1.0, "fps_in_file": False}
            path, opts = write_observation(Path(tmp) / f"t{i}", camera(truth.positions, 10), w)
            traj = read_trajectory(path, **opts)
            t0 = time.perf_counter()
            known = extract(dataclasses.replace(truth, world=None), search, cfg)
            t1 = time.perf_counter()
            found = extract_in_world(traj, search)
            t2 = time.perf_counter()
            same = known.tree.canonical == found.result.tree.canonical
            if i == 0:
                continue  # the first pair compiles the kernels: not timed
            rows.append((t1 - t0, t2 - t1, found.infer_seconds, same))
    a = np.array(rows, dtype=float)
    return {
        "targets": len(rows),
        "search_known_world_s": float(a[:, 0].mean()),
        "extraction_inferred_world_s": float(a[:, 1].mean()),
        "infer_world_s": float(a[:, 2].mean()),
        "added_s_mean": float((a[:, 1] - a[:, 0]).mean()),
        "added_s_max": float((a[:, 1] - a[:, 0]).max()),
        "same_tree": int(a[:, 3].sum()),
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--targets", type=int, default=50, help="number of random worlds (50)")
    p.add_argument("--seed", type=int, default=0, help="seed of the worlds (0)")
    p.add_argument("--max-agents", type=int, default=100, help="agents drawn in 8..N (100)")
    p.add_argument("-o", "--output", help="folder for records.json and summary.json")
    p.add_argument(
        "--overhead",
        type=int,
        metavar="N",
        help="instead: time the world's inference on N swarms of 20 agents",
    )
    args = p.parse_args(argv)
    if args.overhead:
        print(json.dumps(overhead(args.overhead, args.seed), indent=2))
        return 0
    search = SearchConfig()
    records = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.targets):
            r = run_target(i, args.seed, args.max_agents, search, Path(tmp))
            records.append(r)
            w = r["world"]
            if "error" in r:
                print(f"{i:3d} {r['tree']:45s} error: {r['error']}", flush=True)
                continue
            print(
                f"{i:3d} {r['tree']:45s} true {int(r['true_world_exact'])} inferred"
                f" {int(r['inferred_exact'])}  {w['format']} {w['unit']} k={w['frames_per_tick']}"
                f" n={w['agents']} {w['boundary']}  "
                + " ".join(f"{k}={v:+.3f}" for k, v in r["errors"].items()),
                flush=True,
            )
    summary = summarise(records)
    print(json.dumps(summary, indent=2))
    if args.output:
        out = Path(args.output)
        out.mkdir(parents=True, exist_ok=True)
        (out / "records.json").write_text(json.dumps(records, indent=1))
        (out / "summary.json").write_text(json.dumps(summary, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
