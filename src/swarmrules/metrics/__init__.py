"""Swarm metrics (SPEC §3): nine channels per frame, batched, compiled with numba."""

from swarmrules.metrics.metrics import CHANNELS, N_CHANNELS, compute_metrics

__all__ = ["CHANNELS", "N_CHANNELS", "compute_metrics"]
