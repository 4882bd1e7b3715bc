"""The benchmark's figures. Each function draws on ``ax`` (a new figure when None) and
returns the axes; nothing is shown. Figures are built with ``matplotlib.figure.Figure``
(rendered by Agg), never through pyplot, so no global state or display is involved.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from swarmrules.experiments.summary import PAPER, action_table, leaf_confusion
from swarmrules.observation import atomic_path
from swarmrules.trees import ACTIONS, SHORT_CODES

__all__ = [
    "jaccard_histogram",
    "learning_curves",
    "confusion_matrix",
    "action_recovery",
    "save_figure",
    "write_figures",
    "new_axes",
]

GROUP_COLOURS = {"exact": "#2a9d4b", "high": "#8fbf3f", "low": "#e9a23b", "zero": "#c8453b"}


def new_axes(ax=None, size: tuple[float, float] = (6.0, 4.0)):
    """``ax``, or the axes of a new figure of ``size`` inches."""
    if ax is not None:
        return ax
    return Figure(figsize=size, layout="constrained").subplots()


def save_figure(fig: Figure, path: str | Path, dpi: int = 120) -> Path:
    """Write ``fig`` as PNG, all at once."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
    return Path(path)


def _group_of(j: float) -> str:
    return "exact" if j >= 1 else "high" if j >= 0.5 else "low" if j > 0 else "zero"


def jaccard_histogram(records: list[dict], ax=None, leaves: int | None = None):
    """Number of targets per set-Jaccard value (bars coloured by the paper's groups),
    with the paper's group counts in the legend when it has them."""
    ax = new_axes(ax)
    values = np.round([r["set_jaccard"] for r in records], 6)
    uniq, counts = np.unique(values, return_counts=True)
    colours = [GROUP_COLOURS[_group_of(v)] for v in uniq]
    ax.bar(uniq, counts, width=0.03, color=colours)
    for v, c in zip(uniq, counts, strict=True):
        ax.annotate(str(c), (v, c), ha="center", va="bottom", fontsize=8)
    labels = {"exact": "exact (J = 1)", "high": "high (J >= 0.5)", "low": "low", "zero": "zero"}
    handles = [Patch(color=GROUP_COLOURS[g], label=text) for g, text in labels.items()]
    ax.legend(handles=handles, loc="center left", fontsize=8)
    paper = PAPER.get(leaves or 0)
    if paper:
        text = ", ".join(f"{g} {paper[g]}" for g in GROUP_COLOURS if paper.get(g) is not None)
        ax.text(0.02, 0.97, f"paper (of 100): {text}", transform=ax.transAxes, va="top")
    ax.set_xlim(-0.05, 1.05)
    ax.set_xlabel("set Jaccard index, extracted vs true tree")
    ax.set_ylabel("targets")
    ax.set_title(f"Similarity of the extracted trees ({len(records)} targets)")
    return ax


def _quartiles(rows: list[list[float]]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Median and quartiles per generation over runs of possibly different lengths."""
    width = max(len(r) for r in rows)
    grid = np.full((len(rows), width), np.nan)
    for i, r in enumerate(rows):
        grid[i, : len(r)] = r
    return tuple(np.nanpercentile(grid, q, axis=0) for q in (25, 50, 75))


def learning_curves(records: list[dict], ax=None):
    """Best (green) and mean (red) fitness per generation: median over targets, with the
    interquartile range shaded (the paper's Figure 3)."""
    ax = new_axes(ax)
    for key, colour in (("best", "#2a9d4b"), ("mean", "#c8453b")):
        lo, mid, hi = _quartiles([[h[key] for h in r["history"]] for r in records])
        gens = np.arange(1, len(mid) + 1)
        ax.plot(gens, mid, color=colour, marker="." if len(gens) < 3 else None, label=key)
        ax.fill_between(gens, lo, hi, color=colour, alpha=0.25, linewidth=0)
    ax.set_xlabel("generation")
    ax.set_ylabel("fitness (lower is better)")
    ax.set_title(f"Learning curves, median and quartiles over {len(records)} targets")
    ax.legend()
    return ax


def confusion_matrix(records: list[dict], ax=None):
    """Leaf-wise confusion (rows: action in the target, columns: action extracted in its
    place; see ``summary.leaf_confusion``), coloured by the share of each row."""
    ax = new_axes(ax, (6.5, 5.5))
    conf = leaf_confusion(records)
    rows = conf.sum(axis=1, keepdims=True)
    share = np.divide(conf, rows, out=np.zeros_like(conf), where=rows > 0)
    ax.imshow(share, cmap="Greens", vmin=0, vmax=1)
    for (i, j), v in np.ndenumerate(conf):
        if v > 0:
            colour = "white" if share[i, j] > 0.6 else "black"
            label = f"{v:.0f}" if float(v).is_integer() else f"{v:.1f}"
            ax.text(j, i, label, ha="center", va="center", fontsize=8, color=colour)
    ticks = np.arange(len(ACTIONS))
    ax.set_xticks(ticks, SHORT_CODES)
    ax.set_yticks(ticks, [f"{n} ({c})" for n, c in zip(ACTIONS, SHORT_CODES, strict=True)])
    ax.set_xlabel("extracted as")
    ax.set_ylabel("action in the target")
    ax.set_title("Which action was extracted in place of which (leaf counts)")
    return ax


def action_recovery(records: list[dict], ax=None):
    """Per action: share of its leaf occurrences recovered (multiset matching) and share of
    the targets holding it whose extracted tree holds it too."""
    ax = new_axes(ax, (7.0, 4.0))
    table = action_table(records)
    x = np.arange(len(table))
    leaf = [r["leaf_rate"] if r["leaf_rate"] is not None else np.nan for r in table]
    tree = [r["tree_rate"] if r["tree_rate"] is not None else np.nan for r in table]
    ax.bar(x - 0.2, leaf, 0.4, label="leaves recovered", color="#2a9d4b")
    ax.bar(x + 0.2, tree, 0.4, label="targets where it was found", color="#7fb3d5")
    for i, r in enumerate(table):
        ax.annotate(f"n={r['targets']}", (i, 1.02), ha="center", fontsize=7)
    ax.set_xticks(x, SHORT_CODES)
    ax.set_ylim(0, 1.12)
    ax.set_ylabel("recovery rate")
    ax.set_title("Recovery per action (n: targets holding it)")
    ax.legend(loc="lower left", fontsize=8)
    return ax


def write_figures(folder: str | Path, records: list[dict], leaves: int) -> list[Path]:
    """The four benchmark figures, as PNG files in ``folder``."""
    folder = Path(folder)
    plots = {
        "jaccard_histogram.png": lambda: jaccard_histogram(records, leaves=leaves),
        "learning_curves.png": lambda: learning_curves(records),
        "confusion_matrix.png": lambda: confusion_matrix(records),
        "action_recovery.png": lambda: action_recovery(records),
    }
    return [save_figure(draw().figure, folder / name) for name, draw in plots.items()]
