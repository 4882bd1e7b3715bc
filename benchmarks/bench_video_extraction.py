"""Extraction from video vs from the trajectory files (issue 3 acceptance).

    .venv/bin/python benchmarks/bench_video_extraction.py [--targets 20] [--seed 1]

Not a test. For each of 20 random 3-leaf target trees (``random_trees(seed, 20, 3)``,
the paper's rule: no cancelling pair) a swarm is simulated with the defaults of SPEC §2
(seed = the target's index), written as a trajectory file, and rendered at 10 frames per
tick. The controller is then extracted with the GA (paper defaults, ``observed``
protocol, search seed 0): from the trajectory file with ``SearchConfig()``, as
``extract FILE`` does, and from the video (tracked without options, then resampled onto
the tick) with the start noise and replicates ``extract VIDEO`` uses (2 mm, 16 runs per
tree; docs/model.md, "A measured start"). The figure is the exact-multiset recovery
rate of each; the acceptance is video >= trajectory - 1.

A control column extracts from the trajectory file with Gaussian noise of ``--jitter``
metres (default 1 mm, about the tracker's error) added to every position: under the
``observed`` protocol a tree without ``random`` is simulated deterministically from the
observed first frame, so the exact file can be matched bit for bit (fitness 0), which no
measured trajectory can; trees with chaotic dynamics (clustering) lose that.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import tempfile
import time
from pathlib import Path

import numpy as np

KINDS = ("trajectory", "noisy trajectory", "video")


def one_target(index: int, target, folder: Path, args) -> dict:
    from swarmrules.config import SearchConfig, SimConfig
    from swarmrules.observation import read_trajectory, write_trajectory
    from swarmrules.search import extract
    from swarmrules.synthetic import observe
    from swarmrules.trees import multiset_exact
    from swarmrules.video import RenderOptions, render_video, track_video

    sim = SimConfig()
    traj_path = write_trajectory(observe(target, sim, index), folder / f"t{index}.npz")
    traj = read_trajectory(traj_path)
    video = folder / f"t{index}.mp4"
    render_video(traj, video, RenderOptions(fps=args.frames_per_tick / sim.tick))
    t0 = time.perf_counter()
    tracked = track_video(video)
    track_s = time.perf_counter() - t0
    rng = np.random.default_rng(np.random.SeedSequence([args.seed, index]))
    noise = rng.normal(0.0, args.jitter, traj.positions.shape)
    inputs = {
        "trajectory": traj,
        "noisy trajectory": dataclasses.replace(traj, positions=traj.positions + noise),
        "video": tracked.trajectory,
    }
    exact_start = SearchConfig(protocol=args.protocol, seed=args.search_seed)
    measured_start = dataclasses.replace(
        exact_start, start_noise=args.start_noise, replicates=args.replicates
    )
    row = {"target": target.text}
    for kind, obs in inputs.items():
        search = exact_start if kind == "trajectory" else measured_start
        tree = extract(obs, search, sim).tree
        row[f"from {kind}"] = tree.text
        row[f"exact {kind}"] = multiset_exact(tree, target)
    return row | {
        "agents tracked": tracked.model.count,
        "frames all detected": tracked.summary["frames_all_detected"],
        "frames": tracked.summary["frames"],
        "track s": track_s,
    }


def main() -> None:
    from swarmrules.config import MEASURED_START_REPLICATES, VIDEO_START_NOISE

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=20)
    parser.add_argument("--seed", type=int, default=1, help="seed of the target trees")
    parser.add_argument("--frames-per-tick", type=float, default=10.0)
    parser.add_argument("--protocol", choices=("observed", "paper"), default="observed")
    parser.add_argument("--jitter", type=float, default=0.001, help="control noise, metres")
    parser.add_argument(
        "--start-noise",
        type=float,
        default=VIDEO_START_NOISE,
        help="start noise (m) of the search for the measured inputs (noisy file, video);"
        " default: extract's for video",
    )
    parser.add_argument(
        "--replicates",
        type=int,
        default=MEASURED_START_REPLICATES,
        help="runs per tree for the measured inputs; default: extract's for video",
    )
    parser.add_argument("--search-seed", type=int, default=0)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()

    from swarmrules.trees import random_trees

    targets = random_trees(args.seed, args.targets, 3)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for i, target in enumerate(targets):
            rows.append(one_target(i, target, Path(tmp), args))
            if not args.json:
                r = rows[-1]
                ok = {k: "ok" if r[f"exact {k}"] else "--" for k in KINDS}
                print(
                    f"{i:2d} {r['target']:52} traj {ok['trajectory']}"
                    f"  noisy {ok['noisy trajectory']}  video {ok['video']}"
                    f"  ({r['agents tracked']} agents, all found in"
                    f" {r['frames all detected']}/{r['frames']} frames, {r['track s']:.1f} s)",
                    flush=True,
                )
    n = {k: sum(r[f"exact {k}"] for r in rows) for k in KINDS}
    verdict = n["video"] >= n["trajectory"] - 1
    if args.json:
        print(json.dumps({"seed": args.seed, **n, "pass": verdict, "targets": rows}))
        return
    print(
        f"exact-multiset recovery ({args.protocol} protocol): from trajectory files"
        f" {n['trajectory']}/{len(rows)}, from the files + {args.jitter * 1000:g} mm noise"
        f" {n['noisy trajectory']}/{len(rows)}, from video {n['video']}/{len(rows)};"
        f" acceptance (video >= trajectory - 1): {'PASS' if verdict else 'FAIL'}"
    )


if __name__ == "__main__":
    main()
