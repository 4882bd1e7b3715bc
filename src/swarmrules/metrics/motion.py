"""Motion channels beyond the paper's nine (issue 12; docs/model.md, "Motion channels"):
polarisation, milling, mean speed and heading persistence, from the steps between frames,
and the configurable channel set.

Each agent's step at frame t is its displacement from frame t - 1 (the minimum image on a
torus); its direction u is the unit step, or none (0) when the step is shorter than
``STILL``. Frame 0 has no step: every motion channel is 0 there (1 also for persistence,
which needs two steps).

The channels are computed by a numba kernel that repeats the arithmetic of the numpy
expressions it replaced (docs/model.md, "Speed without changing a bit") operation for
operation: a mean over the agents of a per-agent value is numpy's pairwise sum
(``_pairwise``) divided by N, a mean of the 2-vectors u is their running sum, as numpy
reduces an axis that is not the last. ``tests/metrics/test_metrics_motion.py`` checks
it bit for bit against those expressions.
"""

from __future__ import annotations

import numba
import numpy as np

from swarmrules.errors import InputError
from swarmrules.metrics.metrics import CHANNELS, compute_metrics

__all__ = ["MOTION_CHANNELS", "ALL_CHANNELS", "motion_metrics", "measure", "check_channels"]

MOTION_CHANNELS: tuple[str, ...] = ("polarisation", "milling", "mean_speed", "persistence")
ALL_CHANNELS: tuple[str, ...] = CHANNELS + MOTION_CHANNELS
STILL = 1e-6  # a step shorter than this (model units) has no direction


_jit = numba.njit(cache=True, error_model="numpy", _nrt=False)
_BLOCK = 128  # numpy's PW_BLOCKSIZE


@_jit
def _block(a, lo, n):
    """numpy's ``pairwise_sum`` of a[lo : lo + n], n <= 128: eight running sums."""
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[lo + i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    while i < n - n % 8:
        k = lo + i
        r0 += a[k]
        r1 += a[k + 1]
        r2 += a[k + 2]
        r3 += a[k + 3]
        r4 += a[k + 4]
        r5 += a[k + 5]
        r6 += a[k + 6]
        r7 += a[k + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    for k in range(lo + i, lo + n):
        res += a[k]
    return res


@_jit
def _pairwise(a, n, stack, left):
    """numpy's pairwise sum of a[:n]: blocks of up to 128 (``_block``), above that the
    sum of the two halves (the first a multiple of 8), the left one first. Without
    recursion (numba's cache cannot reload a recursive function): stack (3, D) int64
    holds each pending half's start, length and whether its left half is done, left
    (D,) that left half's sum; D = 64 is deeper than any array."""
    depth = 0
    stack[0, 0] = 0
    stack[1, 0] = n
    stack[2, 0] = 0
    while True:
        lo = stack[0, depth]
        m = stack[1, depth]
        if m > _BLOCK:  # descend into the left half
            half = m // 2 - (m // 2) % 8
            depth += 1
            stack[0, depth] = lo
            stack[1, depth] = half
            stack[2, depth] = 0
            continue
        value = _block(a, lo, m)
        while True:  # hand the value up until a right half is still to be summed
            depth -= 1
            if depth < 0:
                return value
            if stack[2, depth] == 0:
                left[depth] = value
                stack[2, depth] = 1
                half = stack[1, depth] // 2 - (stack[1, depth] // 2) % 8
                stack[0, depth + 1] = stack[0, depth] + half
                stack[1, depth + 1] = stack[1, depth] - half
                stack[2, depth + 1] = 0
                depth += 1
                break
            value = left[depth] + value


@_jit
def _mean(a, n, stack, left):
    """numpy's ``a[:n].mean()`` of a contiguous row (its sum starts from 0)."""
    return (0.0 + _pairwise(a, n, stack, left)) / n


@_jit
def _image(d, period, axis):
    """numpy's ``d - size * np.round(d / size)`` on a torus (size = period[axis]); d
    itself with walls."""
    if period is None:
        return d
    return d - period[axis] * np.rint(d / period[axis])


@_jit
def _unit_step(pos, b, f, j, period, ux, uy, length):
    """Agent j's step into frame f: its length and unit vector into the rows (0: still)."""
    sx = _image(pos[b, f, j, 0] - pos[b, f - 1, j, 0], period, 0)
    sy = _image(pos[b, f, j, 1] - pos[b, f - 1, j, 1], period, 1)
    length[j] = np.sqrt((0.0 + sx * sx) + sy * sy)
    moving = length[j] > STILL
    ux[j] = sx / length[j] if moving else 0.0
    uy[j] = sy / length[j] if moving else 0.0


@_jit
def _motion_frames(pos, centre, b, period, ux, uy, px, py, length, rows, stack, left, out):
    """The four channels of trajectory b, frames 1 onward, into out (frames, 4); centre
    (batch, frames - 1, 2) the centres of mass on a torus (None: walls); ux, uy
    (N,) this frame's unit steps, px, py the last frame's, length and rows (N,) scratch,
    stack and left ``_pairwise``'s."""
    n = pos.shape[2]
    for f in range(1, pos.shape[1]):
        mx = 0.0
        my = 0.0
        for j in range(n):
            _unit_step(pos, b, f, j, period, ux, uy, length)
            mx = ux[j] if j == 0 else mx + ux[j]
            my = uy[j] if j == 0 else my + uy[j]
        mx /= n
        my /= n
        out[f, 0] = np.sqrt((0.0 + mx * mx) + my * my)
        if centre is None:  # walls: the mean, summed in order as numpy sums axis -2
            cx = pos[b, f, 0, 0]
            cy = pos[b, f, 0, 1]
            for j in range(1, n):
                cx += pos[b, f, j, 0]
                cy += pos[b, f, j, 1]
            cx /= n
            cy /= n
        else:
            cx = centre[b, f - 1, 0]
            cy = centre[b, f - 1, 1]
        for j in range(n):
            ox = _image(pos[b, f, j, 0] - cx, period, 0)
            oy = _image(pos[b, f, j, 1] - cy, period, 1)
            radius = np.sqrt((0.0 + ox * ox) + oy * oy)
            away = radius > STILL
            rx = ox / radius if away else 0.0
            ry = oy / radius if away else 0.0
            rows[j] = rx * uy[j] - ry * ux[j]
        out[f, 1] = abs(_mean(rows, n, stack, left))
        out[f, 2] = _mean(length, n, stack, left)
        if f >= 2:
            for j in range(n):
                rows[j] = (0.0 + ux[j] * px[j]) + uy[j] * py[j]
            out[f, 3] = _mean(rows, n, stack, left)
        for j in range(n):
            px[j] = ux[j]
            py[j] = uy[j]


@numba.njit(cache=True, error_model="numpy", parallel=True)
def _motion_batch(pos, centre, period, out):
    n = pos.shape[2]
    for b in numba.prange(pos.shape[0]):
        scratch = np.zeros((6, n))
        ux, uy, px, py, length, rows = scratch
        stack = np.zeros((3, 64), dtype=np.int64)
        left = np.zeros(64)
        _motion_frames(pos, centre, b, period, ux, uy, px, py, length, rows, stack, left, out[b])


def _centre(pos: np.ndarray, period) -> np.ndarray:
    """(..., 2) centre of mass of pos (..., N, 2): the mean, or on a torus the circular
    mean of each axis."""
    if period is None:
        return pos.mean(axis=-2)
    size = np.asarray(period, dtype=float)
    angle = pos * (2 * np.pi / size)
    mean = np.arctan2(np.sin(angle).mean(axis=-2), np.cos(angle).mean(axis=-2))
    return np.mod(mean * size / (2 * np.pi), size)


def motion_metrics(positions: np.ndarray, period=None) -> np.ndarray:
    """The four motion channels: (batch, frames, agents, 2) -> (batch, frames, 4) (or one
    trajectory (frames, agents, 2) -> (frames, 4)).

    polarisation |mean_i u_i|; milling |mean_i r^_i x u_i| with r^ the unit offset from
    the centre of mass; mean speed mean_i |step_i| (per frame); persistence
    mean_i u_i(t) . u_i(t - 1)."""
    pos = np.ascontiguousarray(positions, dtype=np.float64)
    single = pos.ndim == 3
    if single:
        pos = pos[None]
    batch, frames = pos.shape[:2]
    out = np.zeros((batch, frames, 4))
    if frames >= 2 and pos.shape[2] > 0:
        if period is None:
            _motion_batch(pos, None, None, out)
        else:  # the circular mean by numpy (its sin, cos and arctan2 are numpy's own)
            centre = np.ascontiguousarray(_centre(pos[:, 1:], period))
            _motion_batch(pos, centre, (float(period[0]), float(period[1])), out)
    return out[0] if single else out


def check_channels(names) -> tuple[str, ...]:
    """The channel names, checked; ``None`` or ``"all"`` gives every channel, ``"paper"``
    the nine."""
    if names is None or names == "all":
        return ALL_CHANNELS
    if names == "paper":
        return CHANNELS
    if isinstance(names, str):
        names = [w for w in names.replace(",", " ").split() if w]
    names = tuple(str(n).strip().lower() for n in names)
    bad = [n for n in names if n not in ALL_CHANNELS]
    if bad or not names or len(set(names)) != len(names):
        raise InputError(
            "channels must be distinct names among " + ", ".join(ALL_CHANNELS)
            + (f" (unknown: {', '.join(bad[:3])})" if bad else "")
        )  # fmt: skip
    return names


def measure(
    positions: np.ndarray,
    channels=CHANNELS,
    *,
    sensing_distance: float = 1.0,
    period=None,
) -> np.ndarray:
    """The chosen channels, in their order, at every frame: (..., frames, channels)."""
    channels = check_channels(channels)
    parts = []
    if any(c in CHANNELS for c in channels):
        parts.append(compute_metrics(positions, sensing_distance=sensing_distance, period=period))
    else:
        parts.append(np.zeros(np.shape(positions)[:-2] + (len(CHANNELS),)))
    if any(c in MOTION_CHANNELS for c in channels):
        parts.append(motion_metrics(positions, period))
    else:
        parts.append(np.zeros(np.shape(positions)[:-2] + (len(MOTION_CHANNELS),)))
    every = np.concatenate(parts, axis=-1)
    return every[..., [ALL_CHANNELS.index(c) for c in channels]]
