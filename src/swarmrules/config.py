"""Validated configuration objects: the defaults are the reference model of SPEC.md."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from swarmrules.errors import InputError

__all__ = ["BOUNDARIES", "WALLS", "SimConfig", "SearchConfig", "config_dict"]


def _check(name: str, value: float, lo: float, hi: float, *, open_lo: bool = False) -> None:
    bad = not math.isfinite(value) or value > hi or (value <= lo if open_lo else value < lo)
    if bad:
        bracket = "(" if open_lo else "["
        raise InputError(f"{name} must be in {bracket}{lo}, {hi}], got {value}")


BOUNDARIES = ("walls", "periodic")
# what a wall does to an agent that reaches it (docs/model.md, "Reflecting walls")
WALLS = ("slide", "reflect")


@dataclass(frozen=True, kw_only=True)
class SimConfig:
    """The simulated world (SPEC §2). Lengths in metres, times in seconds."""

    arena: tuple[float, float] = (8.0, 8.0)
    agents: int = 20
    radius: float = 0.25
    sensing: float = 0.5  # body edge to body edge; centre distance is sensing + 2 radius
    speed: float = 1.0
    tick: float = 1.0
    ticks: int = 100
    perception_range: float = math.inf  # centre distance seen by A, D, C
    # relaxation only repairs a given start that overlaps or lies outside the walls;
    # ticks move agents without overlap (docs/model.md, Collisions)
    relax_passes: int = 50
    overlap_tolerance: float = 0.01
    # "walls": solid walls, positions kept in [r, W - r]; "periodic": a torus, positions
    # wrap onto [0, W) x [0, H) and neighbours are minimum images (docs/model.md)
    boundary: str = "walls"
    # with walls: "slide" (the paper's: a step is clamped at the wall, so the agent
    # slides along it) or "reflect" (the step folds back off the wall at full length and
    # the heading's normal component flips; the extended simulator only)
    walls: str = "slide"

    def __post_init__(self) -> None:
        w, h = self.arena
        _check("arena width", w, 0.0, 1e4, open_lo=True)
        _check("arena height", h, 0.0, 1e4, open_lo=True)
        _check("agents", self.agents, 1, 10_000)
        _check("radius", self.radius, 0.0, min(w, h) / 2, open_lo=True)
        _check("sensing", self.sensing, 0.0, 1e4)
        _check("speed", self.speed, 0.0, 1e3)
        _check("tick", self.tick, 0.0, 1e4, open_lo=True)
        _check("ticks", self.ticks, 1, 1_000_000)
        _check("relax_passes", self.relax_passes, 0, 10_000)
        if self.boundary not in BOUNDARIES:
            raise InputError(f"boundary must be 'walls' or 'periodic', got {self.boundary!r}")
        if self.walls not in WALLS:
            raise InputError(f"walls must be 'slide' or 'reflect', got {self.walls!r}")
        if self.boundary == "periodic":
            self._check_torus(min(w, h))
        if not self.perception_range > 0:
            raise InputError(f"perception_range must be > 0, got {self.perception_range}")
        area_needed = self.agents * (2 * self.radius) ** 2
        if area_needed > 0.7 * w * h:
            raise InputError(
                f"{self.agents} agents of radius {self.radius} m do not fit in a {w} x {h} m arena"
            )

    def _check_torus(self, side: float) -> None:
        """Minimum images are the nearest copies only for reaches under half the arena."""
        reach = max(self.sensing_distance, 2 * self.radius + self.speed * self.tick)
        if reach >= side / 2:
            raise InputError(
                f"a periodic arena needs the sensing distance ({self.sensing_distance:g} m) "
                f"and a disc's reach in one tick (2 x radius + speed x tick = "
                f"{2 * self.radius + self.speed * self.tick:g} m) below half its side "
                f"({side / 2:g} m)"
            )

    @property
    def period(self) -> tuple[float, float] | None:
        """None with walls; the periods (W, H) of the torus with a periodic boundary."""
        if self.boundary == "walls":
            return None
        return (float(self.arena[0]), float(self.arena[1]))

    @property
    def sensing_distance(self) -> float:
        """Centre-to-centre distance within which another agent is sensed."""
        return self.sensing + 2 * self.radius


VIDEO_START_NOISE = 0.002  # m: about the tracker's mean error on clean rendered video
MEASURED_START_REPLICATES = 16  # runs per tree when the start is a measurement


def default_replicates(score: str, start_noise: float = 0.0, protocol: str = "observed") -> int:
    """Runs per tree when none are asked for (docs/model.md, "A measured start"): one
    for the paper's distance; for the energy score 4, or 16 when the candidates start
    from a measured first frame (observed protocol, start noise > 0)."""
    if score == "distance":
        return 1
    measured = protocol == "observed" and start_noise > 0
    return MEASURED_START_REPLICATES if measured else 4


@dataclass(frozen=True, kw_only=True)
class SearchConfig:
    """The search (SPEC §5): GA defaults are the paper's Table 1."""

    leaves: int = 3
    population: int = 50
    generations: int = 30
    elitism: int = 3
    tournament: int = 3
    crossover: float = 0.5
    mutation: float = 0.3
    novelty: bool = True  # re-mutate children that repeat an evaluated tree; paper: False
    method: str = "ga"  # or "exhaustive"
    protocol: str = "observed"  # or "paper"
    score: str = "energy"  # or "distance" (the paper's)
    replicates: int = 4  # runs of a stochastic tree; the paper: 1
    start_noise: float = 0.0  # sd (m) of the observed start's measurement error
    seed: int = 0

    def __post_init__(self) -> None:
        _check("start_noise", self.start_noise, 0.0, 10.0)
        _check("leaves", self.leaves, 1, 12)
        _check("population", self.population, 2, 100_000)
        _check("generations", self.generations, 1, 100_000)
        _check("elitism", self.elitism, 0, self.population - 1)
        _check("tournament", self.tournament, 1, self.population)
        _check("crossover", self.crossover, 0.0, 1.0)
        _check("mutation", self.mutation, 0.0, 1.0)
        _check("replicates", self.replicates, 1, 1000)
        _check("seed", self.seed, 0, 2**63 - 1)
        if self.method not in ("ga", "exhaustive"):
            raise InputError(f"search must be 'ga' or 'exhaustive', got {self.method!r}")
        if self.score not in ("energy", "distance"):
            raise InputError(f"score must be 'energy' or 'distance', got {self.score!r}")
        if self.score == "energy" and self.replicates < 2:
            raise InputError("the energy score needs at least 2 replicates")
        if self.protocol not in ("observed", "paper"):
            raise InputError(f"protocol must be 'observed' or 'paper', got {self.protocol!r}")


def config_dict(cfg: SimConfig | SearchConfig) -> dict:
    """A JSON-ready dict of a config (infinity becomes None)."""
    out = dataclasses.asdict(cfg)
    return {k: (None if isinstance(v, float) and math.isinf(v) else v) for k, v in out.items()}
