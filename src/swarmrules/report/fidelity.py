"""Behavioural fidelity: is the observation just one more run of the chosen tree?

The distance from the observation to fresh runs of the tree is compared with the
distances between those runs (the search's normalised distance throughout). If the tree
explains the observation, the observation is exchangeable with its runs: the ratio is
about 1 and the observation is not further out than a typical run.

Per channel (``channel_shares``): the squared distance splits into the nine metric
channels, so each channel's share of the observation's distance to the runs says which
channels the tree does not reproduce (the nine, or the extended grammar's chosen
channels); each is set beside the same channel's distance
between the runs themselves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.distance import pdist, squareform

from swarmrules.fitness import Normaliser, fitness
from swarmrules.metrics import CHANNELS

__all__ = [
    "EXACT_TOLERANCE",
    "GAP_FLOOR",
    "NOT_REPRODUCED",
    "TYPICAL",
    "Fidelity",
    "channel_shares",
    "fidelity",
]

# Gaps below this (in fitness units, which are O(1..10)) are float rounding, not evidence.
GAP_FLOOR = 1e-6
# When the runs do not vary (a tree without `random` from the observed start), the
# observation counts as reproduced exactly within this distance (the search's normalised
# units, in which a channel's range is 1, over all frames): float rounding between a
# file and its replay gave differences of 1e-6 in max_shift, which GAP_FLOOR alone
# called "not reproduced".
EXACT_TOLERANCE = 1e-3
TYPICAL = 0.05  # below this share of runs as far out, the observation is not a run
# a channel is not reproduced when the observation is this many times further from the
# runs, in that channel, than the runs are from each other (root mean squares)
NOT_REPRODUCED = 2.0


@dataclass(frozen=True)
class Fidelity:
    """Observation-to-runs distance against run-to-run distance of the chosen tree."""

    to_observation: float  # mean_j d(O, A_j)
    between_runs: float  # mean_{i<j} d(A_i, A_j)
    ratio: float | None  # to_observation / between_runs (None when runs do not vary)
    typicality: float  # share of runs at least as far from the other runs as O is
    runs: int
    level: str  # "exact", "faithful", "not exact" or "not faithful"
    words: str
    channels: tuple = ()  # per channel: share, ratio, reproduced (``channel_shares``)

    @property
    def good(self) -> bool:
        return self.level in ("exact", "faithful")

    @property
    def not_reproduced(self) -> list[str]:
        """The channels the tree does not reproduce, largest share first."""
        bad = [c for c in self.channels if not c["reproduced"]]
        return [c["channel"] for c in sorted(bad, key=lambda c: -c["share"])]

    def to_dict(self) -> dict:
        out = {k: getattr(self, k) for k in self.__dataclass_fields__}
        out["channels"] = list(self.channels)
        out["not_reproduced"] = self.not_reproduced
        return out


def _pairwise(z: np.ndarray) -> np.ndarray:
    """Distances (runs, runs) between normalised runs z (runs, frames, channels).

    Computed from differences (not the Gram matrix), so identical runs are exactly 0."""
    return squareform(pdist(z.reshape(len(z), -1)))


def _fidelity_words(to_obs: float, between: float, typical: float, ratio) -> tuple[str, str]:
    """(level, sentence): exact, not exact, faithful or not faithful."""
    if between <= GAP_FLOOR:
        if to_obs <= EXACT_TOLERANCE:
            return "exact", "the tree reproduces the observation, and its runs do not vary"
        return "not exact", (
            f"the tree's runs do not vary from this start, and the observation is "
            f"{to_obs:.3g} away from them"
        )
    if typical >= TYPICAL:
        return "faithful", (
            f"the observation is as close to the tree's runs as they are to each other "
            f"(ratio {ratio:.2f}; {typical:.0%} of runs are at least as far out)"
        )
    return "not faithful", (
        f"the observation lies outside the tree's own variability "
        f"(ratio {ratio:.2f}; fewer than {TYPICAL:.0%} of runs are as far out)"
    )


def _pair_sums(z: np.ndarray) -> np.ndarray:
    """Per-channel squared distances (pairs, channels) of every pair i < j of runs z
    (runs, frames, channels), in ``triu_indices`` order.

    One run against the later ones at a time: the pairs' differences all at once took
    pairs x frames x channels floats (2.9 GB for 64 runs of 10,000 frames)."""
    rows = [((z[i + 1 :] - z[i]) ** 2).sum(axis=1) for i in range(len(z) - 1)]
    return np.concatenate(rows)


def channel_shares(
    observed: np.ndarray, runs: np.ndarray, norm: Normaliser, names=CHANNELS
) -> tuple:
    """One dict per metric channel (``names``, in the columns' order): ``share`` of the
    observation's squared distance to the runs (mean over runs; the shares sum to 1, or
    are all 0 when the runs reproduce the observation exactly), ``to_observation`` and
    ``between_runs`` (root mean squared distances in that channel), their ``ratio``
    (None when the runs do not vary in it) and ``reproduced`` (ratio at most
    ``NOT_REPRODUCED``; without variation, a distance within ``EXACT_TOLERANCE``)."""
    z = norm.apply(runs)
    obs_sq = ((z - norm.apply(observed)[None]) ** 2).sum(axis=1).mean(axis=0)
    n = len(runs)
    between_sq = np.zeros_like(obs_sq)
    if n > 1:
        between_sq = _pair_sums(z).mean(axis=0)
    total = float(obs_sq.sum())
    out = []
    for c, name in enumerate(names):
        to_obs, between = float(np.sqrt(obs_sq[c])), float(np.sqrt(between_sq[c]))
        ratio = to_obs / between if between > GAP_FLOOR else None
        ok = to_obs <= EXACT_TOLERANCE if ratio is None else ratio <= NOT_REPRODUCED
        share = float(obs_sq[c]) / total if total > 0 else 0.0
        out.append(
            {
                "channel": name,
                "share": share,
                "to_observation": to_obs,
                "between_runs": between,
                "ratio": ratio,
                "reproduced": bool(ok),
            }
        )
    return tuple(out)


def fidelity(observed: np.ndarray, runs: np.ndarray, norm: Normaliser, names=CHANNELS) -> Fidelity:
    """d(O, runs) against d(run, run), with the search's distance; observed (frames, C)
    and runs (runs, frames, C) in the channels ``names`` (default the nine).

    Typicality treats each run in turn as a pseudo-observation: the share of runs whose
    mean distance to the other runs is at least the observation's (a rank p-value)."""
    to_obs = float(fitness(observed, runs, norm).mean())
    n = len(runs)
    between, typical, ratio = 0.0, 1.0, None
    if n > 1:
        d = _pairwise(norm.apply(runs))
        between = float(d[np.triu_indices(n, 1)].mean())
        null = d.sum(axis=1) / (n - 1)  # each run's mean distance to the others
        typical = float((1 + np.sum(null >= to_obs - 1e-12)) / (n + 1))
        ratio = to_obs / between if between > GAP_FLOOR else None
    level, words = _fidelity_words(to_obs, between, typical, ratio)
    channels = channel_shares(observed, runs, norm, names)
    return Fidelity(to_obs, between, ratio, typical, n, level, f"{level}: {words}", channels)
