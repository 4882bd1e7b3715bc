"""Verification, not a speed figure: an extended-grammar search gives the same answer bit
for bit under two git revisions.

Runs small extractions (GP 20 x 4, one polish start, 20 agents, 60 ticks, search seed 1)
of planted extended targets, with walls and (``PERIODIC``) on a torus, with the ``src``
of ``--base`` and of ``--head`` (default: the working tree), each in a subprocess, and
compares every evaluated tree's score (as float hex), the answer, the seed noise, the
fit against complexity and the history::

    .venv/bin/python benchmarks/verify_extended_search.py --base 29ce461 --head 816bbf3

Exits 1 when any target differs.
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

from verify_walls import base_parser, run_base

TARGETS = (0, 3, 7, 11)
PERIODIC = (0, 7)  # also run on a torus (the periodic kernels and motion channels)


def run_cases(_: Path, target: Path) -> None:
    """The extractions with the importable swarmrules, as JSON into ``target``."""
    sys.path.insert(0, str(Path(__file__).parent))
    import bench_extended as bench
    from swarmrules.config import SearchConfig, SimConfig
    from swarmrules.observation import Trajectory
    from swarmrules.search.extended import extract_extended
    from swarmrules.search.gp import GPConfig
    from swarmrules.simulation.extended import simulate_nodes

    walls = SimConfig(agents=20, ticks=60)
    torus = SimConfig(agents=20, ticks=60, boundary="periodic")
    cases = [(str(k), k, walls) for k in TARGETS] + [(f"{k}p", k, torus) for k in PERIODIC]
    out = {}
    for name, k, cfg in cases:
        tree, init, h0, heads = bench.planted(k, cfg)
        pos = simulate_nodes([tree], init[None], h0[None], heads[None], cfg)[0]
        obs = Trajectory(positions=pos, dt=1.0, arena=cfg.arena)
        gp = GPConfig(population=20, generations=4)
        res = extract_extended(obs, SearchConfig(seed=1), cfg, gp, polish=1)
        out[name] = {
            "tree": res.tree.text,
            "fitness": res.fitness.hex(),
            "noise": res.noise.hex(),
            "ranking": [(t.text, f.hex()) for t, f in res.ranking],
            "by_size": res.by_size,
            "history": res.history,
        }
    target.write_text(json.dumps(out))


def main() -> None:
    parser = base_parser(__doc__)
    parser.add_argument("--head", help="git revision to check (default: the working tree)")
    args = parser.parse_args()
    if args.run:
        run_cases(*args.run)
        return
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "none").write_text("")
        run_base(args.base, __file__, tmp / "none", tmp / "before.json", tmp / "b")
        if args.head:
            run_base(args.head, __file__, tmp / "none", tmp / "after.json", tmp / "h")
        else:
            run_cases(tmp / "none", tmp / "after.json")
        before = json.loads((tmp / "before.json").read_text())
        after = json.loads((tmp / "after.json").read_text())
    same = [k for k in before if before[k] == after[k]]
    trees = sum(len(before[k]["ranking"]) for k in before)
    print(f"{len(same)} of {len(before)} extractions bit for bit equal ({trees} trees scored)")
    print(f"{args.base} against {args.head or 'the working tree'}; planted targets {TARGETS}")
    print(f"(walls), {PERIODIC} (torus); differing: {sorted(set(before) - set(same))}")
    sys.exit(0 if len(same) == len(before) else 1)


if __name__ == "__main__":
    main()
