"""One record per target: what was extracted and how close it is to the truth.

A record is a flat JSON object (see ``RECORD_FIELDS``); ``seconds`` is its only timing
field, so two runs of the same benchmark give records equal once it is removed
(``without_timing``), whatever the workers or the scheduler.
"""

from __future__ import annotations

import math

from swarmrules.errors import InputError
from swarmrules.experiments.targets import TargetSpec
from swarmrules.trees import (
    Tree,
    multiset_exact,
    multiset_jaccard,
    parse_tree,
    set_jaccard,
    similarity_group,
)

__all__ = [
    "RECORD_FORMAT",
    "RECORD_FIELDS",
    "TIMING_FIELDS",
    "make_record",
    "check_record",
    "without_timing",
    "record_trees",
]

RECORD_FORMAT = "swarmrules-benchmark-record-1"
TIMING_FIELDS = ("seconds",)

# field -> accepted JSON types (bool is checked before int: it is an int in Python)
RECORD_FIELDS: dict[str, tuple[type, ...]] = {
    "format": (str,),
    "index": (int,),
    "target": (str,),
    "observation_seed": (int,),
    "search_seed": (int,),
    "tree": (str,),
    "fitness": (float, int),
    "set_jaccard": (float, int),
    "multiset_exact": (bool,),
    "multiset_jaccard": (float, int),
    "group": (str,),
    "evaluations": (int,),
    "runs": (int,),
    "seconds": (float, int),
    "history": (list,),
    "warnings": (list,),
}


def make_record(spec: TargetSpec, extracted: Tree, result: dict) -> dict:
    """The record of one target.

    result: ``fitness``, ``evaluations``, ``runs``, ``seconds``, ``history`` (per
    generation ``best``, ``mean``, ``best_tree``) and ``warnings`` of the extraction.
    """
    jac = set_jaccard(spec.tree, extracted)
    return {
        "format": RECORD_FORMAT,
        "index": spec.index,
        "target": spec.tree.text,
        "observation_seed": spec.observation_seed,
        "search_seed": spec.search_seed,
        "tree": extracted.text,
        "fitness": float(result["fitness"]),
        "set_jaccard": jac,
        "multiset_exact": multiset_exact(spec.tree, extracted),
        "multiset_jaccard": multiset_jaccard(spec.tree, extracted),
        "group": similarity_group(jac),
        "evaluations": int(result["evaluations"]),
        "runs": int(result["runs"]),
        "seconds": float(result["seconds"]),
        "history": list(result["history"]),
        "warnings": list(result.get("warnings", [])),
    }


def _type_ok(value, types: tuple[type, ...]) -> bool:
    if isinstance(value, bool):
        return bool in types
    return isinstance(value, types)


def check_record(data: object, spec: TargetSpec, where: str) -> dict:
    """``data`` if it is a whole, consistent record of target ``spec``; else InputError.

    Checks the fields and their types, that the record is of this very target (tree and
    seeds), and that its similarity figures agree with its trees.
    """
    hint = f"delete it to recompute target {spec.index}"
    if not isinstance(data, dict) or data.get("format") != RECORD_FORMAT:
        raise InputError(f"{where} is not a swarmrules benchmark record ({hint})")
    for name, types in RECORD_FIELDS.items():
        if name not in data or not _type_ok(data[name], types):
            raise InputError(f"{where}: field {name!r} is missing or malformed ({hint})")
    mine = (spec.index, spec.tree.text, spec.observation_seed, spec.search_seed)
    theirs = (data["index"], data["target"], data["observation_seed"], data["search_seed"])
    if mine != theirs:
        raise InputError(
            f"{where} is a record of another benchmark (its target or seeds differ from "
            f"this folder's manifest; {hint})"
        )
    try:
        extracted = parse_tree(data["tree"])
    except InputError as exc:
        raise InputError(f"{where}: bad extracted tree: {exc} ({hint})") from None
    expected = make_record(spec, extracted, data)
    for name in ("set_jaccard", "multiset_exact", "multiset_jaccard", "group"):
        if data[name] != expected[name]:
            raise InputError(f"{where}: {name} does not match its trees ({hint})")
    if not all(isinstance(h, dict) and _finite(h.get("best")) for h in data["history"]):
        raise InputError(f"{where}: malformed fitness history ({hint})")
    return data


def _finite(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def without_timing(record: dict) -> dict:
    """The record less its timing fields: what must be identical across runs."""
    return {k: v for k, v in record.items() if k not in TIMING_FIELDS}


def record_trees(record: dict) -> tuple[Tree, Tree]:
    """(target, extracted) trees of a record."""
    return parse_tree(record["target"]), parse_tree(record["tree"])
