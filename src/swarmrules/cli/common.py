"""Options and helpers shared by several commands."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from tqdm import tqdm

from swarmrules.cli.args import positive_float, positive_int
from swarmrules.config import WALLS, SimConfig, default_replicates
from swarmrules.errors import InputError
from swarmrules.metrics.kernels import MAX_AGENTS
from swarmrules.observation import Trajectory, atomic_write, read_trajectory
from swarmrules.world import given_by_file
from swarmrules.world.model import sim_boundary

__all__ = [
    "add_input_options",
    "add_search_options",
    "add_sim_options",
    "add_world_options",
    "given_world",
    "search_options",
    "load_trajectory",
    "sim_config",
    "write_json",
    "progress_bar",
    "warn",
]


def add_input_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("input trajectories")
    g.add_argument(
        "--fps",
        type=positive_float,
        help="input frame rate, frames per second, when the file has none (CSV, bare"
        " idtracker.ai arrays); default: from the file, else times are in frames",
    )
    g.add_argument("--dt", type=positive_float, help="seconds per input frame (instead of --fps)")
    g.add_argument(
        "--scale",
        type=positive_float,
        metavar="UNITS_PER_M",
        help="file units (e.g. pixels) per metre: report the world in metres; default:"
        " lengths stay in the file's units",
    )
    g.add_argument(
        "--arena",
        type=positive_float,
        nargs=2,
        metavar=("W", "H"),
        help="arena width and height (metres with --scale, else file units); default:"
        " the file's, else inferred",
    )
    axes = g.add_mutually_exclusive_group()
    axes.add_argument(
        "--y-down",
        dest="y_down",
        action="store_const",
        const=True,
        help="the file's y axis points down (image rows); default for idtracker.ai pixels",
    )
    axes.add_argument(
        "--y-up",
        dest="y_down",
        action="store_const",
        const=False,
        help="the file's y axis points up (north); default for metric files",
    )
    g.add_argument(
        "--allow-pickle",
        action="store_true",
        help="allow loading pickled idtracker.ai files you trust",
    )


def add_world_options(p: argparse.ArgumentParser) -> None:
    """The world of an observation: each inferred unless given (docs/model.md)."""
    g = p.add_argument_group(
        "the observed world (default: inferred from the observation; lengths in the"
        " file's units, or metres with --scale; times in seconds, or frames without a"
        " frame rate)"
    )
    g.add_argument("--tick", type=positive_float, help="decision tick (s or frames)")
    g.add_argument("--speed", type=positive_float, help="agent speed (length per s or frame)")
    g.add_argument("--radius", type=positive_float, help="agent body radius (length)")
    g.add_argument(
        "--sensing", type=positive_float, help="sensing range, body edge to body edge (length)"
    )
    g.add_argument("--boundary", choices=("walls", "periodic"), help="arena boundary")
    g.add_argument(
        "--walls",
        choices=WALLS,
        help="what a wall does: slide (the paper's: the step is cut at the wall) or reflect"
        " (the step folds back off it at full length; extended grammar)",
    )


def given_world(args: argparse.Namespace, traj: Trajectory) -> dict:
    """The world values fixed by the file, then by flags (flags win)."""
    given = given_by_file(traj)
    for name in ("tick", "speed", "radius", "sensing", "boundary", "walls"):
        value = getattr(args, name, None)
        if value is not None:
            given[name] = (value, f"--{name}")
    return given


def add_sim_options(p: argparse.ArgumentParser, *, world: bool = True) -> None:
    g = p.add_argument_group("simulated world (defaults: the paper's)")
    if world:
        g.add_argument("--agents", type=positive_int, default=20, help="number of agents")
        g.add_argument("--ticks", type=positive_int, default=100, help="ticks to simulate")
        g.add_argument(
            "--world",
            type=positive_float,
            nargs=2,
            default=(8.0, 8.0),
            metavar=("W", "H"),
            help="arena width and height in metres",
        )
    g.add_argument("--radius", type=positive_float, default=0.25, help="agent radius (m)")
    g.add_argument(
        "--sensing", type=positive_float, default=0.5, help="sensing range, edge to edge (m)"
    )
    g.add_argument("--speed", type=positive_float, default=1.0, help="speed (m/s)")
    g.add_argument("--tick", type=positive_float, default=1.0, help="model tick (s)")
    if sim_boundary():
        g.add_argument(
            "--boundary", choices=("walls", "periodic"), default="walls", help="arena boundary"
        )


def add_search_options(p: argparse.ArgumentParser) -> argparse._ArgumentGroup:
    """The search options `extract` and `benchmark` share; returns the group."""
    g = p.add_argument_group("search (defaults: the paper's GA)")
    g.add_argument("--leaves", type=positive_int, default=3, help="leaves per tree (default 3)")
    g.add_argument("--population", type=positive_int, default=50, help="GA trees per generation")
    g.add_argument(
        "--generations",
        type=positive_int,
        default=30,
        help="GA generations, counting the initial one",
    )
    g.add_argument(
        "--search",
        choices=("ga", "exhaustive"),
        default="ga",
        help="the genetic algorithm, or every multiset of leaves",
    )
    g.add_argument(
        "--protocol",
        choices=("observed", "paper"),
        default="observed",
        help="candidates start from the observed first frame or from random ones",
    )
    g.add_argument(
        "--score",
        choices=("energy", "distance"),
        default="energy",
        help="energy score (ours, default) or the paper's plain distance",
    )
    g.add_argument(
        "--replicates",
        type=positive_int,
        help="runs of each stochastic tree (default 4 for energy, 16 for energy with a "
        "measured start: video or --start-noise; 1 for distance)",
    )
    g.add_argument(
        "--no-novelty",
        dest="novelty",
        action="store_false",
        help="the paper's GA: children may repeat trees already evaluated",
    )
    return g


def search_options(args: argparse.Namespace, start_noise: float = 0.0) -> dict:
    """SearchConfig keywords of the shared search options."""
    return {
        "leaves": args.leaves,
        "population": args.population,
        "generations": args.generations,
        "method": args.search,
        "protocol": args.protocol,
        "score": args.score,
        "replicates": args.replicates or default_replicates(args.score, start_noise, args.protocol),
        "start_noise": start_noise,
        "novelty": args.novelty,
    }


def sim_config(args: argparse.Namespace) -> SimConfig:
    extra = {}
    if hasattr(args, "agents"):
        extra = {"agents": args.agents, "ticks": args.ticks, "arena": tuple(args.world)}
    if sim_boundary():
        extra["boundary"] = args.boundary
    return SimConfig(
        radius=args.radius, sensing=args.sensing, speed=args.speed, tick=args.tick, **extra
    )


def load_trajectory(args: argparse.Namespace, path: str | None = None) -> Trajectory:
    """The input trajectory, refused at once if it has more agents than can be measured
    (before cleaning it, which takes long for that many agents and warns)."""
    traj = read_trajectory(
        path or args.input,
        dt=args.dt,
        fps=args.fps,
        scale=args.scale,
        arena=tuple(args.arena) if args.arena else None,
        allow_pickle=args.allow_pickle,
        y_down=args.y_down,
    )
    if traj.agents > MAX_AGENTS:
        raise InputError(
            f"{path or args.input} holds {traj.agents} agents; at most {MAX_AGENTS} can be measured"
        )
    return traj


def write_json(path: Path, data: dict) -> None:
    text = json.dumps(data, indent=2) + "\n"
    atomic_write(path, lambda f: f.write(text.encode()))


_QUIET = [False]  # set once per command by ``set_quiet`` (--quiet)


def set_quiet(quiet: bool) -> None:
    _QUIET[0] = bool(quiet)


def progress_bar(total: int, desc: str) -> tqdm:
    """A progress bar with an ETA on stderr, shown only on a terminal and without
    ``--quiet`` (stdout, where ``--json`` goes, is never touched)."""
    disable = True if _QUIET[0] else None  # None: tqdm shows it only on a terminal
    return tqdm(total=total, desc=desc, file=sys.stderr, disable=disable, leave=False)


def warn(message: str) -> None:
    sys.stderr.write(f"warning: {message}\n")
