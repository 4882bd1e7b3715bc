"""Benchmark of the video tracker on rendered videos of 20 agents (SPEC §7, issue 3).

    .venv/bin/python benchmarks/bench_tracking.py            # the table
    .venv/bin/python benchmarks/bench_tracking.py --json     # one JSON object

Not a test. One simulated swarm (20 agents, 100 ticks, the defaults of SPEC §2) is
rendered at 10 frames per tick (1001 frames of 512 x 512 pixels) clean and with each
degradation, then tracked without any option (the render's calibration file gives
metres). For each video: the position error in cm (mean and 95th percentile, every agent
in every frame, agents and identities paired optimally per frame), identity switches,
the frames in which every agent was found, and the tracking speed in frames per second
(the whole ``track_video`` call: both passes over the file, decoding included).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

CONDITIONS = {
    "clean": {},
    "noise 10": {"noise": 10.0},
    "blur 2 px": {"blur": 2.0},
    "jpeg q25": {"quality": 25},
    "uneven light 0.5": {"lighting": 0.5},
    "half resolution": {"downscale": 2},
    "all of them": {"noise": 10.0, "blur": 2.0, "quality": 25, "lighting": 0.5, "downscale": 2},
}


def measure(traj, folder: Path, name: str, opts: dict, repeats: int) -> dict:
    from swarmrules.video import RenderOptions, render_video, track_video
    from swarmrules.video.evaluate import score_tracking, video_truth

    path = folder / f"{name.replace(' ', '_')}.mp4"
    info = render_video(traj, path, RenderOptions(seed=1, **opts))
    best, result = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = track_video(path)
        best = min(best, time.perf_counter() - t0)
    truth = video_truth(traj, info["fps"])
    score = score_tracking(truth, result.trajectory.positions, 0.25).summary(unit=100.0)
    return {
        "video": name,
        "size": info["size"],
        "frames": info["frames"],
        "agents found": result.model.count,
        "error mean cm": score["error_mean"],
        "error p95 cm": score["error_p95"],
        "switches": score["switches"],
        "frames all found": score["frames_all_found"],
        "frames/s": info["frames"] / best,
    }


def table(rows: list[dict]) -> str:
    head = (
        f"{'video':18} {'size':>9} {'agents':>6} {'err mean':>9} {'err p95':>8} {'switch':>6}"
        f" {'all found':>11} {'frames/s':>9}"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        size = f"{r['size'][0]}x{r['size'][1]}"
        found = f"{r['frames all found']}/{r['frames']}"
        lines.append(
            f"{r['video']:18} {size:>9} {r['agents found']:>6} {r['error mean cm']:>6.2f} cm"
            f" {r['error p95 cm']:>5.2f} cm {r['switches']:>6} {found:>11} {r['frames/s']:>9.0f}"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", default="sequence(separation, random, random)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--ticks", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=2, help="best of N tracking runs")
    parser.add_argument("--only", nargs="*", choices=list(CONDITIONS), help="some videos only")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()

    from swarmrules.config import SimConfig
    from swarmrules.synthetic import observe
    from swarmrules.trees import parse_tree

    traj = observe(parse_tree(args.tree), SimConfig(ticks=args.ticks), args.seed)
    names = args.only or list(CONDITIONS)
    with tempfile.TemporaryDirectory() as tmp:
        rows = [measure(traj, Path(tmp), n, CONDITIONS[n], args.repeats) for n in names]
    if args.json:
        print(json.dumps({"tree": traj.tree, "seed": args.seed, "videos": rows}))
        return
    print(f"tracking {traj.agents} agents of {traj.tree} (seed {args.seed}), 10 frames per tick")
    print(table(rows))


if __name__ == "__main__":
    main()
