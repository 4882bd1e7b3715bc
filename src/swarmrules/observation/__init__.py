"""Observations (SPEC §6): trajectories, their files, and all-or-nothing writes."""

from swarmrules.observation.atomic import atomic_path, atomic_write, locked_folder
from swarmrules.observation.formats import (
    check_regular_file,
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
    "check_regular_file",
    "clean",
    "detect_format",
    "locked_folder",
    "read_trajectory",
    "resample",
    "write_csv_long",
    "write_trajectory",
]
