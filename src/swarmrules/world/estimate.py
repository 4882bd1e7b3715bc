"""Pure estimators of the world's values from positions (docs/model.md, "The world from
the observation"). Every function takes arrays in the observation's own units and returns
(value, confidence word, detail); nothing here reads files or knows about the CLI.

positions: (frames, agents, 2) float64, complete (no NaN), in the observation's length
unit; frames are the file's frames (``tick_frames``) or the decision ticks (the rest).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

__all__ = [
    "tick_frames",
    "step_lengths",
    "speed_per_tick",
    "closest_approach_radius",
    "wall_sides",
    "side_contacts",
    "wall_kind",
    "wrap_jumps",
    "period_from_jumps",
    "unwrap",
]

MAX_TICK_FRAMES = 200  # longest decision tick looked for, in frames
MIN_TICKS = 20  # a tick is accepted only if the observation spans at least this many
_ACTIVE = 0.1  # a frame "changes heading" when its change is >= this share of the top 1%
_LEAK_MAX = 0.1  # at most this share of active frames may lie between ticks
_RHO_MAX = 0.25  # and at most this share of the change energy (relative to uniform)
_SAMPLE_FRAMES = 400  # frames used for closest approaches (evenly spaced)
# an agent's change of step below this share of a typical step is round-off, not a turn
# (float32 coordinates up to ~10^3 steps from the origin keep it below 1e-4)
_ROUND_OFF = 1e-3


def step_lengths(positions: np.ndarray, jumps: np.ndarray | None = None) -> np.ndarray:
    """(frames - 1, agents) lengths of each agent's steps; wrap-around jumps are NaN."""
    steps = np.linalg.norm(np.diff(positions, axis=0), axis=2)
    if jumps is not None:
        steps = np.where(jumps.any(axis=2), np.nan, steps)
    return steps


def _heading_changes(positions: np.ndarray, jumps: np.ndarray | None) -> np.ndarray:
    """(frames,) how much the agents' steps change at each frame, each agent's change
    capped at one typical step so that a few collisions cannot outweigh many turns, and
    changes of round-off size set to zero (a pure drift changes nowhere)."""
    v = np.diff(positions, axis=0)
    if jumps is not None:
        v = np.where(jumps.any(axis=2, keepdims=True), np.nan, v)
    lengths = np.linalg.norm(v, axis=2)
    change = np.zeros(positions.shape[0])
    moving = lengths[lengths > 0]  # NaN compares false: jumps are left out
    if not moving.size:
        return change
    typical = np.quantile(moving, 0.9)
    dv = np.linalg.norm(np.diff(v, axis=0), axis=2) / typical  # at frames 1 .. F-2
    dv = np.where(dv < _ROUND_OFF, 0.0, np.minimum(dv, 1.0))  # NaN stays NaN
    change[1:-1] = np.nansum(dv, axis=1)
    return change


def tick_frames(
    positions: np.ndarray, jumps: np.ndarray | None = None
) -> tuple[int, int, str, str]:
    """(k, phase, confidence, detail): the agents choose a new heading every k frames, at
    frames phase, phase + k, ...; (1, 0, ...) when no longer tick is supported.

    Between decisions an agent moves in a straight line, so the change of its step
    vector is zero there (up to measurement noise) and large at the decisions. For each
    k the best phase is found; k is accepted when at most 10% of the frames that change
    heading, and at most 25% of the change energy (relative to what a uniform spread
    would put there), lie between its ticks. The largest accepted k is kept: a divisor of
    the true tick is accepted too, a multiple leaves half its changes between ticks.
    """
    change = _heading_changes(positions, jumps)
    frames = positions.shape[0]
    k_max = min(MAX_TICK_FRAMES, (frames - 1) // MIN_TICKS)
    total = change.sum()
    if not total > 0:
        return 1, 0, "none", "not observable: the agents never turn (one frame assumed)"
    top = np.sort(change)[-max(3, frames // 100) :]  # the strongest 1% (at least 3)
    active = change >= _ACTIVE * top.mean()
    n_active = int(active.sum())
    best = (1, 0, 0.0)
    for k in range(2, k_max + 1):
        energy = np.array([change[p::k].sum() for p in range(k)])
        p = int(np.argmax(energy))
        on = np.zeros(frames, dtype=bool)
        on[p::k] = True
        leak = (active & ~on).sum() / n_active
        rho = max(0.0, 1.0 - energy[p] / total) / (1.0 - 1.0 / k)
        if leak <= _LEAK_MAX and rho <= _RHO_MAX:
            best = (k, p, float(rho))
    k, p, rho = best
    if k == 1:
        if n_active < MIN_TICKS:
            return 1, 0, "low", f"headings change at only {n_active} frames"
        return 1, 0, "medium", "headings change at every frame"
    conf = "high" if rho < 0.05 and n_active >= MIN_TICKS else "medium"
    return k, p, conf, f"headings change every {k} frames ({rho:.0%} of the change between)"


def speed_per_tick(steps: np.ndarray) -> tuple[float, str, str]:
    """(step length per tick, confidence, detail) from (ticks, agents) step lengths.

    An agent moves its full step unless a wall or another agent stops it, and never
    more, so the full step is the top of the distribution: the median of the steps
    within 3% of the 99th percentile of the moving steps (robust to a few outliers).
    """
    s = steps[np.isfinite(steps)]
    if not s.size or not s.max() > 0:
        return math.nan, "none", "no agent moves"
    moving = s[s > 1e-6 * s.max()]
    top = float(np.quantile(moving, 0.99))
    near = moving[np.abs(moving - top) <= 0.03 * top]
    value = float(np.median(near))
    share = near.size / moving.size
    conf = "high" if share >= 0.1 else "medium" if share >= 0.01 else "low"
    return value, conf, f"top of {moving.size} moving steps; {share:.0%} within 3% of it"


def closest_approach_radius(
    positions: np.ndarray, period: tuple[float, float] | None = None
) -> tuple[float, str, str]:
    """(radius, confidence, detail): half the closest approach between two agents.

    Agents are discs that never overlap, so where two touch their centres are one
    diameter apart. The third-closest approach (robust to two bad detections) over up to
    400 evenly spaced ticks; confidence says how many contacts lie within 3% of it,
    counted as episodes (a pair within 3% over consecutive sampled ticks is one contact,
    so a pair drifting side by side is one piece of evidence, not one per tick). Without
    several contacts the value is only an upper bound. On a torus (``period``: (W, H))
    the distances are minimum images: two agents touch across the seam as well.

    Only the pairs within a cut-off are looked at (``_close_pairs``), frame by frame:
    the same distances and result as over all pairs, in memory of about the contacts
    (all pairs across 400 frames were 75 GiB at 10,000 agents).
    """
    frames, agents = positions.shape[:2]
    if agents < 2:
        return math.nan, "none", "one agent: no approaches"
    pick = np.unique(np.linspace(0, frames - 1, min(frames, _SAMPLE_FRAMES)).astype(int))
    sampled = positions[pick]
    (tick, key, dist), cut = _approaches(sampled, period)
    if not dist.size:
        return math.nan, "none", "agents coincide"
    m = float(np.partition(dist, min(2, dist.size - 1))[min(2, dist.size - 1)])
    if 1.03 * m > cut:  # the contacts reach past the cut-off: look again
        tick, key, dist = _close_pairs(sampled, period, 1.03 * m)
    close = dist <= 1.03 * m
    contacts, pairs = _episodes(tick[close], key[close])
    conf = "high" if contacts >= 10 else "medium" if contacts >= 3 else "low"
    detail = f"{_count(contacts, 'contact')} ({_count(pairs, 'pair')}) within 3% of the closest"
    return m / 2, conf, detail


def _approaches(sampled: np.ndarray, period) -> tuple[tuple, float]:
    """(``_close_pairs`` at a cut-off, that cut-off): one that holds at least three
    approaches (so the third closest) or every pair; from the first tick's median
    nearest-neighbour distance, doubled until it does."""
    cap = _max_distance(sampled, period)
    cut = min(_typical_spacing(sampled[0], period) or cap, cap)
    while True:
        found = _close_pairs(sampled, period, cut)
        if found[2].size >= 3 or cut >= cap:
            return found, cut
        cut = min(2.0 * cut, cap)


_PAD = 1e-9  # relative widening of the tree's search: its rounding is not numpy's


def _close_pairs(sampled: np.ndarray, period, cut: float):
    """(sampled tick, pair key i * agents + j, distance) of every pair i < j of every
    sampled tick whose distance is in (0, cut], the distance computed exactly as over
    all pairs (``_pair_distances``); a k-d tree per tick proposes the pairs."""
    agents = sampled.shape[1]
    extent = float(np.abs(sampled).max()) + (sum(period) if period is not None else 0.0)
    reach = cut * (1.0 + _PAD) + _PAD * extent
    ticks, keys, dists = [], [], []
    for k, points in enumerate(sampled):
        ij = _tree(points, period).query_pairs(reach, output_type="ndarray")
        d = _pair_distances(points, ij[:, 0], ij[:, 1], period)
        ok = (d > 0) & (d <= cut)
        ticks.append(np.full(int(ok.sum()), k))
        keys.append(ij[ok, 0].astype(np.int64) * agents + ij[ok, 1])
        dists.append(d[ok])
    return np.concatenate(ticks), np.concatenate(keys), np.concatenate(dists)


def _pair_distances(points: np.ndarray, i: np.ndarray, j: np.ndarray, period) -> np.ndarray:
    """Distances of the pairs (i, j) of one tick, with the arithmetic of the pass over
    all pairs (difference i − j, minimum image, ``np.linalg.norm``): the same bits."""
    diff = points[i] - points[j]
    if period is not None:
        diff = _min_image(diff, period)
    return np.linalg.norm(diff, axis=1)


def _tree(points: np.ndarray, period) -> cKDTree:
    """A k-d tree of one tick's points (on a torus, wrapped into [0, L) for its
    periodic distances)."""
    if period is None:
        return cKDTree(points)
    size = np.asarray(period, dtype=np.float64)
    wrapped = np.mod(points, size)
    wrapped[wrapped >= size] = 0.0  # a tiny negative rounds up to L
    return cKDTree(wrapped, boxsize=size)


def _typical_spacing(points: np.ndarray, period) -> float | None:
    """The median positive nearest-neighbour distance of one tick (None: none)."""
    near = _tree(points, period).query(points, k=2)[0][:, 1]
    near = near[near > 0]
    return float(np.median(near)) if near.size else None


def _max_distance(sampled: np.ndarray, period) -> float:
    """A distance no pair exceeds (so a cut-off there holds every pair)."""
    lo, hi = sampled.min(axis=(0, 1)), sampled.max(axis=(0, 1))
    span = float(np.hypot(*(hi - lo)))
    if period is not None:
        span = min(span, float(np.hypot(*period)) / 2.0)
    return span * (1.0 + 1e-6) + 1e-300


def _episodes(tick: np.ndarray, key: np.ndarray) -> tuple[int, int]:
    """(episodes, pairs) of the close (tick, pair) entries: an episode is a run of one
    pair over consecutive sampled ticks."""
    if not key.size:
        return 0, 0
    order = np.lexsort((tick, key))
    t, p = tick[order], key[order]
    starts = 1 + int(np.sum((p[1:] != p[:-1]) | (t[1:] != t[:-1] + 1)))
    return starts, int(np.unique(p).size)


def _count(n: int, word: str) -> str:
    return f"{n} {word}" + ("" if n == 1 else "s")


def _min_image(d: np.ndarray, period: tuple[float, float]) -> np.ndarray:
    """Offsets d (..., 2) brought into [-L/2, L/2] on each axis."""
    size = np.asarray(period, dtype=np.float64)
    return d - size * np.round(d / size)


def unwrap(positions: np.ndarray, period: tuple[float, float]) -> np.ndarray:
    """(frames, agents, 2) positions made continuous in time on a torus of ``period``:
    every step replaced by its minimum image, so wrap-around jumps disappear and step
    lengths, heading changes and ticks are measured as the agents moved (no NaN)."""
    steps = _min_image(np.diff(positions, axis=0), period)
    return np.concatenate([positions[:1], positions[:1] + np.cumsum(steps, axis=0)])


def wrap_jumps(positions: np.ndarray) -> np.ndarray:
    """(frames - 1, agents, 2) bool: steps that cross most of the data's extent on an
    axis from one edge to the other, as positions do in a periodic (wrap-around) arena.

    A step is a jump on an axis when it is longer than half the extent there and more
    than 5 typical steps, and the way round it implies (from its start to the near edge,
    and from the far edge to its end) is at most 30% of the extent: an agent that moves
    a fifth of the arena per frame leaves within 5% of one edge and lands 15% into the
    other, a tracking error between two agents anywhere does not.
    """
    d = np.diff(positions, axis=0)
    lo = positions.min(axis=(0, 1))
    hi = positions.max(axis=(0, 1))
    extent = np.maximum(hi - lo, 1e-300)
    typical = np.quantile(np.abs(d), 0.9, axis=(0, 1))
    big = (np.abs(d) > 0.5 * extent) & (np.abs(d) > 5 * typical)
    a = (positions[:-1] - lo) / extent
    b = (positions[1:] - lo) / extent
    way_round = np.where(a > b, (1 - a) + b, a + (1 - b))
    return big & (way_round <= 0.3)


def period_from_jumps(positions: np.ndarray, jumps: np.ndarray) -> list[float | None]:
    """Per axis, the arena's period from its wrap-around jumps: a jump of an agent that
    moved dx is dx - L or dx + L, and the agent's neighbouring step (not a jump) is about
    dx, so L is the median of |jump - neighbouring step|; None for an axis with none."""
    d = np.diff(positions, axis=0)
    out: list[float | None] = []
    for axis in (0, 1):
        f, a = np.nonzero(jumps[..., axis])
        if not f.size:
            out.append(None)
            continue
        prev = np.where(f > 0, f - 1, f + 1)
        prev = np.clip(prev, 0, d.shape[0] - 1)
        near = d[prev, a, axis]
        near = np.where(jumps[prev, a, axis], 0.0, near)
        out.append(float(np.median(np.abs(d[f, a, axis] - near))))
    return out


def wall_sides(x: np.ndarray, radius: float, zero: float) -> tuple[tuple[float, float], str]:
    """((low wall, high wall), how) on one axis, from its coordinates x (any shape).

    A wall the agents touched holds several of them at one radius from it, so a side
    where at least 3 positions lie within 0.1 radius of the extreme is "touched" and its
    wall is one radius beyond. An untouched side is taken at the file's own zero
    (``zero``, in these coordinates) when the data lie on one side of it within a
    quarter of their extent, as when a tracker measures from the arena's corner;
    otherwise at one radius beyond the extreme, a lower bound of the arena.
    """
    lo, hi = float(x.min()), float(x.max())
    extent = hi - lo
    out, words = [], []
    for side, extreme, sign in (("low", lo, -1.0), ("high", hi, 1.0)):
        near = int((np.abs(x - extreme) <= 0.1 * radius).sum())
        wall = extreme + sign * radius
        if near >= 3:
            words.append(f"{side} side touched")
        elif sign * (zero - extreme) >= radius and sign * (zero - extreme) <= 0.25 * extent:
            wall = zero
            words.append(f"{side} side at the file's zero")
        else:
            words.append(f"{side} side a radius beyond the data (lower bound)")
        out.append(wall)
    return (out[0], out[1]), ", ".join(words)


_AT_LINE = 1e-6  # of a full step: a clamped coordinate repeats the wall line exactly
# of a full step: a folded step's plane estimates agree within this (simulators' data
# agree to round-off; by chance, cut steps agree this well only rarely)
_FOLD = 1e-4
_SHORT = 0.98  # a step shorter than this share of a full step was cut (wall or agent)
_STUCK = 0.05  # ... and one shorter than this share is ignored


def side_contacts(x: np.ndarray, other: np.ndarray, extreme: float, sign: float, step: float):
    """How agents met one side: (positions on the side's line beyond the extreme one,
    the cut steps near it that one reflecting plane explains, all the cut steps near it,
    that plane or NaN).

    x, other: (frames, agents) coordinates across and along the side; extreme: the
    outermost x on the side; sign: +1 for the high side, -1 for the low one; step: the
    full step per frame. A clamped (sliding) agent lands on the line of its centres
    exactly, again and again. A reflected one ends its tick folded back off the plane
    c: with x1 -> x2 across and dy along, its unfolded step has full length,
    (2c - x2 - x1)^2 + dy^2 = step^2, so each cut step near the side gives
    c = (x1 + x2 + sign * sqrt(step^2 - dy^2)) / 2, and the bounces agree on one c.
    """
    ok = np.isfinite(x)
    at = int((np.abs(x[ok] - extreme) <= _AT_LINE * step).sum()) - 1
    x1, x2 = x[:-1], x[1:]
    dy = np.diff(other, axis=0)
    length = np.hypot(x2 - x1, dy)
    near = (sign * (extreme - x1) <= step) & (sign * (extreme - x2) <= step)
    # a step cut to (nearly) nothing is a jammed agent's, repeated tick after tick
    cut = near & (length < _SHORT * step) & (length > _STUCK * step) & (np.abs(dy) <= step)
    off = (np.abs(x1 - extreme) > _AT_LINE * step) & (np.abs(x2 - extreme) > _AT_LINE * step)
    cut &= np.isfinite(length) & off  # neither end clamped on the line
    plane = (x1[cut] + x2[cut] + sign * np.sqrt(step * step - dy[cut] ** 2)) / 2
    cuts = int(plane.size)
    plane = np.sort(plane[sign * (plane - extreme) >= -_FOLD * step])  # beyond the data
    if plane.size == 0:
        return max(at, 0), 0, cuts, math.nan
    # the largest group of estimates within the tolerance: steps cut by other agents
    # give estimates anywhere, the bounces all the same one
    ends = np.searchsorted(plane, plane + _FOLD * step, side="right")
    first = int(np.argmax(ends - np.arange(plane.size)))
    folds = plane[first : ends[first]]
    return max(at, 0), int(folds.size), cuts, float(np.mean(folds))


def wall_kind(slid: int, folded: int, cuts: int) -> tuple[str, str, str]:
    """(slide or reflect, confidence, how) from the contacts of all sides
    (``side_contacts``): reflect when at least 5 cut steps fold off one plane per side
    and they outnumber the clamped positions twice (steps cut by other agents, or by
    a speed that varies, agree by chance only a few at a time); otherwise slide (the
    paper's), unsure when no agent was seen at a wall."""
    words = (
        f"{folded} of {cuts} cut steps near a wall folded back off it at full length,"
        f" {slid} positions clamped on one"
    )
    if folded >= 5 and folded >= 2 * slid:
        conf = "high" if folded >= 10 and slid == 0 else "medium"
        return "reflect", conf, words
    if slid >= 2:
        return "slide", "high" if slid >= 10 and folded <= slid // 4 else "medium", words
    return "slide", "none", words + ": no agent seen at a wall (default: slide)"
