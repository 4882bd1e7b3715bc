"""Min-max normalised Euclidean distance between metric time series (SPEC §4)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Normaliser", "fitness"]

_FLAT = 1e-12  # a channel whose range is below this keeps scale 1


@dataclass(frozen=True)
class Normaliser:
    """Per-channel lo and scale, fixed once from the first generation of a run."""

    lo: np.ndarray  # (channels,)
    scale: np.ndarray  # (channels,)

    @classmethod
    def fit(cls, metrics: np.ndarray) -> Normaliser:
        """lo/hi over all frames of all candidates: metrics (batch, frames, channels)."""
        flat = metrics.reshape(-1, metrics.shape[-1])
        lo, hi = flat.min(axis=0), flat.max(axis=0)
        span = hi - lo
        return cls(lo=lo, scale=np.where(span < _FLAT, 1.0, span))

    def apply(self, metrics: np.ndarray) -> np.ndarray:
        return (metrics - self.lo) / self.scale

    def to_dict(self) -> dict:
        return {"lo": self.lo.tolist(), "scale": self.scale.tolist()}


def fitness(observed: np.ndarray, candidates: np.ndarray, norm: Normaliser) -> np.ndarray:
    """sqrt(Σ_c Σ_t (Ô_ct − Â_ct)²), lower is better.

    observed: (frames, channels); candidates: (batch, frames, channels) -> (batch,)
    """
    diff = norm.apply(candidates) - norm.apply(observed)[None]
    return np.sqrt(np.einsum("btc,btc->b", diff, diff))
