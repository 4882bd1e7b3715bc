"""Memory of the 10^6-frame case (issue 9): a valid 20-agent trajectory of 1,000,000 frames
(320 MB of positions) given to `extract` and `metrics`, each measured with
`/usr/bin/time -v` (install it with `apt-get install time` if it is missing).

Prints, per command, the exit status, the peak resident memory, the wall time and the
`error:` line when the command refused the work. The goal: under 4 GB peak, or refused
within seconds.

    .venv/bin/python benchmarks/bench_memory.py [--frames N] [--agents N] [--keep DIR]
        [--extract-args "--generations 1"]

A near-budget case checks the estimate against a real peak: about 90,000 frames fit the
default 3 GiB budget (`--frames 90000 --extract-args "--generations 1"`; the peak is the
first generation's batch, so one generation shows it).
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from swarmrules.observation import Trajectory, write_trajectory

TIME = "/usr/bin/time"


def trajectory(frames: int, agents: int, seed: int = 0) -> Trajectory:
    """A valid swarm: agents on a grid, each jittering 1 cm per frame, inside 8 x 8 m."""
    rng = np.random.default_rng(seed)
    side = int(np.ceil(np.sqrt(agents)))
    grid = np.stack(np.meshgrid(np.arange(side), np.arange(side)), -1).reshape(-1, 2)[:agents]
    start = 1.0 + grid * (6.0 / max(side - 1, 1))
    jitter = rng.uniform(-0.01, 0.01, (frames, agents, 2)).astype(np.float64)
    return Trajectory(positions=start[None] + jitter, dt=1.0, arena=(8.0, 8.0))


def measure(argv: list[str]) -> dict:
    run = subprocess.run([TIME, "-v", *argv], capture_output=True, text=True)
    err = run.stderr
    peak = re.search(r"Maximum resident set size \(kbytes\): (\d+)", err)
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)", err)
    errors = [line for line in err.splitlines() if line.startswith("error:")]
    return {
        "status": run.returncode,
        "peak_gb": int(peak.group(1)) / 2**20 if peak else float("nan"),
        "wall": wall.group(1) if wall else "?",
        "error": errors[0] if errors else "",
    }


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=1_000_000, help="frames (default 10^6)")
    p.add_argument("--agents", type=int, default=20, help="agents (default 20)")
    p.add_argument("--keep", help="folder for the trajectory file (default: a temporary one)")
    p.add_argument("--extract-args", default="", help="more options for extract, one string")
    args = p.parse_args()
    if not Path(TIME).exists():
        sys.exit(f"error: {TIME} is missing; install it with 'apt-get install time'")
    folder = Path(args.keep or tempfile.mkdtemp(prefix="swarmrules-bench-memory-"))
    folder.mkdir(parents=True, exist_ok=True)
    try:
        path = folder / f"long-{args.frames}.npz"
        write_trajectory(trajectory(args.frames, args.agents), path)
        size = path.stat().st_size / 2**20
        print(f"{args.frames:,} frames x {args.agents} agents: {path} ({size:.0f} MB)")
        exe = str(Path(sys.executable).with_name("swarmrules"))
        commands = {
            "extract": [exe, "extract", str(path), "-o", str(folder / "result")]
            + ["--grammar", "paper"]  # the figures measured before the extended default
            + args.extract_args.split(),
            "metrics": [exe, "metrics", str(path), "-o", str(folder / "metrics.csv")],
        }
        for name, argv in commands.items():
            r = measure(argv)
            print(
                f"{name:8} exit {r['status']}  peak {r['peak_gb']:.2f} GB  wall {r['wall']}"
                + (f"\n         {r['error']}" if r["error"] else "")
            )
    finally:
        if not args.keep:
            shutil.rmtree(folder, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
