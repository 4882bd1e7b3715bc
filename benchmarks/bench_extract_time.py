"""Timing of one extraction at 20 agents x 100 ticks (issue 12, "Time": <= 30 s on 2
cores), as the command line runs it.

Not a test. Simulates the observation ``sequence(NW, S, NW)`` (seed 2022), then runs
``swarmrules extract obs.npz --json -o out`` (the extended grammar, the default) and
``--grammar paper``, each in its own process, and prints for each the wall and CPU
seconds (the child's user + system time), the search's own seconds (``seconds`` of
result.json) and the load average before and after::

    .venv/bin/python benchmarks/bench_extract_time.py
    .venv/bin/python benchmarks/bench_extract_time.py --src /tmp/base/src   # another revision

First a small extraction of each grammar loads the numba cache (or compiles it), timed
apart. ``--src``: put that ``src`` folder first on the path (the code of another
revision, e.g. ``git archive main src | tar -x -C /tmp/base``), to time before and after
at the same load.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CLI = "import sys; from swarmrules.cli.main import main; sys.exit(main(sys.argv[1:]))"
TREE = "NW S NW"
SEED = "2022"
GRAMMARS = (("extended (default)", []), ("--grammar paper", ["--grammar", "paper"]))


def _cli(args: list[str], env: dict) -> tuple[float, float]:
    """Run ``swarmrules args`` in a child; its (wall, CPU) seconds."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-c", CLI, *args], capture_output=True, text=True, env=env, check=False
    )
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode:
        sys.exit(f"error: swarmrules {' '.join(args)} failed:\n{done.stderr[-2000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--src", help="a src folder to put first on the path")
    parser.add_argument("--agents", type=int, default=20)
    parser.add_argument("--ticks", type=int, default=100)
    args = parser.parse_args()
    env = dict(os.environ)
    if args.src:
        env["PYTHONPATH"] = str(Path(args.src).resolve()) + os.pathsep + env.get("PYTHONPATH", "")
    size = ["--agents", str(args.agents), "--ticks", str(args.ticks)]
    with tempfile.TemporaryDirectory() as tmp:
        obs, small = f"{tmp}/obs.npz", f"{tmp}/small.npz"
        _cli(["simulate", TREE, "--seed", SEED, "-o", obs, *size], env)
        _cli(["simulate", TREE, "--seed", SEED, "-o", small, "--agents", "5", "--ticks", "8"], env)
        rows = []
        for name, extra in GRAMMARS:
            quick = ["--population", "4", "--generations", "1"]
            warm, _ = _cli(["extract", small, "--json", "-o", f"{tmp}/w", *quick, *extra], env)
            load0 = os.getloadavg()[0]
            out = f"{tmp}/{len(rows)}"
            wall, cpu = _cli(["extract", obs, "--json", "-o", out, *extra], env)
            load1 = os.getloadavg()[0]
            record = json.loads(Path(out, "result.json").read_text())
            rows.append((name, wall, cpu, record.get("seconds"), warm, load0, load1))
    src = args.src or "the importable swarmrules"
    print(f"extract, {TREE} (seed {SEED}), {args.agents} agents x {args.ticks} ticks; {src}")
    print(f"{'grammar':<20} {'wall s':>7} {'CPU s':>7} {'search s':>9} {'warm-up s':>9}  load")
    for name, wall, cpu, search, warm, load0, load1 in rows:
        s = f"{search:9.1f}" if search is not None else f"{'-':>9}"
        print(f"{name:<20} {wall:7.1f} {cpu:7.1f} {s} {warm:9.1f}  {load0:.1f} -> {load1:.1f}")
    print("goal (issue 12): <= 30 s wall per extraction on 2 cores")


if __name__ == "__main__":
    main()
