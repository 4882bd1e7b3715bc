"""Python API of the swarm metrics (SPEC §3): validation, then the numba kernels."""

from __future__ import annotations

import math

import numpy as np

from swarmrules.errors import InputError
from swarmrules.metrics.kernels import (
    MAX_AGENTS,
    N_CHANNELS,
    PAIRS_MIN,
    batch_metrics,
    batch_metrics_periodic,
)

__all__ = ["CHANNELS", "MAX_COORDINATE", "N_CHANNELS", "compute_metrics"]

# |coordinate| bound: squared differences of coordinates this size still fit in float64.
MAX_COORDINATE = 1e150

CHANNELS: tuple[str, ...] = (
    "com_x",
    "com_y",
    "max_shift",
    "mode_index",
    "longest_path",
    "max_radius",
    "local_density",
    "nn_distance",
    "beta_index",
)
assert len(CHANNELS) == N_CHANNELS


def _positive(name: str, value: float, *, allow_zero: bool) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise InputError(f"{name} must be a finite number {bound}, got {value!r}")
    return v


def _as_positions(positions: object) -> np.ndarray:
    try:
        arr = np.asarray(positions)
    except (TypeError, ValueError) as exc:
        raise InputError(f"positions must be an array of numbers: {exc}") from None
    if arr.dtype.kind not in "biuf":
        raise InputError(f"positions must be real numbers, got dtype {arr.dtype}")
    if arr.ndim not in (3, 4) or arr.shape[-1] != 2:
        raise InputError(
            "positions must be shaped (frames, agents, 2) or (batch, frames, agents, 2), "
            f"got shape {arr.shape}"
        )
    if arr.shape[-3] < 1:
        raise InputError("positions need at least one frame")
    agents = arr.shape[-2]
    if agents < 1:
        raise InputError("positions need at least one agent")
    if agents > MAX_AGENTS:
        raise InputError(f"at most {MAX_AGENTS} agents can be measured, got {agents}")
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    if not arr.flags.writeable:
        arr = arr.copy()  # a read-only array is another numba type: one compilation only
    # min / max propagate NaN, so one test catches NaN, inf and absurd magnitudes (whose
    # squares would overflow) without a temporary array.
    if arr.size and not (arr.min() >= -MAX_COORDINATE and arr.max() <= MAX_COORDINATE):
        bad = ~np.isfinite(arr)
        what, hint = "NaN or infinite", " (fill or drop missing agents before measuring)"
        if not bad.any():
            bad = np.abs(arr) > MAX_COORDINATE
            what, hint = f"larger than {MAX_COORDINATE:g} in magnitude", ""
        where = np.argwhere(bad)
        names = ("trajectory", "frame", "agent")[4 - arr.ndim :]
        first = ", ".join(f"{k} {int(i)}" for k, i in zip(names, where[0][:-1], strict=True))
        raise InputError(
            f"positions must be finite numbers: {len(where)} value(s) {what}, the first at "
            f"{first}{hint}"
        )
    return arr


def _period(period: object) -> tuple[float, float] | None:
    if period is None:
        return None
    try:
        w, h = (float(v) for v in period)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise InputError(f"period must be None or (width, height), got {period!r}") from None
    return _positive("period width", w, allow_zero=False), _positive(
        "period height", h, allow_zero=False
    )


def compute_metrics(
    positions: np.ndarray,
    *,
    sensing_distance: float = 1.0,
    mode_window: float = 0.1,
    period: tuple[float, float] | None = None,
) -> np.ndarray:
    """The nine metric channels (``CHANNELS``) at every frame.

    positions: (batch, frames, agents, 2) -> (batch, frames, 9), or a single trajectory
    (frames, agents, 2) -> (frames, 9); metres, float64 out.
    sensing_distance: centre distance (inclusive) for ``local_density``.
    mode_window: the open window half-width used to find the mode of each axis.
    period: None for walls (the plane); (W, H) for a periodic arena (a torus): minimum-
    image distances, the circular centre of mass, paths unwrapped in time
    (``SimConfig.period`` gives it; docs/model.md, Periodic boundaries).
    Raises ``InputError`` for a bad shape, non-finite values or bad parameters.
    """
    sensing = _positive("sensing_distance", sensing_distance, allow_zero=True)
    window = _positive("mode_window", mode_window, allow_zero=False)
    torus = _period(period)
    arr = _as_positions(positions)
    single = arr.ndim == 3
    if single:
        arr = arr[np.newaxis]
    batch, frames = arr.shape[0], arr.shape[1]
    out = np.empty((batch, frames, N_CHANNELS), dtype=np.float64)
    by_frame = True if arr.shape[2] >= PAIRS_MIN else None  # compiled only when used
    if batch and torus is None:
        batch_metrics(arr, sensing, window, out, by_frame)
    elif batch:
        batch_metrics_periodic(arr, sensing, window, out, *torus, by_frame)
    return out[0] if single else out
