"""Extraction in the observation's world: infer the world, search in model units, fit
the sensing range with the tree, and report the world in the observation's units."""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

from swarmrules.config import SearchConfig
from swarmrules.errors import InputError
from swarmrules.observation import Trajectory
from swarmrules.search import ExtractionResult, extract
from swarmrules.world.infer import infer_world
from swarmrules.world.model import MODEL_RADIUS, model_scale, to_model
from swarmrules.world.record import CONFIDENCE, World
from swarmrules.world.sensing import SENSING_GRID, RangedEvaluator, fit_sensing

__all__ = ["WorldExtraction", "extract_in_world"]


@dataclass
class WorldExtraction:
    """result: the search (model units); world: in the observation's units; obs: the
    observation on its ticks in model units (what the search compared against)."""

    result: ExtractionResult
    world: World
    obs: Trajectory
    warnings: list[str]
    infer_seconds: float


def sensing_confidence(low: float, high: float, radius: str) -> str:
    """From the span of the tied ranges, but never above the radius's confidence: the
    range is fitted centre to centre, so an inferred radius's error moves the range
    (edge to edge) by twice as much."""
    ratio = high / low
    conf = "high" if ratio <= 1.25 else "medium" if ratio <= 2.0 else "low"
    if radius == "exact":
        return conf
    return max(conf, radius, key=CONFIDENCE.index)


def _fitted(result: ExtractionResult, obs: Trajectory, world: World, ranged: RangedEvaluator):
    """(result, world) with the tree and the sensing range the joint fit chose."""
    fit = fit_sensing(result, obs, ranged)
    first = [(t, f) for t, f in result.ranking if t.canonical == fit.tree.canonical]
    ranking = first + [(t, f) for t, f in result.ranking if t.canonical != fit.tree.canonical]
    sim = dataclasses.replace(result.sim, sensing=fit.sensing)
    result = dataclasses.replace(
        result, tree=fit.tree, fitness=fit.fitness, sim=sim, ranking=ranking
    )
    if not fit.senses:
        # the chosen tree does not sense at a range: its score does not depend on it
        how = "not identifiable: the tree has no separation; default one body length"
        return result, world.with_sensing(world.sensing.value, how, "none")
    s = model_scale(world)
    how = (
        f"fitted with the tree over {fit.tried} ranges; {fit.low / s:.3g} to"
        f" {fit.high / s:.3g} {world.length_unit} score alike"
    )
    conf = sensing_confidence(fit.low, fit.high, world.radius.confidence)
    if conf != sensing_confidence(fit.low, fit.high, "exact"):
        how += f"; no surer than the radius ({world.radius.confidence})"
    world = world.with_sensing(fit.sensing / s, how, conf, (fit.high - fit.low) / 2 / s)
    return result, world


def _sliding(world: World, sim):
    """The paper grammar's simulator has the paper's sliding walls only: reflecting walls
    given by hand are refused, inferred ones are reported and slid along."""
    if world.walls.confidence == "exact":
        raise InputError(
            "reflecting walls are simulated by the extended grammar only: drop --walls"
            " reflect or --grammar paper"
        )
    note = (
        f"the walls look reflecting ({world.walls.how}) but the paper grammar's walls"
        " slide; the extended grammar (the default) simulates reflecting walls"
    )
    return dataclasses.replace(sim, walls="slide"), note


def extract_in_world(
    traj: Trajectory,
    search: SearchConfig,
    given: dict | None = None,
    progress=None,
    fit: bool = True,
    check=None,
) -> WorldExtraction:
    """Infer the world of ``traj`` (``given`` values win; see ``infer_world``), extract
    the tree in model units and fit the sensing range unless it was given (or ``fit`` is
    False: then it stays one body length). ``check(obs, sim)``, if given, runs before the
    search (e.g. a memory estimate that may refuse it)."""
    start = time.perf_counter()
    world, ticked, warnings = infer_world(traj, given)
    obs, sim = to_model(world, ticked)
    if sim.walls == "reflect":
        sim, note = _sliding(world, sim)
        warnings = [*warnings, note]
    infer_seconds = time.perf_counter() - start
    if check is not None:
        check(obs, sim)
    if world.sensing.confidence == "exact" or not fit:
        result = extract(obs, search, sim, progress)
        if world.sensing.confidence != "exact":
            world = world.with_sensing(world.sensing.value, "default: one body length", "none")
    else:
        grid = [g * 2 * MODEL_RADIUS for g in SENSING_GRID]
        made: list[RangedEvaluator] = []

        def ranged(evaluator):
            made.append(RangedEvaluator(evaluator, grid))
            return made[0]

        result = extract(obs, search, sim, progress, wrap=ranged)
        result, world = _fitted(result, obs, world, made[0])
    result.seconds = time.perf_counter() - start
    result.warnings = warnings + result.warnings
    return WorldExtraction(result, world, obs, warnings, infer_seconds)
