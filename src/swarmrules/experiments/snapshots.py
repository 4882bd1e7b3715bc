"""Figure 4: the observed swarm (red discs) and the extracted tree's swarm (green rings) at
chosen times, with both trees drawn.

The extracted tree is re-simulated from the observation's first frame, in the
observation's world (its arena, agents and duration), with headings for ``random`` from
``seed``: one run of a possibly stochastic tree, not the search's own runs.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.collections import PatchCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle, FancyBboxPatch, Rectangle

from swarmrules.config import SimConfig
from swarmrules.errors import InputError
from swarmrules.observation import Trajectory
from swarmrules.search import candidate_config, prepare_observation
from swarmrules.simulation import draw_headings, simulate
from swarmrules.trees import Tree, encode_batch

__all__ = ["resimulate", "frame_indices", "draw_swarms", "draw_trees", "snapshot_figure"]

RED, GREEN = "#d62728", "#2ca02c"


def resimulate(obs: Trajectory, tree: Tree, sim: SimConfig, seed: int = 0) -> np.ndarray:
    """Positions (frames, agents, 2) of ``tree`` run from ``obs``'s first frame."""
    world = candidate_config(obs, sim)
    headings = draw_headings(seed, world.ticks, world.agents)
    initial = np.ascontiguousarray(obs.positions[:1], dtype=np.float64)
    return simulate(encode_batch([tree]), initial, headings[None], world)[0]


def frame_indices(times: Sequence[float], dt: float, frames: int) -> list[int]:
    """The frame shown for each time (nearest frame); InputError beyond the trajectory."""
    out = []
    for t in times:
        k = round(float(t) / dt)
        if not 0 <= k < frames:
            raise InputError(
                f"time {t:g} s is outside the observation (0 to {(frames - 1) * dt:g} s)"
            )
        out.append(k)
    return out


def draw_swarms(ax, original: np.ndarray, extracted: np.ndarray, arena, radius: float, title):
    """Discs of the original swarm (red) and the extracted one (green) in the arena."""
    w, h = arena
    ax.add_patch(Rectangle((0, 0), w, h, fill=False, color="black", linewidth=1))
    # the original filled, the extracted as rings: where both swarms coincide (at t = 0
    # they share the first frame) both stay visible
    styles = (
        (original, {"facecolor": RED, "alpha": 0.75, "edgecolor": "none"}),
        (extracted, {"facecolor": "none", "edgecolor": GREEN, "linewidth": 1.8}),
    )
    for pos, style in styles:
        discs = [Circle((x, y), radius) for x, y in pos]
        ax.add_collection(PatchCollection(discs, **style))
    ax.set_xlim(-0.1, w + 0.1)
    ax.set_ylim(-0.1, h + 0.1)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title(title)
    return ax


def _tree_boxes(ax, tree: Tree | None, y: float, colour: str, label: str) -> None:
    """A Sequence box over a row of leaf boxes, joined by lines, at height y (axes 0..1)."""
    ax.text(0.02, y + 0.2, label, color=colour, fontsize=9, weight="bold")
    if tree is None:
        ax.text(0.5, y, "(unknown)", ha="center", va="center", color=colour)
        return
    root = (0.5, y + 0.1)
    n = len(tree.names)
    xs = [(i + 0.5) / n for i in range(n)]
    for x, name in zip(xs, tree.names, strict=True):
        ax.plot([root[0], x], [root[1] - 0.03, y - 0.07], color=colour, linewidth=1)
        _box(ax, (x, y - 0.1), name.replace("_", "\n"), colour, 0.9 / n)
    _box(ax, root, "sequence →", colour, 0.3)


def _box(ax, centre, text: str, colour: str, width: float) -> None:
    x, y = centre
    ax.add_patch(
        FancyBboxPatch(
            (x - width / 2, y - 0.035),
            width,
            0.07,
            boxstyle="round,pad=0.005",
            facecolor="white",
            edgecolor=colour,
        )
    )
    ax.text(x, y, text, ha="center", va="center", fontsize=7, color=colour)


def draw_trees(ax, original: Tree | None, extracted: Tree, title: str = "behaviour trees"):
    """The original tree (red, top) and the extracted one (green, bottom) as boxes."""
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.axis("off")
    _tree_boxes(ax, original, 0.62, RED, "original")
    _tree_boxes(ax, extracted, 0.14, GREEN, "extracted")
    ax.set_title(title)
    return ax


def snapshot_figure(
    obs: Trajectory,
    extracted: Tree,
    *,
    times: Sequence[float] = (0, 20, 40),
    sim: SimConfig | None = None,
    seed: int = 0,
    original: Tree | None = None,
) -> Figure:
    """One panel per time (original red, extracted green) and a panel of both trees."""
    sim = sim or SimConfig()
    obs, _ = prepare_observation(obs, sim)
    frames = frame_indices(times, obs.dt, obs.frames)
    ours = resimulate(obs, extracted, sim, seed)
    fig = Figure(figsize=(3.2 * (len(frames) + 1.3), 3.4), layout="constrained")
    axes = fig.subplots(1, len(frames) + 1, width_ratios=[1] * len(frames) + [1.3])
    for ax, t, k in zip(axes[:-1], times, frames, strict=True):
        draw_swarms(ax, obs.positions[k], ours[k], obs.arena, sim.radius, f"t = {t:g} s")
    draw_trees(axes[-1], original, extracted)
    return fig
