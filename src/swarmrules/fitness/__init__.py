"""Fitness: distance between the metrics of an observation and of a candidate (SPEC §4)."""

from swarmrules.fitness.distance import Normaliser, fitness

__all__ = ["Normaliser", "fitness"]
