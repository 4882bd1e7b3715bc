"""`swarmrules metrics INPUT [-o OUT.csv]`: the nine metric channels of a trajectory."""

from __future__ import annotations

import argparse
import io
import json
import sys

import numpy as np

from swarmrules.cli.common import add_input_options, load_trajectory, warn
from swarmrules.config import SimConfig
from swarmrules.metrics import CHANNELS, compute_metrics
from swarmrules.observation import atomic_write, clean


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
        "--sensing-distance",
        type=float,
        default=SimConfig().sensing_distance,
        help="centre distance for local density (default 1.0 m)",
    )
    add_input_options(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    traj, warnings = clean(load_trajectory(args))
    for w in warnings:
        warn(w)
    m = compute_metrics(traj.positions, sensing_distance=args.sensing_distance)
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
