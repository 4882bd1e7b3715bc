"""swarmrules: extract readable behaviour-tree controllers from observations of a swarm.

Pipeline, one package per stage:
observation (files, video -> trajectories) -> metrics -> fitness <- simulation <- search
-> trees -> report.
"""

__version__ = "0.1.0"
__all__ = ["__version__"]
