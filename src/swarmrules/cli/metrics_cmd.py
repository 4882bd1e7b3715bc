"""`swarmrules metrics INPUT [-o OUT.csv]`: the nine metric channels of a trajectory."""

from __future__ import annotations

import argparse
import io
import json
import sys

import numpy as np

from swarmrules.cli.args import Deprecated, positive_float
from swarmrules.cli.common import add_input_options, load_trajectory, warn
from swarmrules.cli.outputs import check_output_file
from swarmrules.metrics import CHANNELS, compute_metrics
from swarmrules.observation import atomic_write, clean
from swarmrules.search.memory import check_trajectory
from swarmrules.world import given_by_file, infer_world


def add_parser(sub) -> None:
    p = sub.add_parser(
        "metrics",
        help="compute the nine swarm metric channels of a trajectory",
        description="Compute the swarm metrics of a trajectory file, one row per frame.",
    )
    p.add_argument("input", help="trajectory file (.npz, .csv, idtracker.ai .npy)")
    p.add_argument("-o", "--output", help="write CSV here instead of stdout")
    p.add_argument("--json", action="store_true", help="print JSON {channel: [values]}")
    p.add_argument(
        "--sensing",
        type=positive_float,
        help="sensing range for local density, body edge to body edge (length); default:"
        " one body length of the inferred (or --radius) radius",
    )
    p.add_argument(
        "--radius", type=positive_float, help="agent body radius (length); default: inferred"
    )
    p.add_argument(
        "--sensing-distance",
        type=positive_float,
        action=Deprecated,
        new="--sensing (edge to edge) and --radius",
    )
    add_input_options(p)
    p.set_defaults(run=run)


def sensing_distance(args: argparse.Namespace, traj) -> float:
    """Centre-to-centre distance of local density: --sensing plus two radii (given,
    from the file, or inferred), or the deprecated --sensing-distance as it was."""
    if args.sensing_distance is not None:
        return args.sensing_distance
    given = given_by_file(traj)
    for name in ("radius", "sensing"):
        if getattr(args, name) is not None:
            given[name] = (getattr(args, name), f"--{name}")
    world, _, _ = infer_world(traj, given)
    return float(world.sensing.value) + 2 * float(world.radius.value)


def run(args: argparse.Namespace) -> int:
    if args.output:
        check_output_file(args.output, inputs=[args.input])
    traj, warnings = clean(load_trajectory(args))
    check_trajectory(traj.frames, traj.agents, 4, "measuring this trajectory")
    m = compute_metrics(traj.positions, sensing_distance=sensing_distance(args, traj))
    for w in warnings:  # after the checks: an error is the only line when there is one
        warn(w)
    if args.json:
        print(
            json.dumps(
                {
                    "t": (np.arange(len(m)) * traj.dt).tolist(),
                    **{c: m[:, i].tolist() for i, c in enumerate(CHANNELS)},
                }
            )
        )
        return 0
    text = _csv(m, traj.dt)
    if args.output:
        atomic_write(args.output, lambda f: f.write(text.encode()))
    else:
        sys.stdout.write(text)
    return 0


def _csv(m: np.ndarray, dt: float) -> str:
    buf = io.StringIO()
    t = np.arange(len(m))[:, None] * dt
    np.savetxt(
        buf,
        np.hstack([t, m]),
        delimiter=",",
        fmt="%.9g",
        header="t," + ",".join(CHANNELS),
        comments="",
    )
    return buf.getvalue()
