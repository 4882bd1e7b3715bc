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
    "draw_fit_by_size",
    "draw_learning_curve",
    "draw_node",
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


def draw_trees(extracted, true=None):
    """The extracted tree (green), beside the true one (red) when it is known; either a
    paper ``Tree`` or an extended ``Node`` (``draw_node``)."""

    def draw(tree, *args):
        return (draw_tree if isinstance(tree, Tree) else draw_node)(tree, *args)

    if true is None:
        return draw(extracted, None, GREEN, "extracted")
    width = 1.6 + 1.5 * max(_leaf_count(extracted), _leaf_count(true))
    fig, axes = plt.subplots(1, 2, figsize=(2 * width, 2.6 + 0.8 * _depth(extracted, true)))
    fig.set_layout_engine("constrained")
    draw(true, axes[0], RED, "true")
    draw(extracted, axes[1], GREEN, "extracted")
    return fig


def _leaf_count(tree) -> int:
    return (
        len(tree.leaves)
        if isinstance(tree, Tree)
        else sum(1 for n in tree.nodes() if not n.children)
    )


def _depth(*trees) -> int:
    return max(0 if isinstance(t, Tree) else max(t.depth - 1, 0) for t in trees)


def _layout(node, depth: int, at: list, out: list) -> float:
    """Preorder (node, x, depth) into ``out``; leaves at successive x, a composite over
    the middle of its children. Returns the node's x."""
    if not node.children:
        x = float(at[0])
        at[0] += 1
    else:
        xs = [_layout(c, depth + 1, at, out) for c in node.children]
        x = (xs[0] + xs[-1]) / 2
    out.append((node, x, depth))
    return x


def draw_node(node, ax=None, color: str = GREEN, title: str | None = None):
    """An extended tree (Sequence →, Fallback ?, conditions as ellipses, actions as
    boxes, parameters in brackets), root on top, children left to right in tick order."""
    leaves = _leaf_count(node)
    fig, ax = _axes(ax, (1.6 + 1.5 * leaves, 1.6 + 0.8 * node.depth))
    placed: list = []
    _layout(node, 0, [0], placed)
    where = {id(n): (x, -d) for n, x, d in placed}
    for n, x, d in placed:
        for c in n.children:
            cx, cy = where[id(c)]
            ax.plot([x, cx], [-d, cy], color=color, lw=1.2, zorder=1)
    for n, x, d in placed:
        ax.text(x, -d, *_node_label(n, color), ha="center", va="center", fontsize=9)
    ax.set_xlim(-0.7, max(leaves - 1, 0) + 0.7)
    ax.set_ylim(-max(d for _, _, d in placed) - 0.5, 0.5)
    ax.axis("off")
    if title:
        ax.set_title(title, color=color, fontsize=10)
    return fig


def _node_label(node, color: str) -> tuple[str, dict]:
    """(text, text keywords) of one node's box."""
    from swarmrules.trees.extended import COND, SEQ

    if node.children:
        word = "Sequence  →" if node.kind == SEQ else "Fallback  ?"
        box = {"boxstyle": "round,pad=0.45", "ec": color, "fc": color, "alpha": 0.25}
        return word, {"fontweight": "bold", "bbox": box}
    style = "ellipse,pad=0.3" if node.kind == COND else "round,pad=0.45"
    box = {"boxstyle": style, "ec": color, "lw": 1.6, "fc": "white"}
    text = node.name if not node.params else f"{node.name}\n{node.text[len(node.name) :]}"
    return text, {"bbox": box}


def draw_fit_by_size(by_size: list[dict], chosen: int, margins=None, ax=None):
    """Fit against complexity: the best score at each complexity (nodes plus parameter bits)
    the search met, the chosen (simplest within the seed noise) tree marked, and the
    band each complexity's tree may lie above the best score and still be chosen
    (``margins``, one per row of ``by_size``; None: no band)."""
    fig, ax = _axes(ax, (6, 3.4))
    sizes = [row["complexity"] for row in by_size]
    scores = [row["fitness"] for row in by_size]
    ax.plot(sizes, scores, "o-", color=GREY, ms=4, label="best score at that complexity")
    best = min(scores)
    if margins is not None and max(margins) > 0:
        top = [best + m for m in margins]
        ax.fill_between(sizes, best, top, step="mid", color=ORANGE, alpha=0.2, lw=0,
                        label="within seed noise")  # fmt: skip
    if chosen in sizes:
        ax.plot(chosen, scores[sizes.index(chosen)], "o", color=GREEN, ms=9, label="chosen")
    ax.set_xlabel("complexity (nodes + parameter bits)")
    ax.set_ylabel("score (lower is better)")
    ax.legend(frameon=False, fontsize=8)
    ax.grid(alpha=0.3)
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


def _segments(frames) -> list[slice]:
    """The rows of each window of a windowed series (a restart: ``frames`` not
    increasing); one slice for a plain series."""
    cuts = [0, *(np.flatnonzero(np.diff(frames) <= 0) + 1), len(frames)]
    return [slice(a, b) for a, b in zip(cuts[:-1], cuts[1:], strict=True)]


def draw_channels(observed, runs, dt=1.0, axes=None, names=CHANNELS, frames=None):
    """The metric channels ``names`` (default the nine): observed (red) against fresh
    runs of the extracted tree (green median, band from the 10th to the 90th percentile
    when the runs vary).

    observed: (frames, C); runs: (runs, frames, C); frames: the observation's frame of
    each row (default 0, 1, ...), a windowed series drawn one window at a time."""
    rows = -(-len(names) // 3)
    fig, axes = _grid(axes, rows, 3, (10, 7 * rows / 3))
    frames = np.arange(observed.shape[0]) if frames is None else np.asarray(frames)
    lo, mid, hi = np.percentile(runs, [10, 50, 90], axis=0)
    for c, (ax, name) in enumerate(zip(axes.flat, names, strict=False)):
        for k, w in enumerate(_segments(frames)):
            t = frames[w] * dt
            ax.plot(t, observed[w, c], color=RED, lw=1.6, label=None if k else "observed")
            if np.any(hi[w, c] > lo[w, c]):
                ax.fill_between(t, lo[w, c], hi[w, c], color=GREEN, alpha=0.25, lw=0)
            label = None if k else "extracted tree"
            ax.plot(t, mid[w, c], "--", color=GREEN, lw=1.4, label=label)
        ax.set_title(name, fontsize=10)
        ax.grid(alpha=0.3)
    for ax in axes.flat[len(names) :]:
        ax.axis("off")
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
    ax.set_yticks(
        [-r for r in range(len(alternatives))],
        [getattr(a.tree, "codes", None) or a.tree.text for a in alternatives],
    )
    ax.set_xlabel("score on fresh seeds (lower is better); × = fitness in the search")
    ax.grid(axis="x", alpha=0.3)
    ax.margins(y=0.15)
    return fig
