"""The batched swarm simulator (SPEC §2): random draws and validation around the kernels.

Everything random is drawn here, from explicit seeds, with numpy Generators; the numba
kernels in ``kernels.py`` are deterministic functions of their inputs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from swarmrules.config import SimConfig
from swarmrules.errors import InputError
from swarmrules.periodic import wrap
from swarmrules.simulation import kernels
from swarmrules.trees import FAILING_LEAF, Tree, as_generator, encode_batch

__all__ = [
    "random_initial_positions",
    "draw_headings",
    "simulate",
    "simulate_trees",
    "desired_vectors",
    "wrap_positions",
]

Seed = int | np.random.Generator | None

# Rejection sampling of initial positions gives up after this many candidates in a row
# were rejected (the arena is too crowded for random placement).
MAX_CONSECUTIVE_REJECTIONS = 10_000
_BLOCK = 256  # candidates drawn from the Generator at once


def random_initial_positions(seed: Seed, agents: int, config: SimConfig) -> np.ndarray:
    """Positions (agents, 2) uniform in [r, W - r] x [r, H - r], no two closer than 2r
    (on a torus: uniform in [0, W) x [0, H), minimum-image distances).

    Sequential rejection sampling: candidates are drawn in blocks of 256 points from
    ``as_generator(seed)`` and each is kept when it is at least 2r from every agent kept
    so far. Raises InputError when 10,000 candidates in a row are rejected.
    """
    agents = int(agents)
    if agents < 0:
        raise InputError(f"agents must be >= 0, got {agents}")
    rng = as_generator(seed)
    r = config.radius
    width, height = config.arena
    torus = config.boundary == "periodic"
    lo = np.zeros(2) if torus else np.array([r, r])
    span = np.array([width, height]) if torus else np.array([width - 2 * r, height - 2 * r])
    size = np.array([width, height])
    min_d2 = (2 * r) ** 2
    placed = np.empty((agents, 2))
    count = 0
    rejected = 0
    while count < agents:
        block = lo + span * rng.random((_BLOCK, 2))
        for point in block:
            diff = placed[:count] - point
            if torus:  # minimum image
                diff -= size * np.round(diff / size)
            if count == 0 or np.min(np.einsum("ij,ij->i", diff, diff)) >= min_d2:
                placed[count] = point
                count += 1
                rejected = 0
                if count == agents:
                    break
            else:
                rejected += 1
                if rejected >= MAX_CONSECUTIVE_REJECTIONS:
                    raise InputError(
                        f"could not place {agents} agents of radius {r} m without overlap in "
                        f"a {width} x {height} m arena (placed {count}); use fewer agents "
                        "or a larger arena"
                    )
    return placed


def draw_headings(seed: Seed, ticks: int, agents: int) -> np.ndarray:
    """Headings (ticks, agents) uniform in [0, 2π): one per agent per tick for `random`."""
    ticks = int(ticks)
    agents = int(agents)
    if ticks < 0 or agents < 0:
        raise InputError(f"ticks and agents must be >= 0, got {ticks} and {agents}")
    rng = as_generator(seed)
    headings = rng.random((ticks, agents)) * (2.0 * math.pi)
    headings[headings >= 2.0 * math.pi] = 0.0  # guard against rounding up to 2π
    return headings


def _kernel_params(config: SimConfig) -> tuple:
    """The scalars of ``kernels.simulate_one``, in its order."""
    width, height = config.arena
    return (
        float(config.speed),
        float(config.tick),
        float(config.radius),
        float(width),
        float(height),
        float(config.sensing_distance),
        float(config.perception_range),
        int(config.relax_passes),
        float(config.overlap_tolerance),
    )


def wrap_positions(positions: np.ndarray, config: SimConfig) -> np.ndarray:
    """Positions (..., 2) onto the torus [0, W) x [0, H) (unchanged with walls)."""
    return positions if config.period is None else wrap(positions, config.period)


def _check_leaves(leaves: np.ndarray, ndim: int) -> np.ndarray:
    arr = np.asarray(leaves)
    if arr.ndim != ndim or (arr.size and not np.issubdtype(arr.dtype, np.integer)):
        shape = "(batch, L)" if ndim == 2 else "(L,)"
        raise InputError(
            f"leaves must be an integer array {shape} padded with -1 (from encode_batch), "
            f"got shape {arr.shape} dtype {arr.dtype}"
        )
    if arr.shape[-1] < 1:
        raise InputError("leaves must have at least one column")
    if arr.size and (arr.min() < -1 or arr.max() > FAILING_LEAF):
        raise InputError(
            f"leaf codes must be in -1 .. {FAILING_LEAF}, got {arr.min()}..{arr.max()}"
        )
    return np.ascontiguousarray(arr, dtype=np.int64)


def _check_float(name: str, values: np.ndarray, shape: tuple[int | None, ...], what: str):
    try:
        arr = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be an array of numbers of shape {what}") from None
    ok = arr.ndim == len(shape) and all(
        s is None or s == a for s, a in zip(shape, arr.shape, strict=True)
    )
    if not ok:
        raise InputError(f"{name} must have shape {what}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be finite (no NaN or infinity)")
    return np.ascontiguousarray(arr)


def _wrap_headings(headings: np.ndarray) -> np.ndarray:
    """Headings outside [0, 2π) brought into it (the kernels' sine and cosine are exact to
    an ulp for |h| up to 1e5 only); headings already inside are left untouched."""
    if headings.size and (headings.min() < 0.0 or headings.max() >= 2.0 * math.pi):
        headings = np.mod(headings, 2.0 * math.pi)
    return headings


def simulate(
    leaves: np.ndarray, initial: np.ndarray, headings: np.ndarray, config: SimConfig
) -> np.ndarray:
    """Simulate a batch of swarms.

    leaves: int64 (batch, L) padded with -1 (``encode_batch``); initial: (batch, N, 2);
    headings: (batch, ticks, N) angles for the `random` action. Returns positions
    (batch, ticks + 1, N, 2), frame 0 being ``initial``. The number of ticks is
    ``headings.shape[1]``; ``config.ticks`` and ``config.agents`` are not consulted.
    On a periodic arena (``config.boundary``) the start is first wrapped onto the torus.
    """
    if config.walls != "slide":  # the paper's kernels keep the paper's walls
        raise InputError("the paper grammar's walls slide: reflecting walls need the extended one")
    leaves = _check_leaves(leaves, 2)
    batch = leaves.shape[0]
    initial = _check_float("initial", initial, (batch, None, 2), f"(batch={batch}, N, 2)")
    agents = initial.shape[1]
    headings = _check_float(
        "headings", headings, (batch, None, agents), f"(batch={batch}, ticks, N={agents})"
    )
    headings = _wrap_headings(headings)
    initial = np.ascontiguousarray(wrap_positions(initial, config))
    ticks = headings.shape[1]
    out = np.empty((batch, ticks + 1, agents, 2), dtype=np.float64)
    if batch == 0:
        return out
    torus = config.boundary != "walls"
    run = kernels.simulate_batch_periodic if torus else kernels.simulate_batch
    big = True if kernels.needs_grid(agents, torus) else None  # compiled only when used
    run(leaves, initial, headings, _kernel_params(config), out, big)
    return out


def simulate_trees(
    trees: Sequence[Tree | Sequence[int]],
    initial: np.ndarray | Sequence[np.ndarray],
    seeds: Sequence[Seed],
    config: SimConfig,
) -> np.ndarray:
    """One (tree, initial (N, 2), seed) triple per row; ``config.ticks`` ticks; headings
    for `random` drawn from each seed with ``draw_headings``. Returns (batch, T + 1, N, 2).
    """
    trees = [t if isinstance(t, Tree) else Tree(tuple(t)) for t in trees]
    seeds = list(seeds)
    try:
        initial = np.asarray(initial, dtype=np.float64)
    except ValueError:
        raise InputError("initial positions of all rows must share one shape (N, 2)") from None
    if initial.ndim != 3 or initial.shape[2] != 2:
        raise InputError(f"initial must be (batch, N, 2) or a list of (N, 2), got {initial.shape}")
    if not (len(trees) == len(seeds) == initial.shape[0]):
        raise InputError(
            f"need one tree, one initial state and one seed per row, got {len(trees)} trees, "
            f"{initial.shape[0]} initial states and {len(seeds)} seeds"
        )
    agents = initial.shape[1]
    headings = np.empty((len(trees), config.ticks, agents), dtype=np.float64)
    for row, seed in enumerate(seeds):
        headings[row] = draw_headings(seed, config.ticks, agents)
    return simulate(encode_batch(trees), initial, headings, config)


def desired_vectors(
    leaves_row: np.ndarray, positions: np.ndarray, headings_row: np.ndarray, config: SimConfig
) -> tuple[np.ndarray, np.ndarray]:
    """One tick of one tree on every agent: (vectors (N, 2), success (N,) bool).

    The vectors are the sums of the executed leaves' vectors, before normalisation; the
    computation is the simulator's own kernel (``kernels.desired_into``).
    """
    leaves_row = _check_leaves(leaves_row, 1)
    positions = _check_float("positions", positions, (None, 2), "(N, 2)")
    agents = positions.shape[0]
    headings_row = _check_float("headings_row", headings_row, (agents,), f"(N={agents},)")
    headings_row = _wrap_headings(headings_row)
    counts = np.zeros(kernels.N_ACTIONS, dtype=np.int64)
    success = kernels.tree_counts(leaves_row, counts)
    cos_h = np.empty(agents)
    sin_h = np.empty(agents)
    kernels.heading_units(headings_row, cos_h, sin_h)
    work = np.empty((kernels.WORK_ROWS, agents))
    vectors = np.empty((agents, 2))
    d_sense = float(config.sensing_distance)
    perception = float(config.perception_range)
    d_sense2 = d_sense * d_sense
    perc2 = perception * perception
    positions = np.ascontiguousarray(wrap_positions(positions, config))
    kernels.desired_into(
        counts, positions, cos_h, sin_h, d_sense2, perc2, work, vectors, config.period
    )
    return vectors, np.full(agents, bool(success))
