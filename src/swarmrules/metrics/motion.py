"""Motion channels beyond the paper's nine (issue 12; docs/model.md, "Motion channels"):
polarisation, milling, mean speed and heading persistence, from the steps between frames,
and the configurable channel set.

Each agent's step at frame t is its displacement from frame t - 1 (the minimum image on a
torus); its direction u is the unit step, or none (0) when the step is shorter than
``STILL``. Frame 0 has no step: every motion channel is 0 there (1 also for persistence,
which needs two steps).
"""

from __future__ import annotations

import numpy as np

from swarmrules.errors import InputError
from swarmrules.metrics.metrics import CHANNELS, compute_metrics

__all__ = ["MOTION_CHANNELS", "ALL_CHANNELS", "motion_metrics", "measure", "check_channels"]

MOTION_CHANNELS: tuple[str, ...] = ("polarisation", "milling", "mean_speed", "persistence")
ALL_CHANNELS: tuple[str, ...] = CHANNELS + MOTION_CHANNELS
STILL = 1e-6  # a step shorter than this (model units) has no direction


def _image(d: np.ndarray, period) -> np.ndarray:
    if period is None:
        return d
    size = np.asarray(period, dtype=float)
    return d - size * np.round(d / size)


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
    pos = np.asarray(positions, dtype=float)
    single = pos.ndim == 3
    if single:
        pos = pos[None]
    batch, frames = pos.shape[:2]
    out = np.zeros((batch, frames, 4))
    if frames < 2:
        return out[0] if single else out
    step = _image(pos[:, 1:] - pos[:, :-1], period)
    length = np.sqrt((step**2).sum(-1))
    moving = length > STILL
    u = np.where(moving[..., None], step / np.where(moving, length, 1.0)[..., None], 0.0)
    out[:, 1:, 0] = np.sqrt((u.mean(axis=2) ** 2).sum(-1))
    offset = _image(pos[:, 1:] - _centre(pos[:, 1:], period)[:, :, None], period)
    radius = np.sqrt((offset**2).sum(-1))
    away = radius > STILL
    r = np.where(away[..., None], offset / np.where(away, radius, 1.0)[..., None], 0.0)
    out[:, 1:, 1] = np.abs((r[..., 0] * u[..., 1] - r[..., 1] * u[..., 0]).mean(axis=2))
    out[:, 1:, 2] = length.mean(axis=2)
    out[:, 2:, 3] = (u[:, 1:] * u[:, :-1]).sum(-1).mean(axis=2)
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
