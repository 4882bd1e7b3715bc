"""Search for the tree that reproduces an observation: GA (ask/tell) or exhaustive."""

from swarmrules.search.evaluator import Evaluator
from swarmrules.search.exhaustive import exhaustive_search
from swarmrules.search.extract import (
    ExtractionResult,
    build_evaluator,
    candidate_config,
    extract,
    prepare_observation,
)
from swarmrules.search.ga import GeneticAlgorithm, crossover, genetic_search, mutate, tournaments

__all__ = [
    "Evaluator",
    "ExtractionResult",
    "GeneticAlgorithm",
    "build_evaluator",
    "candidate_config",
    "crossover",
    "exhaustive_search",
    "extract",
    "genetic_search",
    "mutate",
    "prepare_observation",
    "tournaments",
]
