"""The record of a world: each value with its unit, how it was obtained and a confidence."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

__all__ = ["Value", "World", "CONFIDENCE", "WORLD_KEYS", "value_text", "world_rows"]

# how sure a value is, best first: "exact" given by a flag or by the file itself
CONFIDENCE = ("exact", "high", "medium", "low", "none")
# the world settings a swarmrules .npz stores (besides dt and arena)
WORLD_KEYS = ("tick", "speed", "radius", "sensing", "boundary")


@dataclass(frozen=True)
class Value:
    """One value of the world. value: a number, a pair (arena) or text (boundary, axes);
    unit: e.g. "m", "px/s", "frame"; how: one phrase; uncertainty: +- in the same unit."""

    value: object
    unit: str
    how: str
    confidence: str
    uncertainty: float | None = None

    def to_dict(self) -> dict:
        out = {"value": _json(self.value), "unit": self.unit, "how": self.how}
        out["confidence"] = self.confidence
        if self.uncertainty is not None:
            out["uncertainty"] = _json(self.uncertainty)
        return out

    def text(self) -> str:
        """The value with its unit, e.g. '0.25 m', '8 x 8 m', 'walls'."""
        return value_text(self.to_dict())


def value_text(v: dict) -> str:
    """A value of ``World.to_dict`` with its unit, e.g. '0.25 m', '8 x 8 m', 'walls'."""
    value = v["value"]
    if isinstance(value, list):
        body = " x ".join(f"{x:.4g}" for x in value)
    elif isinstance(value, float):
        body = f"{value:.4g}"
    else:
        body = str(value)
    pm = f" ± {v['uncertainty']:.2g}" if v.get("uncertainty") else ""
    return f"{body}{pm} {v['unit']}".strip()


def world_rows(world: dict) -> list[tuple[str, str, str, str]]:
    """(name, value with unit, confidence, how) per value of ``World.to_dict``."""
    return [
        (name.replace("_", " "), value_text(v), v["confidence"], v["how"])
        for name, v in world.items()
        if isinstance(v, dict) and "how" in v
    ]


def _json(v: object) -> object:
    if isinstance(v, tuple):
        return [_json(x) for x in v]
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


@dataclass(frozen=True)
class World:
    """The observed world, in the observation's own units (``length_unit``, ``time_unit``).

    Every field but ``origin`` and the tick's frame bookkeeping is a ``Value``. origin:
    the arena's south-west corner in the observation's coordinates; walls: slide or
    reflect (a Value; unused on a torus). tick_frames/phase:
    the decision tick is every tick_frames frames starting at frame ``phase``.
    """

    length_unit: str
    time_unit: str
    frame_interval: Value
    tick: Value
    speed: Value
    radius: Value
    sensing: Value
    arena: Value
    boundary: Value
    y_axis: Value
    # with walls, what a wall does (``SimConfig.walls``): slide (the paper's) or reflect
    walls: Value = Value("slide", "", "default (the paper's)", "none")
    origin: tuple[float, float] = (0.0, 0.0)
    tick_frames: float = 1.0
    phase: int = 0
    notes: list[str] = field(default_factory=list)

    NAMES = (
        "frame_interval",
        "tick",
        "speed",
        "radius",
        "sensing",
        "arena",
        "boundary",
        "walls",
        "y_axis",
    )

    def values(self) -> dict[str, Value]:
        return {name: getattr(self, name) for name in self.NAMES}

    def to_dict(self) -> dict:
        out = {name: v.to_dict() for name, v in self.values().items()}
        out["units"] = {"length": self.length_unit, "time": self.time_unit}
        out["origin"] = list(self.origin)
        out["tick_frames"] = self.tick_frames
        out["phase"] = self.phase
        return out

    def with_sensing(self, value: float, how: str, confidence: str, uncertainty=None) -> World:
        v = Value(float(value), self.length_unit, how, confidence, uncertainty)
        return replace(self, sensing=v)

    def robot_settings(self) -> dict:
        """What a robot needs to run the tree at the observed speed and range: speed,
        tick, sensing (edge to edge) and radius, with their units."""
        return {
            "speed": self.speed.value,
            "speed_unit": self.speed.unit,
            "tick": self.tick.value,
            "tick_unit": self.tick.unit,
            "sensing": self.sensing.value,
            "radius": self.radius.value,
            "length_unit": self.length_unit,
        }
