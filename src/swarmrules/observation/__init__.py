"""Observations (SPEC §6): trajectories, their files, and all-or-nothing writes."""

from swarmrules.observation.atomic import atomic_path, atomic_write
from swarmrules.observation.formats import (
    detect_format,
    read_trajectory,
    write_csv_long,
    write_trajectory,
)
from swarmrules.observation.trajectory import Trajectory, clean, resample

__all__ = [
    "Trajectory",
    "atomic_path",
    "atomic_write",
    "clean",
    "detect_format",
    "read_trajectory",
    "resample",
    "write_csv_long",
    "write_trajectory",
]
