"""Acceptance of the confidence verdict (issue 5) on random 3-leaf targets.

For each target (``random_trees(seed, count, 3)``, observed protocol, GA defaults):
extract, then judge with the report's defaults (5 alternatives, 16 fresh seed sets).
A *reference* judgement on 64 independent seed sets says whether the runner-up really
differs by more than the seed noise (its mean paired gap exceeds the standard deviation
of the paired differences, and it does not move exactly like the chosen tree). Checks:

- every target recovered exactly whose runner-up differs by more than the seed noise
  (and that has no same-motion twin) gets the verdict "unique";
- how often the verdict is "ambiguous" when the extraction was wrong versus right.

    .venv/bin/python benchmarks/bench_verdict.py [--targets 20] [--seed 0]

Not a test: it prints one line per target and a summary.
"""

from __future__ import annotations

import argparse
import time

from swarmrules.config import SearchConfig, SimConfig
from swarmrules.report import assess
from swarmrules.report.confidence import GAP_FLOOR, motion_signature, verdict_kind
from swarmrules.search import extract
from swarmrules.synthetic import observe
from swarmrules.trees import multiset_exact, random_trees

REFERENCE_SEEDS = 64
REFERENCE_ROOT = 10**9  # reference seed sets: a root no search or report uses


def really_apart(alt) -> bool:
    """The reference's notion: gap beyond one standard deviation of the seed noise."""
    return not alt.same_motion and alt.gap > max(alt.noise, GAP_FLOOR)


def judge(index: int, target, seed: int) -> dict:
    obs = observe(target, SimConfig(), seed=seed + 1000 + index)
    result = extract(obs, SearchConfig(seed=index))
    start = time.perf_counter()
    conf = assess(result, obs).confidence
    seconds = time.perf_counter() - start
    ref = assess(result, obs, seeds=REFERENCE_SEEDS, seed=REFERENCE_ROOT + index).confidence
    runner_up = ref.alternatives[1]
    return {
        "target": target,
        "found": result.tree,
        "exact": multiset_exact(result.tree, target),
        "same_motion": motion_signature(result.tree) == motion_signature(target),
        "verdict": conf.verdict,
        "fidelity": conf.fidelity.level,
        "runner_up": runner_up,
        "apart": really_apart(runner_up) and not ref.equivalent,
        "all_apart": all(really_apart(a) for a in ref.alternatives[1:]) and not ref.equivalent,
        "seconds": seconds,
    }


def show(row: dict) -> None:
    r = row["runner_up"]
    kind = verdict_kind(row["verdict"])
    print(
        f"{row['target'].codes:10} -> {row['found'].codes:10} "
        f"{'exact' if row['exact'] else ('same-motion' if row['same_motion'] else 'wrong'):11} "
        f"{kind:9} fidelity={row['fidelity']:12} runner-up {r.tree.codes:10} "
        f"gap {r.gap:7.3f} noise {r.noise:6.3f} {'apart' if row['apart'] else 'close'}"
    )


def _count(rows, test) -> str:
    return f"{sum(bool(test(r)) for r in rows)}/{len(rows)}"


def summary(rows: list[dict]) -> None:
    right = [r for r in rows if r["exact"]]
    twins = [r for r in rows if r["same_motion"] and not r["exact"]]
    wrong = [r for r in rows if not r["same_motion"]]
    must = [r for r in right if r["apart"]]

    def ambiguous(r):
        return r["verdict"].startswith("ambiguous")

    def flagged(r):
        return ambiguous(r) or r["fidelity"] not in ("exact", "faithful")

    print(f"\nrecovered exactly: {len(right)}/{len(rows)}; same motion, other leaves: {len(twins)}")
    ok = _count(must, lambda r: r["verdict"] == "unique")
    passed = all(r["verdict"] == "unique" for r in must)
    print(
        "acceptance: recovered exactly with a runner-up apart by more than the seed noise: "
        f"{len(must)}; verdict 'unique' for {ok} ({'PASS' if passed else 'FAIL'})"
    )
    print(f"ambiguous when right (exact):      {_count(right, ambiguous)}")
    print(f"ambiguous when same motion:        {_count(twins, ambiguous)}")
    print(f"ambiguous when wrong:              {_count(wrong, ambiguous)}")
    print(f"wrong flagged (ambiguous or fidelity not good): {_count(wrong, flagged)}")
    by_fidelity = _count(right, lambda r: flagged(r) and not ambiguous(r))
    print(f"right flagged by fidelity alone:   {by_fidelity}")
    print(f"assessment time: {max(r['seconds'] for r in rows):.2f} s at most")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0, help="seed of random_trees")
    args = parser.parse_args()
    rows = []
    for index, target in enumerate(random_trees(args.seed, args.targets, 3)):
        rows.append(judge(index, target, args.seed))
        show(rows[-1])
    summary(rows)


if __name__ == "__main__":
    main()
