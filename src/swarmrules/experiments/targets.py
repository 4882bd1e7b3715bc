"""The benchmark's configuration and its targets (SPEC §1, issue 4).

Every target is a function of (seed, index) alone: the index-th child of
``SeedSequence(seed)`` is split into three streams, one for the target tree (leaves
uniform, cancelling pairs redrawn), one for the observation (its initial state and
headings, via ``synthetic.observe``) and one for the search. Results therefore do not
depend on how many workers run, in which order, or how targets are batched; and the
first k targets of a run of n are the targets of a run of k.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field

import numpy as np

from swarmrules.config import SearchConfig, SimConfig, config_dict
from swarmrules.errors import InputError
from swarmrules.trees import Tree, random_tree

__all__ = ["BenchmarkConfig", "TargetSpec", "target_spec", "target_specs", "SOURCES"]

SOURCES = ("trajectory", "video")
_SEED_MASK = (1 << 63) - 1  # SearchConfig and observe take seeds in [0, 2**63)


@dataclass(frozen=True, kw_only=True)
class BenchmarkConfig:
    """What a benchmark folder holds the results of; saved as its manifest.

    targets: number of target trees; seed: the benchmark seed (per-target seeds derive
    from it); source: observations from the simulated trajectory, or from a rendered
    video tracked back; search: the extraction settings (its ``seed`` is ignored: each
    target has its own); sim: the simulated world of targets and candidates.
    """

    targets: int = 100
    seed: int = 0
    source: str = "trajectory"
    search: SearchConfig = field(default_factory=SearchConfig)
    sim: SimConfig = field(default_factory=SimConfig)

    def __post_init__(self) -> None:
        if not 1 <= self.targets <= 1_000_000:
            raise InputError(f"targets must be in [1, 1000000], got {self.targets}")
        if not 0 <= self.seed < 2**63:
            raise InputError(f"seed must be in [0, 2**63), got {self.seed}")
        if self.source not in SOURCES:
            raise InputError(f"source must be 'trajectory' or 'video', got {self.source!r}")
        # The search seed is per target: normalise it so that it never makes two
        # otherwise equal configurations differ.
        object.__setattr__(self, "search", dataclasses.replace(self.search, seed=0))

    def to_dict(self) -> dict:
        """JSON-ready, and equal (==) for equal configurations after a JSON round trip."""
        search = config_dict(self.search)
        del search["seed"]
        data = {
            "targets": self.targets,
            "seed": self.seed,
            "source": self.source,
            "search": search,
            "sim": config_dict(self.sim),
        }
        return json.loads(json.dumps(data))

    @classmethod
    def from_dict(cls, data: dict) -> BenchmarkConfig:
        """Inverse of ``to_dict``; raises InputError for anything else."""
        try:
            sim = dict(data["sim"])
            if sim.get("perception_range") is None:
                sim["perception_range"] = math.inf
            sim["arena"] = tuple(sim["arena"])
            return cls(
                targets=int(data["targets"]),
                seed=int(data["seed"]),
                source=str(data["source"]),
                search=SearchConfig(**data["search"]),
                sim=SimConfig(**sim),
            )
        except (KeyError, TypeError, ValueError) as exc:
            if isinstance(exc, InputError):
                raise
            raise InputError(f"not a benchmark configuration: {exc}") from None


@dataclass(frozen=True)
class TargetSpec:
    """One target: its index, its tree, and the seeds of its observation and search."""

    index: int
    tree: Tree
    observation_seed: int
    search_seed: int

    def to_dict(self) -> dict:
        return {
            "index": self.index,
            "leaves": list(self.tree.leaves),
            "observation_seed": self.observation_seed,
            "search_seed": self.search_seed,
        }

    @classmethod
    def from_dict(cls, data: dict) -> TargetSpec:
        return cls(
            int(data["index"]),
            Tree(tuple(data["leaves"])),
            int(data["observation_seed"]),
            int(data["search_seed"]),
        )


def _int_seed(seq: np.random.SeedSequence) -> int:
    return int(seq.generate_state(1, np.uint64)[0]) & _SEED_MASK


def target_spec(seed: int, index: int, leaves: int) -> TargetSpec:
    """Target ``index`` of the benchmark seeded ``seed``: the index-th child of
    ``SeedSequence(seed)``, spawned into (tree, observation, search) streams."""
    child = np.random.SeedSequence(seed, spawn_key=(index,))
    tree_seq, obs_seq, search_seq = child.spawn(3)
    tree = random_tree(np.random.default_rng(tree_seq), leaves, cancelling_rule=True)
    return TargetSpec(index, tree, _int_seed(obs_seq), _int_seed(search_seq))


def target_specs(config: BenchmarkConfig) -> list[TargetSpec]:
    """All targets of a benchmark, in index order."""
    return [target_spec(config.seed, i, config.search.leaves) for i in range(config.targets)]
