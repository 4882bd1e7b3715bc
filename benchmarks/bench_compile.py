"""Speed figure: numba's cold-start compile, kernel by kernel.

Runs, in a subprocess with an empty numba cache (a fresh ``NUMBA_CACHE_DIR``), the first
simulation of a small swarm (5 agents, 5 ticks, ``A R``) or, with ``--extract``, the
first call of ``benchmarks/run.py`` (one tiny extraction), and prints the total and the
compile time of the slowest kernels, from numba's compile events (nested: a kernel's
time includes the kernels it compiles for itself)::

    .venv/bin/python benchmarks/bench_compile.py [--extract] [--top 10]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

CODE = """
import json, sys, time
import numpy as np
from numba.core import event
recorder = event.install_recorder("numba:compile")
rec = recorder.__enter__()
t = time.perf_counter()
from swarmrules.config import SearchConfig, SimConfig
from swarmrules.simulation import random_initial_positions, simulate
from swarmrules.trees import encode_batch, parse_tree
cfg = SimConfig(agents=5, ticks=5)
if sys.argv[1] == "extract":
    from swarmrules.search import extract
    from swarmrules.synthetic import observe
    extract(observe(parse_tree("A R"), cfg, 0), SearchConfig(population=4, generations=2))
else:
    rng = np.random.default_rng(0)
    init = random_initial_positions(rng, 5, cfg)[None]
    simulate(encode_batch([parse_tree("A R")]), init, rng.random((1, 5, 5)) * 6.28, cfg)
total = time.perf_counter() - t
recorder.__exit__(None, None, None)
starts, rows = {}, []
for ts, ev in rec.buffer:
    d = ev.data["dispatcher"].py_func
    key = (f"{d.__module__}.{d.__qualname__}", str(ev.data.get("args")))
    if ev.is_start:
        starts[key] = ts
    else:
        rows.append((ts - starts.pop(key), key[0]))
print(json.dumps({"seconds": total, "kernels": sorted(rows, reverse=True)}))
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--extract", action="store_true", help="a tiny extraction")
    parser.add_argument("--top", type=int, default=10, help="kernels to list (default 10)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as cache:
        env = os.environ | {"NUMBA_NUM_THREADS": "1", "NUMBA_CACHE_DIR": cache}
        what = "extract" if args.extract else "simulate"
        done = subprocess.run([sys.executable, "-c", CODE, what], capture_output=True,
                              text=True, env=env, check=False)  # fmt: skip
    if done.returncode:
        sys.exit(f"error: benchmark failed:\n{done.stderr}")
    result = json.loads(done.stdout.strip().splitlines()[-1])
    print(f"first {what}, empty numba cache: {result['seconds']:.1f} s")
    for seconds, name in result["kernels"][: args.top]:
        print(f"{seconds:8.2f} s  {name}")


if __name__ == "__main__":
    main()
