"""Infer the world of an observation (docs/model.md, "The world from the observation").

``infer_world(traj, given)`` returns the ``World`` (every value with how it was obtained
and a confidence), the observation on its decision ticks, and warnings. Values in
``given`` (flags, or the settings a swarmrules .npz stores) win over inferred ones.
Incompatible input raises ``InputError`` here, before any search starts.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from swarmrules.config import WALLS
from swarmrules.errors import InputError
from swarmrules.observation import Trajectory, clean, resample
from swarmrules.world import estimate
from swarmrules.world.record import Value, World

__all__ = ["infer_world", "check_fit", "BODY_LENGTHS_SENSING", "FIT_FACTOR"]

BODY_LENGTHS_SENSING = 1.0  # default sensing, edge to edge, in body lengths (paper: 0.5 m)
FIT_FACTOR = 0.7  # agents' squares (2r)^2 may cover at most this share of the arena
_FAST_SHARE = 0.01  # warn when more than this share of steps exceed the speed by 10%


def _given(given: dict, name: str) -> tuple[Any, str] | None:
    """(value, how) of a given value, or None."""
    item = given.get(name)
    if item is None or item[0] is None:
        return None
    return item


def _time_unit(traj: Trajectory) -> tuple[str, Value, list[str]]:
    source = traj.meta.get("dt_source", "file")
    if source == "unknown":
        warning = (
            "the file holds no frame rate and none was given: times are in frames (speed"
            " per frame, tick in frames); pass --fps to have them in seconds"
        )
        return "frame", Value(1.0, "frame", "unknown (no frame rate)", "none"), [warning]
    how = {"file": "from the file", "argument": "--fps/--dt"}.get(source, source)
    return "s", Value(traj.dt, "s", how, "exact"), []


def _on_ticks(traj: Trajectory, given: dict, unit: str):
    """(trajectory on the decision ticks, tick Value, frames per tick, phase); on a
    torus ``traj`` is unwrapped in time already."""
    g = _given(given, "tick")
    if g is not None:
        tick = float(g[0])
        k = tick / traj.dt
        if k < 1 - 1e-9:
            raise InputError(
                f"the tick ({tick:g} {unit}) is shorter than the frame interval"
                f" ({traj.dt:g} {unit}); give a tick of at least one frame"
            )
        return resample(traj, tick), Value(tick, unit, g[1], "exact"), k, 0
    k, phase, conf, detail = estimate.tick_frames(traj.positions)
    pos = traj.positions[phase::k]
    ticked = dataclasses.replace(traj, positions=pos, dt=traj.dt * k)
    return ticked, Value(traj.dt * k, unit, detail, conf), float(k), phase


def _boundary(traj: Trajectory, given: dict) -> tuple[Value, tuple[float, float] | None]:
    """(boundary Value, the torus's period (W, H) or None for walls). The period is a
    given arena, else that of the wrap-around jumps; an axis without any (no agent
    crossed it) takes the other axis's period when the data fit in it (a square torus,
    as Vicsek-style simulators mostly have), else the data's extent."""
    g = _given(given, "boundary")
    jumps = estimate.wrap_jumps(traj.positions)
    n = int(jumps.any(axis=2).sum())
    if g is not None:
        if g[0] not in ("walls", "periodic"):
            raise InputError(f"boundary must be 'walls' or 'periodic', got {g[0]!r}")
        value = Value(g[0], "", g[1], "exact")
    elif n == 0:
        value = Value("walls", "", "no wrap-around jumps", "high")
    else:
        conf = "high" if n >= 5 else "medium"
        value = Value("periodic", "", f"{n} wrap-around jumps edge to edge", conf)
    if value.value == "walls":
        return value, None
    arena = _given(given, "arena")
    if arena is not None:
        return value, (float(arena[0][0]), float(arena[0][1]))
    pos = traj.positions
    extent = pos.max(axis=(0, 1)) - pos.min(axis=(0, 1))
    periods = estimate.period_from_jumps(pos, jumps)
    size = [max(p, e) if p else None for p, e in zip(periods, extent, strict=True)]
    for a in (0, 1):  # an axis no agent crossed: square when the data fit, else extent
        other = size[1 - a]
        if size[a] is None:
            size[a] = other if other is not None and other >= extent[a] else extent[a]
    return value, (float(size[0]), float(size[1]))


def _speed(ticked: Trajectory, given: dict, tick: Value, unit: str) -> Value:
    rate = f"{unit}/{tick.unit}"
    g = _given(given, "speed")
    if g is not None:
        return Value(float(g[0]), rate, g[1], "exact")
    step, conf, detail = estimate.speed_per_tick(estimate.step_lengths(ticked.positions))
    if not math.isfinite(step):
        raise InputError("no agent moves in the observation, so no speed can be inferred")
    return Value(step / tick.value, rate, detail, conf)


def _tracker_radius(traj: Trajectory) -> Value | None:
    """The radius from the tracker's body size, when a tracker gave one."""
    tracking = traj.meta.get("tracking") or {}
    area = tracking.get("agent_area_px")
    scale = traj.scale
    if area and scale:
        return Value(math.sqrt(area / math.pi) / scale, "m", "tracker's body area", "medium")
    body = traj.meta.get("body_length_px")
    if body:
        length = body / scale if scale else body
        return Value(length / 2, "m" if scale else "px", "tracker's body length", "medium")
    return None


def _radius(ticked: Trajectory, given: dict, unit: str, period) -> Value:
    g = _given(given, "radius")
    if g is not None:
        return Value(float(g[0]), unit, g[1], "exact")
    r, conf, detail = estimate.closest_approach_radius(ticked.positions, period)
    if conf in ("low", "none"):
        tracked = _tracker_radius(ticked)
        if tracked is not None and tracked.unit == unit:
            return tracked
    if not math.isfinite(r):
        raise InputError(f"cannot infer the agents' radius ({detail}); pass --radius")
    how = "half the closest approach" + ("" if conf != "low" else ", an upper bound")
    return Value(r, unit, f"{how}: {detail}", conf)


def _arena(raw: np.ndarray, given: dict, radius: float, period, traj: Trajectory, unit: str):
    """(arena Value, origin); raw: the positions as read (wrapped on a torus)."""
    g = _given(given, "arena")
    if g is not None:
        return Value(tuple(map(float, g[0])), unit, g[1], "exact"), (0.0, 0.0)
    if period is not None:
        lo = raw.min(axis=(0, 1))
        how = "period of the wrap-around jumps"
        return Value(tuple(period), unit, how, "high"), (float(lo[0]), float(lo[1]))
    pos = traj.positions
    shift = np.asarray(traj.meta.get("shift", (0.0, 0.0)), dtype=float)
    walls = [estimate.wall_sides(pos[..., a], radius, shift[a]) for a in (0, 1)]
    size = tuple(float(w[1] - w[0]) for w, _ in walls)
    how = "; ".join(f"{name}: {h}" for name, (_, h) in zip("xy", walls, strict=True))
    touched = sum(h.count("touched") for _, h in walls)
    conf = "high" if touched == 4 else "medium" if touched >= 2 else "low"
    return Value(size, unit, how, conf), (float(walls[0][0][0]), float(walls[1][0][0]))


def _walls(ticked: Trajectory, given: dict, world: World, period) -> tuple[Value, Value, tuple]:
    """(walls Value, arena Value, origin): slide or reflect as given, else from how the
    agents met the walls (``estimate.side_contacts``). Reflecting walls are placed one
    radius beyond the plane the bounces fold off, where it was seen (the data stop
    short of it, the way a ball's bounces rarely touch the wall's line exactly)."""
    g = _given(given, "walls")
    if g is not None and g[0] not in WALLS:
        raise InputError(f"walls must be 'slide' or 'reflect', got {g[0]!r}")
    if period is not None:
        how = "no walls (periodic boundary)" if g is None else g[1]
        return Value("slide" if g is None else g[0], "", how, "exact"), world.arena, world.origin
    pos = ticked.positions
    step = float(world.speed.value) * float(world.tick.value)
    r = float(world.radius.value)
    lo = np.asarray(world.origin, dtype=float)
    hi = lo + np.asarray(world.arena.value, dtype=float)
    walls = [[lo[0], hi[0]], [lo[1], hi[1]]]
    slid = folded = cuts = 0
    planes = {}
    for a in (0, 1):
        x, other = pos[..., a], pos[..., 1 - a]
        for k, sign in ((0, -1.0), (1, 1.0)):
            extreme = float(np.nanmin(x)) if sign < 0 else float(np.nanmax(x))
            at, n, cut, plane = estimate.side_contacts(x, other, extreme, sign, step)
            slid, folded, cuts = slid + at, folded + n, cuts + cut
            if n >= 3:
                planes[(a, k)] = plane + sign * r
    kind, conf, how = estimate.wall_kind(slid, folded, cuts)
    value = Value(kind, "", how, conf) if g is None else Value(g[0], "", g[1], "exact")
    if value.value != "reflect" or _given(given, "arena") is not None or not planes:
        return value, world.arena, world.origin
    for (a, k), wall in planes.items():
        walls[a][k] = wall
    size = (float(walls[0][1] - walls[0][0]), float(walls[1][1] - walls[1][0]))
    arena = Value(
        size, world.arena.unit, f"{world.arena.how}; {len(planes)} sides at the plane the"
        " bounces fold off, a radius beyond", world.arena.confidence,
    )  # fmt: skip
    return value, arena, (float(walls[0][0]), float(walls[1][0]))


def _sensing(given: dict, radius: float, unit: str) -> Value:
    g = _given(given, "sensing")
    if g is not None:
        return Value(float(g[0]), unit, g[1], "exact")
    value = BODY_LENGTHS_SENSING * 2 * radius
    return Value(value, unit, "default: one body length (fitted with the tree)", "none")


def check_fit(agents: int, radius: float, arena: tuple, unit: str) -> None:
    w, h = arena
    if agents * (2 * radius) ** 2 > FIT_FACTOR * w * h:
        raise InputError(
            f"{agents} agents of radius {radius:g} {unit} do not fit in a {w:g} x {h:g}"
            f" {unit} arena; check --radius and --arena (or leave them out to infer them)"
        )


_OVERLAP_BLOCK = 256  # agents whose pairs are tested at once (a few tens of MB)


def _overlaps(first: np.ndarray, radius: float) -> int:
    """Pairs i < j of the first frame closer than 0.99 of a diameter. A block of agents
    against every agent at a time, each pair with the same arithmetic as all pairs at
    once (first[i] - first[j], then its norm), so the same count: all pairs at once
    took 3 GB and 12 s at 10,000 agents, above the memory budget (issue 13)."""
    n, limit, count = first.shape[0], 2 * radius * 0.99, 0
    for a in range(0, n, _OVERLAP_BLOCK):
        rows = np.arange(a, min(a + _OVERLAP_BLOCK, n))
        d = np.linalg.norm(first[rows, None] - first[None, :], axis=2)
        count += int(((d < limit) & (np.arange(n) > rows[:, None])).sum())
    return count


def _checks(ticked: Trajectory, world: World) -> list[str]:
    """Warnings, or an InputError for input the model cannot represent."""
    unit = world.length_unit
    r = world.radius.value
    check_fit(ticked.agents, r, world.arena.value, unit)
    warnings = []
    steps = estimate.step_lengths(ticked.positions)
    steps = steps[np.isfinite(steps)]
    full = world.speed.value * world.tick.value
    fast = float((steps > 1.1 * full).mean()) if steps.size else 0.0
    if world.speed.confidence == "exact" and np.median(steps) > 1.5 * full:
        raise InputError(
            f"the agents' median step ({np.median(steps):.4g} {unit} per tick) is faster than"
            f" the given speed allows ({full:.4g} {unit} per tick); check --speed and --tick"
        )
    if fast > _FAST_SHARE:
        warnings.append(
            f"{fast:.1%} of the steps are more than 10% longer than the speed allows"
            f" ({full:.4g} {unit} per tick): tracking jumps, or a wrong --speed/--tick"
        )
    n = _overlaps(ticked.positions[0], r)
    if n:
        warnings.append(
            f"{n} pair(s) of agents overlap in the first frame (closer than two radii of"
            f" {r:.4g} {unit}); the simulator pushes them apart before the first tick"
        )
    return warnings


def infer_world(traj: Trajectory, given: dict | None = None) -> tuple[World, Trajectory, list]:
    """(world, the cleaned observation on its decision ticks, warnings).

    traj: as read, in the file's units (``meta["length_unit"]``); given: name ->
    (value, how) for any of tick, speed, radius, sensing, arena, boundary, walls (tick and
    speed in the trajectory's time unit, lengths in its length unit).
    """
    given = dict(given or {})
    unit = traj.meta.get("length_unit", "m")
    time_unit, frame_interval, warnings = _time_unit(traj)
    traj, cleaning = clean(traj)
    warnings += cleaning
    boundary, period = _boundary(traj, given)
    raw = traj.positions
    if period is not None:  # measured as the agents moved, not across the seam
        traj = dataclasses.replace(traj, positions=estimate.unwrap(raw, period))
    ticked, tick, k, phase = _on_ticks(traj, given, time_unit)
    speed = _speed(ticked, given, tick, unit)
    radius = _radius(ticked, given, unit, period)
    arena, origin = _arena(raw, given, radius.value, period, ticked, unit)
    y_axis = traj.meta.get("y_axis", "up")
    world = World(
        length_unit=unit,
        time_unit=time_unit,
        frame_interval=frame_interval,
        tick=tick,
        speed=speed,
        radius=radius,
        sensing=_sensing(given, radius.value, unit),
        arena=arena,
        boundary=boundary,
        y_axis=Value(y_axis, "", traj.meta.get("y_axis_source", "metric file: y up"), "high"),
        origin=origin,
        tick_frames=k,
        phase=phase,
    )
    walls, arena, origin = _walls(ticked, given, world, period)
    world = dataclasses.replace(world, walls=walls, arena=arena, origin=origin)
    warnings += _checks(ticked, world)
    return world, ticked, warnings
