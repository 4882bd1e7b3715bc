"""Figures of a report, drawn with matplotlib's Agg backend (no display needed).

Every function takes ``ax=None`` (or ``axes=None`` for a grid), draws into a new figure
when none is given, returns the Figure, and never calls ``plt.show``. Colours follow the
paper: the observed (original) swarm red, the extracted one green.
"""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")  # a report is written by a command line tool: never open a window

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection, LineCollection  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from swarmrules.metrics import CHANNELS  # noqa: E402
from swarmrules.trees import Tree  # noqa: E402

__all__ = [
    "GREEN",
    "ORANGE",
    "RED",
    "draw_alternatives",
    "draw_channels",
    "draw_learning_curve",
    "draw_snapshots",
    "draw_tree",
    "draw_trees",
    "png_bytes",
    "snapshot_times",
]

RED = "#d62728"
GREEN = "#2ca02c"
ORANGE = "#ff7f0e"
GREY = "#7f7f7f"
_TRAIL = 8  # frames of trail behind each agent in a snapshot


def _axes(ax, size=(6, 4)):
    if ax is not None:
        return ax.figure, ax
    fig, ax = plt.subplots(figsize=size, layout="constrained")
    return fig, ax


def _grid(axes, rows, cols, size):
    if axes is not None:
        axes = np.asarray(axes).reshape(rows, cols)
        return axes.flat[0].figure, axes
    fig, axes = plt.subplots(rows, cols, figsize=size, layout="constrained", squeeze=False)
    return fig, axes


def png_bytes(fig, dpi: int = 100) -> bytes:
    """The figure as PNG bytes; the figure is closed (reports draw many figures)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    return buf.getvalue()


# --- the tree ----------------------------------------------------------------------


def draw_tree(tree: Tree, ax=None, color: str = GREEN, title: str | None = None):
    """A Sequence node above its leaves, left to right in ticking order."""
    fig, ax = _axes(ax, (1.6 + 1.5 * len(tree.leaves), 2.4))
    n = len(tree.leaves)
    xs = np.linspace(0.0, 1.0, n) if n > 1 else np.array([0.5])
    box = {"boxstyle": "round,pad=0.45", "ec": color, "lw": 1.6}
    for x, name, code in zip(xs, tree.names, tree.codes.split("-"), strict=True):
        ax.plot([0.5, x], [0.78, 0.28], color=color, lw=1.2, zorder=1)
        label = f"{name}\n({code})"
        ax.text(x, 0.2, label, ha="center", va="center", fontsize=9, bbox=box | {"fc": "white"})
    root = box | {"fc": color, "alpha": 0.25}
    ax.text(0.5, 0.85, "Sequence  →", ha="center", va="center", fontweight="bold", bbox=root)
    ax.set_xlim(-0.25, 1.25)
    ax.set_ylim(0.0, 1.05)
    ax.axis("off")
    if title:
        ax.set_title(title, color=color, fontsize=10)
    return fig


def draw_trees(extracted: Tree, true: Tree | None = None):
    """The extracted tree (green), beside the true one (red) when it is known."""
    if true is None:
        return draw_tree(extracted, title="extracted")
    width = 1.6 + 1.5 * max(len(extracted.leaves), len(true.leaves))
    fig, axes = plt.subplots(1, 2, figsize=(2 * width, 2.6), layout="constrained")
    draw_tree(true, axes[0], RED, "true")
    draw_tree(extracted, axes[1], GREEN, "extracted")
    return fig


# --- the swarm ---------------------------------------------------------------------


def snapshot_times(frames: int, count: int = 4) -> list[int]:
    """`count` frames spread evenly from the first to the last."""
    return sorted({int(round(f)) for f in np.linspace(0, frames - 1, count)})


def _draw_swarm(ax, positions, frame, arena, radius, color):
    """Agents at `frame` as discs of their true size, with a short trail."""
    w, h = arena
    ax.add_patch(Rectangle((0, 0), w, h, fill=False, ec="black", lw=1))
    size = np.full(positions.shape[1], 2.0 * radius)
    discs = EllipseCollection(
        size, size, np.zeros_like(size), units="xy", offsets=positions[frame],
        offset_transform=ax.transData, facecolors=color, edgecolors="black", linewidths=0.4,
        alpha=0.85,
    )  # fmt: skip
    ax.add_collection(discs)
    trail = positions[max(0, frame - _TRAIL) : frame + 1]
    # one collection for all the trails and one for all the discs: a Line2D and a Circle
    # per agent took seconds at 1,000 agents (the trails are drawn over the discs)
    trails = LineCollection(list(np.swapaxes(trail, 0, 1)), colors=color, lw=0.7, alpha=0.35)
    ax.add_collection(trails)
    ax.set_xlim(-0.02 * w, 1.02 * w)
    ax.set_ylim(-0.02 * h, 1.02 * h)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for spine in ax.spines.values():  # the arena rectangle is the frame
        spine.set_visible(False)


def draw_snapshots(observed, simulated, arena, radius, dt=1.0, times=None, axes=None):
    """Observed swarm (red, top row) and the extracted tree's swarm (green, bottom row)
    at the same times, like the paper's Figure 4.

    observed, simulated: positions (frames, agents, 2); times: frame indices."""
    times = snapshot_times(len(observed)) if times is None else list(times)
    fig, axes = _grid(axes, 2, len(times), (2.4 * len(times), 5.0))
    for col, frame in enumerate(times):
        _draw_swarm(axes[0, col], observed, frame, arena, radius, RED)
        _draw_swarm(axes[1, col], simulated, min(frame, len(simulated) - 1), arena, radius, GREEN)
        axes[0, col].set_title(f"t = {frame * dt:g} s", fontsize=10)
    axes[0, 0].set_ylabel("observed", color=RED)
    axes[1, 0].set_ylabel("extracted tree", color=GREEN)
    return fig


# --- the search --------------------------------------------------------------------


def draw_learning_curve(history: list[dict], ax=None):
    """Best (green) and mean (red) fitness of each generation, as in the paper."""
    fig, ax = _axes(ax, (6, 3.4))
    gens = [h["generation"] for h in history]
    ax.plot(gens, [h["mean"] for h in history], "o-", color=RED, ms=3, label="mean")
    ax.plot(gens, [h["best"] for h in history], "o-", color=GREEN, ms=3, label="best")
    ax.set_xlabel("generation")
    ax.set_ylabel("fitness (lower is better)")
    ax.legend(frameon=False)
    ax.grid(alpha=0.3)
    return fig


def draw_channels(observed, runs, dt=1.0, axes=None):
    """The nine metric channels: observed (red) against fresh runs of the extracted tree
    (green median, band from the 10th to the 90th percentile when the runs vary).

    observed: (frames, 9); runs: (runs, frames, 9)."""
    fig, axes = _grid(axes, 3, 3, (10, 7))
    t = np.arange(observed.shape[0]) * dt
    lo, mid, hi = np.percentile(runs, [10, 50, 90], axis=0)
    for c, (ax, name) in enumerate(zip(axes.flat, CHANNELS, strict=True)):
        ax.plot(t, observed[:, c], color=RED, lw=1.6, label="observed")
        if np.any(hi[:, c] > lo[:, c]):
            ax.fill_between(t, lo[:, c], hi[:, c], color=GREEN, alpha=0.25, lw=0)
        ax.plot(t, mid[:, c], "--", color=GREEN, lw=1.4, label="extracted tree")
        ax.set_title(name, fontsize=10)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(frameon=False, fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    return fig


def draw_alternatives(alternatives, ax=None):
    """Each alternative's score on every fresh seed set (dots), mean ± one standard
    deviation (bar) and its search fitness (×). Chosen green, within noise orange."""
    fig, ax = _axes(ax, (7, 0.9 + 0.55 * len(alternatives)))
    for row, alt in enumerate(alternatives):
        y = -row
        color = GREEN if row == 0 else (GREY if alt.distinguishable else ORANGE)
        jitter = np.linspace(-0.15, 0.15, len(alt.scores))
        ax.scatter(alt.scores, y + jitter, s=9, color=color, alpha=0.5, lw=0)
        ax.errorbar(alt.mean, y, xerr=alt.sd, fmt="o", color=color, capsize=4, ms=6)
        if alt.search_fitness is not None:
            ax.plot(alt.search_fitness, y, "x", color="black", ms=7)
    ax.set_yticks([-r for r in range(len(alternatives))], [a.tree.codes for a in alternatives])
    ax.set_xlabel("score on fresh seeds (lower is better); × = fitness in the search")
    ax.grid(axis="x", alpha=0.3)
    ax.margins(y=0.15)
    return fig
