"""`make bench`: the engine's speed figures (SPEC §7), printed as a table.

Not a test: each figure is measured in its own subprocess so that compilation, the
on-disk numba cache and thread counts are controlled.

- simulation + metrics throughput, 20 agents x 100 ticks, one thread (swarms/s/core);
- one extraction with GA defaults, after compilation (wall seconds);
- first-call compile time with an empty numba cache and with a warm one;
- the scaling table up to 1,000 agents (``bench_scaling.py --quick``);
- ``swarmrules extract`` of a 20-agent, 100-tick file, extended and paper grammar (wall
  and CPU seconds, the load; ``bench_extract_time.py``, about 2 minutes).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
# the speed benchmarks; the accuracy studies (bench_video_extraction.py, bench_verdict.py)
# take minutes and are run by hand, see the README
# (bench_scaling.py --quick: 20 to 1,000 agents, about half a minute; the full table to
# 10,000 agents is run by hand)
SPEED_SCRIPTS = (
    "bench_tracking.py",
    "bench_real_tracking.py",
    "bench_paper.py",
    "bench_scaling.py --quick",
    "bench_extract_time.py",
)

THROUGHPUT = """
import json, time, numpy as np
from swarmrules.config import SimConfig
from swarmrules.metrics import compute_metrics
from swarmrules.simulation import random_initial_positions, simulate
from swarmrules.trees import encode_batch, random_trees
cfg = SimConfig(); rng = np.random.default_rng(1); n = 2000
leaves = encode_batch(random_trees(rng, n, 3, cancelling_rule=False))
init = np.stack([random_initial_positions(rng, 20, cfg) for _ in range(n)])
heads = rng.random((n, 100, 20)) * 2 * np.pi
compute_metrics(simulate(leaves[:4], init[:4], heads[:4], cfg))
runs = []
for _ in range(5):
    t0 = time.perf_counter(); pos = simulate(leaves, init, heads, cfg)
    t1 = time.perf_counter(); compute_metrics(pos); t2 = time.perf_counter()
    runs.append((t1 - t0, t2 - t1))
best = {"sim": min(r[0] for r in runs), "met": min(r[1] for r in runs)}
print(json.dumps({"sim": n / best["sim"], "metrics": n / best["met"],
                  "both": n / (best["sim"] + best["met"])}))
"""

EXTRACTION = """
import json, time
from swarmrules.config import SearchConfig, SimConfig
from swarmrules.search import extract
from swarmrules.synthetic import observe
from swarmrules.trees import random_trees
targets = random_trees(7, 11, 3)
extract(observe(targets[0], SimConfig(), 0), SearchConfig())  # compile / load cache
times = []
for i, t in enumerate(targets[1:]):
    r = extract(observe(t, SimConfig(), i), SearchConfig(seed=i))
    times.append(r.seconds)
print(json.dumps({"mean": sum(times) / len(times), "max": max(times)}))
"""

FIRST_CALL = """
import json, time
t = time.perf_counter()
from swarmrules.config import SearchConfig, SimConfig
from swarmrules.search import extract
from swarmrules.synthetic import observe
from swarmrules.trees import parse_tree
cfg = SimConfig(agents=5, ticks=5)
extract(observe(parse_tree("A R"), cfg, 0), SearchConfig(population=4, generations=2))
print(json.dumps({"seconds": time.perf_counter() - t}))
"""


def run(code: str, **env: str) -> dict:
    full = os.environ | {"NUMBA_NUM_THREADS": "1"} | env
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=full, check=False
    )
    if done.returncode:
        sys.exit(f"error: benchmark failed:\n{done.stderr}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    with tempfile.TemporaryDirectory() as cache:
        cold = run(FIRST_CALL, NUMBA_CACHE_DIR=cache)["seconds"]
        warm = run(FIRST_CALL, NUMBA_CACHE_DIR=cache)["seconds"]
    speed = run(THROUGHPUT)
    ext = run(EXTRACTION)
    rows = [
        ("simulation, 20 agents x 100 ticks", f"{speed['sim']:,.0f} swarms/s/core", ""),
        ("metrics, 101 frames", f"{speed['metrics']:,.0f} swarms/s/core", ""),
        ("simulation + metrics", f"{speed['both']:,.0f} swarms/s/core", ">= 5,000"),
        ("one extraction, GA defaults", f"{ext['mean']:.3f} s (max {ext['max']:.3f})", "<= 1 s"),
        ("first call, empty numba cache", f"{cold:.1f} s", "reported"),
        ("first call, warm numba cache", f"{warm:.1f} s", "reported"),
        ("numba compile (empty - warm)", f"{cold - warm:.1f} s", "reported"),
    ]
    width = max(len(r[0]) for r in rows)
    print(f"{'benchmark':<{width}}  {'measured':<28}  target")
    for name, value, target in rows:
        print(f"{name:<{width}}  {value:<28}  {target}")
    for extra in SPEED_SCRIPTS:
        script, *options = extra.split()
        print(f"\n# {extra}", flush=True)
        subprocess.run([sys.executable, str(HERE / script), *options], check=False)


if __name__ == "__main__":
    main()
