"""The world from the observation: frame interval, decision tick, speed, body radius,
sensing range, arena, boundary, units and axes, each inferred (or given) and reported with
how it was obtained and a confidence (docs/model.md, "The world from the observation")."""

from swarmrules.world.extraction import WorldExtraction, extract_in_world
from swarmrules.world.infer import BODY_LENGTHS_SENSING, infer_world
from swarmrules.world.model import MODEL_RADIUS, given_by_file, model_scale, to_model
from swarmrules.world.record import WORLD_KEYS, Value, World
from swarmrules.world.sensing import fit_sensing

__all__ = [
    "BODY_LENGTHS_SENSING",
    "MODEL_RADIUS",
    "WORLD_KEYS",
    "Value",
    "World",
    "WorldExtraction",
    "extract_in_world",
    "fit_sensing",
    "given_by_file",
    "infer_world",
    "model_scale",
    "to_model",
]
