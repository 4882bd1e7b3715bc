"""Summaries of benchmark records, beside the paper's numbers (Table 2 and §4).

The per-action analysis matches leaves multiset-wise (``leaf_confusion``): the leaves a
target and its extracted tree share (with counts) are recovered; each of the target's
remaining leaves is counted as replaced by the extracted tree's remaining leaves, spread
evenly over them. A row of the matrix therefore sums to the number of times the action
occurs in the targets, and its diagonal is how often it was recovered.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from swarmrules.experiments.records import record_trees
from swarmrules.trees import ACTIONS, GROUPS, N_ACTIONS

__all__ = [
    "PAPER",
    "summarise",
    "json_summary",
    "format_table",
    "leaf_confusion",
    "action_table",
    "records_csv",
]

# The paper's results, all over 100 targets; None where it gives no number.
PAPER: dict[int, dict[str, float | None]] = {
    3: {"exact": 75, "high": 18, "low": 7, "zero": 0, "mean_jaccard": 0.868},
    4: {"exact": 70, "high": None, "low": None, "zero": None, "mean_jaccard": None},
    5: {"exact": 57, "high": None, "low": None, "zero": None, "mean_jaccard": None},
    6: {"exact": 43, "high": None, "low": None, "zero": 0, "mean_jaccard": 0.778},
}
JSON_KEYS = ("targets", "exact", "high", "low", "zero", "mean_jaccard", "multiset_exact", "seconds")


def summarise(records: list[dict], seconds: float) -> dict:
    """Counts per group, means, and costs of a list of records; seconds: wall time."""
    groups = Counter(r["group"] for r in records)
    n = len(records)

    def mean(key: str) -> float | None:
        return float(np.mean([r[key] for r in records])) if n else None

    return {
        "targets": n,
        **{g: groups.get(g, 0) for g in GROUPS},
        "mean_jaccard": mean("set_jaccard"),
        "multiset_exact": sum(bool(r["multiset_exact"]) for r in records),
        "mean_multiset_jaccard": mean("multiset_jaccard"),
        "mean_evaluations": mean("evaluations"),
        "target_seconds": float(sum(r["seconds"] for r in records)),
        "seconds": float(seconds),
    }


def json_summary(summary: dict, extra: dict) -> dict:
    """The object ``--json`` prints: the contract keys first, then ``extra``."""
    return {k: summary[k] for k in JSON_KEYS} | extra


def _cell(value, digits: int) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def format_table(summary: dict, leaves: int, title: str) -> str:
    """Our numbers beside the paper's (over 100 targets), as a fixed-width text table."""
    paper = PAPER.get(leaves, {})
    rows = [  # (label, ours, paper's, digits of a float)
        ("targets", summary["targets"], 100 if paper else None, 0),
        ("exact (J = 1)", summary["exact"], paper.get("exact"), 0),
        ("high (0.5 <= J < 1)", summary["high"], paper.get("high"), 0),
        ("low (0 < J < 0.5)", summary["low"], paper.get("low"), 0),
        ("zero (J = 0)", summary["zero"], paper.get("zero"), 0),
        ("mean set Jaccard", summary["mean_jaccard"], paper.get("mean_jaccard"), 3),
        ("multiset exact", summary["multiset_exact"], None, 0),
        ("mean multiset Jaccard", summary["mean_multiset_jaccard"], None, 3),
        ("distinct trees simulated", summary["mean_evaluations"], None, 1),
        ("wall seconds", summary["seconds"], None, 2),
    ]
    lines = [title, f"{'':26}{'ours':>10}{'paper':>10}"]
    for label, ours, theirs, digits in rows:
        lines.append(f"{label:26}{_cell(ours, digits):>10}{_cell(theirs, digits):>10}")
    return "\n".join(lines)


def leaf_confusion(records: list[dict]) -> np.ndarray:
    """(9, 9) matrix: row = action in the target, column = action extracted in its place.

    Shared leaves (multiset intersection) go on the diagonal; each remaining target leaf
    is spread evenly over the remaining extracted leaves (see the module doc)."""
    out = np.zeros((N_ACTIONS, N_ACTIONS))
    for record in records:
        target, extracted = record_trees(record)
        t, e = target.counts, extracted.counts
        shared = t & e
        for a, k in shared.items():
            out[a, a] += k
        left_t, left_e = t - shared, e - shared
        m = sum(left_e.values())
        for a, ka in left_t.items():
            for b, kb in left_e.items():
                out[a, b] += ka * kb / m
    return out


def action_table(records: list[dict]) -> list[dict]:
    """Per action: how often it occurs and is recovered, leaf-wise and tree-wise.

    leaf_rate: recovered occurrences / occurrences (multiset matching); tree_rate: of the
    targets holding the action, the share whose extracted tree holds it too (the
    paper's "failed extraction" count is ``targets - found``); over_extracted: extracted
    leaves of this action that replaced another action."""
    conf = leaf_confusion(records)
    holding = Counter()
    found = Counter()
    for record in records:
        target, extracted = record_trees(record)
        for a in set(target.leaves):
            holding[a] += 1
            found[a] += a in extracted.leaves
    rows = []
    for a, name in enumerate(ACTIONS):
        occ = conf[a].sum()
        rows.append(
            {
                "action": name,
                "occurrences": float(occ),
                "recovered": float(conf[a, a]),
                "leaf_rate": float(conf[a, a] / occ) if occ else None,
                "targets": holding[a],
                "found": found[a],
                "tree_rate": found[a] / holding[a] if holding[a] else None,
                "over_extracted": float(conf[:, a].sum() - conf[a, a]),
            }
        )
    return rows


CSV_COLUMNS = (
    "index",
    "target",
    "tree",
    "fitness",
    "set_jaccard",
    "multiset_exact",
    "multiset_jaccard",
    "group",
    "evaluations",
    "runs",
    "seconds",
    "observation_seed",
    "search_seed",
)


def records_csv(records: list[dict]) -> str:
    """One row per record (trees quoted: they hold commas)."""
    import csv
    import io

    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for r in records:
        writer.writerow([r[c] for c in CSV_COLUMNS])
    return buf.getvalue()
