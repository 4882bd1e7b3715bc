"""Extraction in the observation's world: infer the world, search in model units, fit
the sensing range with the tree, and report the world in the observation's units."""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

from swarmrules.config import SearchConfig
from swarmrules.observation import Trajectory
from swarmrules.search import ExtractionResult, extract
from swarmrules.world.infer import infer_world
from swarmrules.world.model import model_scale, to_model
from swarmrules.world.record import World
from swarmrules.world.sensing import fit_sensing

__all__ = ["WorldExtraction", "extract_in_world", "MARGIN"]

# a tree found by the sensing fit replaces the search's only when it scores this much
# better: among many (tree, range) pairs a noisy one can beat the true tree by chance
MARGIN = 0.05


@dataclass
class WorldExtraction:
    """result: the search (model units); world: in the observation's units; obs: the
    observation on its ticks in model units (what the search compared against)."""

    result: ExtractionResult
    world: World
    obs: Trajectory
    warnings: list[str]
    infer_seconds: float


def _sensing_confidence(low: float, high: float) -> str:
    ratio = high / low
    return "high" if ratio <= 1.25 else "medium" if ratio <= 2.0 else "low"


def _fit(result: ExtractionResult, obs: Trajectory, world: World):
    """(result, world) with the sensing range fitted, when the tree senses at a range."""
    fit = fit_sensing(result, obs)
    worse = fit is not None and fit.fitness >= (1 - MARGIN) * result.fitness
    if fit is None or worse and fit.tree != result.tree:
        # the best tree does not sense at a range: its score does not depend on it
        how = "not identifiable: the tree has no separation; default one body length"
        return result, world.with_sensing(world.sensing.value, how, "none")
    s = model_scale(world)
    how = (
        f"fitted with the tree over {fit.tried} ranges; {fit.low / s:.3g} to"
        f" {fit.high / s:.3g} {world.length_unit} score alike"
    )
    conf = _sensing_confidence(fit.low, fit.high)
    world = world.with_sensing(fit.sensing / s, how, conf, (fit.high - fit.low) / 2 / s)
    sim = dataclasses.replace(result.sim, sensing=fit.sensing)
    result = dataclasses.replace(result, tree=fit.tree, fitness=fit.fitness, sim=sim)
    return result, world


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
    infer_seconds = time.perf_counter() - start
    if check is not None:
        check(obs, sim)
    result = extract(obs, search, sim, progress)
    if world.sensing.confidence != "exact":
        if fit:
            result, world = _fit(result, obs, world)
        else:
            world = world.with_sensing(world.sensing.value, "default: one body length", "none")
    result.seconds = time.perf_counter() - start
    result.warnings = warnings + result.warnings
    return WorldExtraction(result, world, obs, warnings, infer_seconds)
