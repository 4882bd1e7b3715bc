"""Figure 2: how well each metric channel tells two trees apart.

For each pair p, a random target tree a (the benchmark's cancelling rule) and a second,
different random tree b are drawn from the p-th child of ``SeedSequence(seed)``, and three
swarms are simulated, each from its own random start and headings: a, a again, and b.
Every channel of the metrics is min-max normalised over all frames of all the runs (the
fitness's rule, SPEC §4), and the distance of two runs on a channel c is
sqrt(Σ_t (x_ct − y_ct)²). The *same-tree* distance of pair p compares the two runs of a,
the *different-tree* distance compares the first run of a with b.

A channel's discrimination is the probability that a different-tree distance exceeds a
same-tree distance (ties count half): the area under the ROC curve of the channel as a
same/different classifier; 0.5 is chance, 1 is perfect. ``all`` is the whole fitness
(every channel together).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from swarmrules.config import SimConfig, config_dict
from swarmrules.fitness import Normaliser
from swarmrules.metrics import CHANNELS, compute_metrics
from swarmrules.synthetic import observe
from swarmrules.trees import Tree, random_tree

__all__ = ["Discrimination", "discriminate", "auc", "draw_pairs", "boxplot"]

_SEED_MASK = (1 << 63) - 1


@dataclass
class Discrimination:
    """Distances per pair and channel: same (pairs, 10), different (pairs, 10); the last
    column is ``all``. trees: (a, b) per pair; seeds: the three run seeds per pair."""

    channels: tuple[str, ...]
    same: np.ndarray
    different: np.ndarray
    trees: list[tuple[Tree, Tree]]
    seeds: list[tuple[int, int, int]]
    config: dict

    def aucs(self) -> np.ndarray:
        pairs = zip(self.same.T, self.different.T, strict=True)
        return np.array([auc(s, d) for s, d in pairs])

    def table(self) -> list[dict]:
        """Per channel: AUC and the quartiles of both distances."""
        rows = []
        for c, name in enumerate(self.channels):
            s = np.percentile(self.same[:, c], [25, 50, 75])
            d = np.percentile(self.different[:, c], [25, 50, 75])
            rows.append(
                {
                    "channel": name,
                    "auc": auc(self.same[:, c], self.different[:, c]),
                    "same_q1": s[0],
                    "same_median": s[1],
                    "same_q3": s[2],
                    "different_q1": d[0],
                    "different_median": d[1],
                    "different_q3": d[2],
                }
            )
        return rows

    def to_dict(self) -> dict:
        return {
            "config": self.config,
            "channels": self.table(),
            "pairs": [
                {
                    "tree_a": a.text,
                    "tree_b": b.text,
                    "seeds": list(seeds),
                    "same": dict(zip(self.channels, map(float, s), strict=True)),
                    "different": dict(zip(self.channels, map(float, d), strict=True)),
                }
                for (a, b), seeds, s, d in zip(
                    self.trees, self.seeds, self.same, self.different, strict=True
                )
            ],
        }


def auc(same: np.ndarray, different: np.ndarray) -> float:
    """P(different > same) + ½ P(equal) over all (same, different) pairs of values."""
    s, d = np.asarray(same)[:, None], np.asarray(different)[None, :]
    return float(np.mean((d > s) + 0.5 * (d == s)))


def draw_pairs(
    seed: int, pairs: int, leaves: int
) -> tuple[list[tuple[Tree, Tree]], list[tuple[int, int, int]]]:
    """Pair p: tree a, a different tree b, and three run seeds, from child p of the seed."""
    trees, seeds = [], []
    for p in range(pairs):
        tree_seq, run_seq = np.random.SeedSequence(seed, spawn_key=(p,)).spawn(2)
        rng = np.random.default_rng(tree_seq)
        a = random_tree(rng, leaves)
        b = random_tree(rng, leaves)
        while b.canonical == a.canonical:
            b = random_tree(rng, leaves)
        trees.append((a, b))
        seeds.append(tuple(int(x) & _SEED_MASK for x in run_seq.generate_state(3, np.uint64)))
    return trees, seeds


def _channel_distances(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(pairs, frames, 9) twice -> (pairs, 10): per channel, then all channels."""
    sq = ((x - y) ** 2).sum(axis=1)
    return np.concatenate([np.sqrt(sq), np.sqrt(sq.sum(axis=1, keepdims=True))], axis=1)


def discriminate(
    pairs: int = 100, seed: int = 0, leaves: int = 3, sim: SimConfig | None = None
) -> Discrimination:
    """Same-tree and different-tree distances of ``pairs`` pairs (see the module doc)."""
    sim = sim or SimConfig()
    trees, seeds = draw_pairs(seed, pairs, leaves)
    runs = []
    for (a, b), (s1, s2, s3) in zip(trees, seeds, strict=True):
        runs += [observe(a, sim, s1).positions, observe(a, sim, s2).positions]
        runs.append(observe(b, sim, s3).positions)
    metrics = compute_metrics(
        np.stack(runs), sensing_distance=sim.sensing_distance, period=sim.period
    )
    z = Normaliser.fit(metrics).apply(metrics).reshape(pairs, 3, *metrics.shape[1:])
    return Discrimination(
        channels=(*CHANNELS, "all"),
        same=_channel_distances(z[:, 0], z[:, 1]),
        different=_channel_distances(z[:, 0], z[:, 2]),
        trees=trees,
        seeds=seeds,
        config={"pairs": pairs, "seed": seed, "leaves": leaves, "sim": config_dict(sim)},
    )


def boxplot(result: Discrimination, ax=None):
    """Box plots per channel: same-tree (blue) beside different-tree (orange) distances,
    each channel labelled with its AUC."""
    from swarmrules.experiments.figures import new_axes

    ax = new_axes(ax, (10.0, 4.5))
    n = len(result.channels)
    x = np.arange(n)
    style = {"widths": 0.35, "patch_artist": True, "showfliers": True}
    flier = {"markersize": 2}
    same = ax.boxplot(list(result.same.T), positions=x - 0.2, flierprops=flier, **style)
    diff = ax.boxplot(list(result.different.T), positions=x + 0.2, flierprops=flier, **style)
    for parts, colour in ((same, "#7fb3d5"), (diff, "#f0a35e")):
        for box in parts["boxes"]:
            box.set_facecolor(colour)
    labels = [f"{c}\nAUC {a:.2f}" for c, a in zip(result.channels, result.aucs(), strict=True)]
    ax.set_xticks(x, labels, fontsize=7)
    ax.set_ylabel("distance (normalised metrics)")
    ax.set_yscale("symlog", linthresh=0.1)  # linear near 0: a distance can be exactly 0
    ax.set_ylim(bottom=0)
    ax.legend([same["boxes"][0], diff["boxes"][0]], ["same tree", "different trees"])
    ax.set_title(f"Discrimination power of each metric ({len(result.same)} pairs)")
    return ax
