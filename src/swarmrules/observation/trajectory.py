"""Trajectories (SPEC §6): positions over time, and the pure operations on them.

A ``Trajectory`` holds ``positions`` shaped (frames, agents, 2) in metres, in the model's
frame: origin at the south-west corner of the arena, x east, y north. Missing detections
are NaN (both coordinates of a position are missing together; see ``clean``). The array is
stored as a read-only float64 copy, so a trajectory never changes after it is made; use
``dataclasses.replace`` to derive a new one (it is validated again).

Operations:

- ``clean``: makes a trajectory complete (no NaN). Agents never detected are dropped;
  agents detected in fewer than ``min_presence`` of the frames are dropped; the remaining
  gaps are filled, interior gaps by linear interpolation in time between the detections on
  either side, leading and trailing gaps by holding the first/last detection. A position
  with only one of x, y missing counts as missing. Each step taken is reported by one
  warning string, and recorded under ``meta["clean"]``.
- ``resample``: a trajectory sampled faster than the model's tick is put onto the ticks
  t = 0, tick, 2 tick, ... <= duration by linear interpolation in time; frames that fall on
  a tick (within 1e-9 of a frame) are copied exactly, so a tick that is a multiple of dt
  picks every k-th frame. NaN propagates (clean first).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from swarmrules.errors import InputError

__all__ = ["Trajectory", "clean", "resample", "MAX_ARENA", "MAX_SCALE"]

MAX_ARENA = 1e9  # in the file's length unit (mm, px, ...); the model rescales it
MAX_SCALE = 1e9  # pixels per metre (1 nm per pixel)
_REL_TOL = 1e-9


def _real(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputError(f"{what} must be a number, got {value!r}")
    return float(value)


def _fmt(value: float) -> str:
    return f"{value:g}"


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def _check_headings(headings, shape: tuple[int, int]) -> np.ndarray:
    """(frames, agents) float64 read-only copy of headings, checked."""
    try:
        head = np.array(headings, dtype=np.float64, copy=True)
    except (TypeError, ValueError) as exc:
        raise InputError("headings must be an array of numbers (radians)") from exc
    if head.shape != tuple(shape):
        raise InputError(f"headings must have shape {tuple(shape)}, got {head.shape}")
    if np.isinf(head).any():
        raise InputError("headings must be finite radians or NaN (unknown)")
    head.setflags(write=False)
    return head


@dataclass(frozen=True)
class Trajectory:
    """Positions of a swarm over time (SPEC §6).

    positions: (frames, agents, 2) float64, metres; NaN marks a missing detection.
    dt: seconds between frames. arena: (width, height) in metres, origin south-west,
    north is +y. tree/seed: the true tree text and seed when the trajectory was
    simulated. scale: pixels per metre when the data came from pixels. meta: free-form,
    JSON-able provenance. world: the world settings of a simulation (``tick``, ``speed``,
    ``radius``, ``sensing``, ``boundary``; see ``swarmrules.world``), None when unknown.
    headings: optional (frames, agents) float64 radians, the way each agent faces
    (counter-clockwise from +x, the model's frame), NaN where unknown; tracked videos of
    elongated animals carry it.
    """

    positions: np.ndarray
    dt: float
    arena: tuple[float, float]
    tree: str | None = None
    seed: int | None = None
    scale: float | None = None
    meta: dict = field(default_factory=dict)
    world: dict | None = None  # world settings a simulation fixed (tick, speed, radius, ...)
    headings: np.ndarray | None = None

    def __post_init__(self) -> None:
        pos = self.positions
        if not isinstance(pos, np.ndarray):
            try:
                pos = np.asarray(pos)
            except (TypeError, ValueError) as exc:
                raise InputError("positions must be an array of numbers") from exc
        if pos.dtype.kind not in "iuf":
            if pos.dtype.kind != "O":
                raise InputError(f"positions must be numbers, got an array of {pos.dtype}")
            try:
                pos = pos.astype(np.float64)
            except (TypeError, ValueError) as exc:
                raise InputError("positions must be numbers") from exc
        if pos.ndim != 3 or pos.shape[2] != 2:
            raise InputError(
                f"positions must have shape (frames, agents, 2), got {tuple(pos.shape)}"
            )
        if pos.shape[0] < 2:
            raise InputError(f"a trajectory needs at least 2 frames, got {pos.shape[0]}")
        if pos.shape[1] < 1:
            raise InputError("a trajectory needs at least 1 agent, got 0")
        pos = np.array(pos, dtype=np.float64, copy=True)
        if np.isinf(pos).any():
            raise InputError("positions must be finite numbers or NaN (missing), found infinity")
        pos.setflags(write=False)
        object.__setattr__(self, "positions", pos)

        dt = _real(self.dt, "dt")
        if not (math.isfinite(dt) and dt > 0):
            raise InputError(f"dt must be a positive finite number of seconds, got {self.dt}")
        object.__setattr__(self, "dt", dt)

        object.__setattr__(self, "arena", check_arena(self.arena))

        if self.tree is not None and not isinstance(self.tree, str):
            raise InputError(f"tree must be text, got {type(self.tree).__name__}")
        if self.seed is not None:
            if isinstance(self.seed, bool) or not isinstance(self.seed, numbers.Integral):
                raise InputError(f"seed must be a whole number, got {self.seed!r}")
            seed = int(self.seed)
            if not 0 <= seed <= 2**63 - 1:
                raise InputError(f"seed must be in [0, 2**63 - 1], got {seed}")
            object.__setattr__(self, "seed", seed)
        if self.scale is not None:
            object.__setattr__(self, "scale", check_scale(self.scale))
        if not isinstance(self.meta, dict):
            raise InputError(f"meta must be a dict, got {type(self.meta).__name__}")
        if self.world is not None and not isinstance(self.world, dict):
            raise InputError(f"world must be a dict, got {type(self.world).__name__}")
        if self.headings is not None:
            object.__setattr__(self, "headings", _check_headings(self.headings, pos.shape[:2]))

    @property
    def frames(self) -> int:
        return int(self.positions.shape[0])

    @property
    def agents(self) -> int:
        return int(self.positions.shape[1])

    @property
    def duration(self) -> float:
        """Seconds from the first frame to the last: (frames - 1) * dt."""
        return (self.frames - 1) * self.dt

    @property
    def times(self) -> np.ndarray:
        """The time of each frame in seconds: 0, dt, 2 dt, ..."""
        return np.arange(self.frames) * self.dt

    @property
    def has_missing(self) -> bool:
        """True when some position is NaN (run ``clean`` first)."""
        return bool(np.isnan(self.positions).any())

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Trajectory):
            return NotImplemented
        return (
            np.array_equal(self.positions, other.positions, equal_nan=True)
            and self.dt == other.dt
            and self.arena == other.arena
            and self.tree == other.tree
            and self.seed == other.seed
            and self.scale == other.scale
            and self.meta == other.meta
            and self.world == other.world
        )

    def __repr__(self) -> str:
        parts = [
            f"frames={self.frames}",
            f"agents={self.agents}",
            f"dt={self.dt!r}",
            f"arena={self.arena!r}",
        ]
        for name in ("tree", "seed", "scale"):
            value = getattr(self, name)
            if value is not None:
                parts.append(f"{name}={value!r}")
        return f"Trajectory({', '.join(parts)})"


def check_arena(arena: Any) -> tuple[float, float]:
    """Validate (width, height) in metres; a single number means a square arena."""
    if isinstance(arena, numbers.Real) and not isinstance(arena, bool):
        arena = (arena, arena)
    try:
        values = tuple(arena)
    except TypeError:
        raise InputError(f"arena must be (width, height) in metres, got {arena!r}") from None
    if len(values) != 2:
        raise InputError(f"arena must be (width, height) in metres, got {arena!r}")
    w = _real(values[0], "arena width")
    h = _real(values[1], "arena height")
    for name, v in (("width", w), ("height", h)):
        if not (math.isfinite(v) and 0 < v <= MAX_ARENA):
            raise InputError(
                f"arena {name} must be a positive number up to {MAX_ARENA:g}, got {v:g}"
            )
    return (w, h)


def check_scale(scale: Any) -> float:
    """Validate a scale in pixels per metre."""
    s = _real(scale, "scale")
    if not (math.isfinite(s) and 0 < s <= MAX_SCALE):
        raise InputError(
            f"scale must be a positive number of pixels per metre up to {MAX_SCALE:g}, got {s:g}"
        )
    return s


def _runs(missing: np.ndarray) -> np.ndarray:
    """Lengths of the runs of True in a 1-D boolean array."""
    padded = np.concatenate(([False], missing, [False])).astype(np.int8)
    edges = np.diff(padded)
    return np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)


def clean(traj: Trajectory, *, min_presence: float = 0.5) -> tuple[Trajectory, list[str]]:
    """Drop agents never (or too rarely) detected and fill the remaining gaps.

    Returns the complete trajectory and a list of warnings, one per step taken (empty, and
    the same object returned, when nothing was missing).
    """
    mp = _real(min_presence, "min_presence")
    if not 0 <= mp <= 1:
        raise InputError(f"min_presence must be in [0, 1], got {min_presence}")
    pos = traj.positions
    missing = np.isnan(pos).any(axis=2)  # (frames, agents)
    if not missing.any():
        return traj, []

    frames, agents = missing.shape
    found = frames - missing.sum(axis=0)
    never = found == 0
    rare = ~never & (found < mp * frames)
    keep = ~never & ~rare
    pct = f"{mp * 100:g}%"
    if not keep.any():
        if never.all():
            raise InputError(f"no agent is ever detected (all {_plural(agents, 'agent')} missing)")
        raise InputError(f"no agent is present in at least {pct} of frames")

    warnings: list[str] = []
    if never.any():
        warnings.append(f"dropped {int(never.sum())} of {agents} agents never detected")
    if rare.any():
        warnings.append(
            f"dropped {int(rare.sum())} of {agents} agents present in fewer than {pct} of frames"
        )

    kept = np.flatnonzero(keep)
    out = np.array(pos[:, kept, :])
    head = None if traj.headings is None else traj.headings[:, kept]
    miss = missing[:, kept]
    frame_idx = np.arange(frames)
    filled = 0
    filled_agents = 0
    longest = 0
    for j in range(kept.size):
        m = miss[:, j]
        if not m.any():
            continue
        ok = ~m
        for c in range(2):
            # np.interp holds the end values outside the detections: leading/trailing gaps.
            out[m, j, c] = np.interp(frame_idx[m], frame_idx[ok], out[ok, j, c])
        filled += int(m.sum())
        filled_agents += 1
        longest = max(longest, int(_runs(m).max()))
    if filled:
        warnings.append(
            f"filled {_plural(filled, 'missing position')} in {_plural(filled_agents, 'agent')}"
            f" (longest gap {_plural(longest, 'frame')})"
        )

    meta = dict(traj.meta)
    ids = meta.get("ids")
    if isinstance(ids, list) and len(ids) == agents:
        meta["ids"] = [ids[i] for i in kept]
    meta["clean"] = {
        "min_presence": mp,
        "dropped_agents": [int(i) for i in np.flatnonzero(~keep)],
        "filled_positions": filled,
        "longest_gap": longest,
    }
    return dataclasses.replace(traj, positions=out, meta=meta, headings=head), warnings


def resample(traj: Trajectory, tick: float) -> Trajectory:
    """Sample ``traj`` at t = 0, tick, 2 tick, ... <= duration (linear in time)."""
    tk = _real(tick, "tick")
    if not (math.isfinite(tk) and tk > 0):
        raise InputError(f"tick must be a positive finite number of seconds, got {tick}")
    dt = traj.dt
    if abs(dt - tk) <= _REL_TOL * tk:
        return traj
    if dt > tk:
        raise InputError(
            f"the trajectory has one frame every {_fmt(dt)} s, slower than the model tick of"
            f" {_fmt(tk)} s; use a tick of at least {_fmt(dt)} s (a multiple of {_fmt(dt)} s"
            " keeps the observed frames exactly)"
        )
    n_ticks = math.floor(traj.duration / tk + _REL_TOL) + 1
    if n_ticks < 2:
        raise InputError(
            f"the trajectory lasts {_fmt(traj.duration)} s, less than one model tick of"
            f" {_fmt(tk)} s; a trajectory needs at least 2 ticks"
        )
    where = np.arange(n_ticks) * (tk / dt)  # fractional frame index of each tick
    nearest = np.rint(where)
    exact = np.abs(where - nearest) <= _REL_TOL * np.maximum(1.0, where)
    lo = np.where(exact, nearest, np.floor(where)).astype(np.intp)
    lo = np.minimum(lo, traj.frames - 1)
    hi = np.minimum(lo + 1, traj.frames - 1)
    w = np.where(exact, 0.0, where - lo)[:, None, None]
    pos = traj.positions
    out = np.array(pos[lo])
    inexact = ~exact
    if inexact.any():
        out[inexact] = (1.0 - w[inexact]) * pos[lo[inexact]] + w[inexact] * pos[hi[inexact]]
    meta = dict(traj.meta)
    meta["resampled_from_dt"] = dt
    head = None
    if traj.headings is not None:  # angles: interpolate the unit vector, not the angle
        c, s = np.cos(traj.headings), np.sin(traj.headings)
        wh = w[..., 0]
        head = np.arctan2((1.0 - wh) * s[lo] + wh * s[hi], (1.0 - wh) * c[lo] + wh * c[hi])
    return dataclasses.replace(traj, positions=out, dt=tk, meta=meta, headings=head)
