"""Positions on a periodic arena (a torus): wrapping onto it and unwrapping in time.

Pure numpy, shared by the simulator (starts wrapped onto the torus) and extraction
(observations unwrapped before gaps are interpolated and ticks resampled, wrapped
again after). ``period`` is (W, H), as ``SimConfig.period`` gives it.
"""

from __future__ import annotations

import numpy as np

__all__ = ["unwrap", "wrap"]


def wrap(positions: np.ndarray, period: tuple[float, float]) -> np.ndarray:
    """Positions (..., 2) onto [0, W) x [0, H) (never W itself, never -0.0)."""
    size = np.asarray(period, dtype=np.float64)
    wrapped = np.mod(positions, size)
    return np.where(wrapped >= size, 0.0, wrapped) + 0.0


def unwrap(positions: np.ndarray, period: tuple[float, float]) -> np.ndarray:
    """Positions (frames, agents, 2) made continuous in time: every step between an
    agent's consecutive detections is replaced by its minimum image (NaN, a missing
    detection, stays NaN and is skipped over), so wrap-around jumps disappear and linear
    interpolation between frames follows the short way round."""
    pos = np.asarray(positions, dtype=np.float64)
    size = np.asarray(period, dtype=np.float64)
    out = pos.copy()
    last_raw = pos[0].copy()
    last_out = pos[0].copy()
    for t in range(1, len(pos)):
        step = pos[t] - last_raw
        step -= size * np.round(step / size)
        seen = ~np.isnan(pos[t])
        fresh = np.isnan(last_raw)  # no detection yet: start from this one as it is
        out[t] = np.where(fresh, pos[t], last_out + step)
        last_raw = np.where(seen, pos[t], last_raw)
        last_out = np.where(seen, out[t], last_out)
    return out
