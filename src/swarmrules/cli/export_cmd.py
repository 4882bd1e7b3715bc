"""`swarmrules export RESULT --format FMT [-o FILE]`: the tree in a format robots run."""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path

from swarmrules.cli.args import Deprecated, positive_float
from swarmrules.cli.outputs import check_output_file
from swarmrules.config import SimConfig
from swarmrules.errors import InputError
from swarmrules.export import FORMATS, SUFFIXES, export_tree, load_source
from swarmrules.observation import atomic_write
from swarmrules.trees.extended import Node


def add_parser(sub) -> None:
    p = sub.add_parser(
        "export",
        help="export a tree to BehaviorTree.CPP XML, py_trees, Graphviz dot or JSON",
        description="Export the tree of RESULT: an extraction's result.json (also from "
        "--grammar extended), a tree in swarmrules JSON, a BehaviorTree.CPP XML file, or a "
        "tree in text form such as 'sequence(aggregation, random)' or "
        "'fallback(sequence(near_wall[1], avoid_walls[1]), alignment[2])'.",
    )
    p.add_argument("result", metavar="RESULT", help="result.json, tree file, or tree text")
    p.add_argument(
        "--format",
        choices=FORMATS,
        help="btcpp (BehaviorTree.CPP v4 XML), pytrees (a runnable py_trees script), "
        "json (swarmrules JSON) or dot (Graphviz); default: from the -o suffix "
        "(.xml, .py, .json, .dot/.gv)",
    )
    p.add_argument("-o", "--output", metavar="FILE", help="write here instead of stdout")
    p.add_argument(
        "--sensing",
        type=positive_float,
        metavar="LENGTH",
        help="sensing range of separation, body edge to body edge, in the result's length"
        " unit (default: the result's world, else 0.5 m)",
    )
    p.add_argument(
        "--radius",
        type=positive_float,
        metavar="LENGTH",
        help="agent body radius, in the result's length unit (default: the result's world,"
        " else 0.25 m)",
    )
    p.add_argument(
        "--sensing-distance",
        type=positive_float,
        action=Deprecated,
        new="--sensing (edge to edge) and --radius",
    )
    p.set_defaults(run=run)


def choose_format(fmt: str | None, output: str | None) -> str:
    """The --format given, else the one the output file's suffix names."""
    if fmt:
        return fmt
    suffix = Path(output).suffix.lower() if output else ""
    if suffix in SUFFIXES:
        return SUFFIXES[suffix]
    raise InputError(f"give --format ({', '.join(FORMATS)})")


def _sensing(distance: float | None, sim: SimConfig | None):
    """A centre distance overrides the result's; perception comes from the result."""
    if distance is None:
        return sim
    return distance, sim.perception_range if sim else math.inf


def _robot(args: argparse.Namespace, robot: dict | None) -> dict | None:
    """The result's world with --sensing/--radius applied."""
    if robot is None or (args.sensing is None and args.radius is None):
        return robot
    changed = {"sensing": args.sensing, "radius": args.radius}
    return robot | {k: v for k, v in changed.items() if v is not None}


def _distance(args: argparse.Namespace, robot: dict | None) -> float | None:
    """Separation's centre distance from the flags (the world has it otherwise)."""
    if args.sensing_distance is not None:
        return args.sensing_distance
    if robot is not None or (args.sensing is None and args.radius is None):
        return None
    defaults = SimConfig()
    sensing = defaults.sensing if args.sensing is None else args.sensing
    radius = defaults.radius if args.radius is None else args.radius
    return sensing + 2 * radius


def _extended_world(args: argparse.Namespace, sim: SimConfig | None, robot: dict | None):
    """An extended tree's SimConfig (the result's, else the default) with --sensing and
    --radius applied when there is no observed world (which takes them otherwise)."""
    sim = sim or SimConfig()
    if robot is not None:
        return sim
    changed = {"sensing": args.sensing, "radius": args.radius}
    sim = dataclasses.replace(sim, **{k: v for k, v in changed.items() if v is not None})
    if args.sensing_distance is not None:  # centre to centre
        if args.sensing_distance < 2 * sim.radius:
            raise InputError("--sensing-distance is below two body radii")
        sim = dataclasses.replace(sim, sensing=args.sensing_distance - 2 * sim.radius)
    return sim


def run(args: argparse.Namespace) -> int:
    fmt = choose_format(args.format, args.output)
    if args.output:
        check_output_file(args.output, inputs=[args.result])
    source = load_source(args.result)
    robot = _robot(args, source.robot)
    if isinstance(source.tree, Node):
        sensing = _extended_world(args, source.sim, robot)
    else:
        sensing = _sensing(_distance(args, robot), source.sim)
    text = export_tree(source.tree, fmt, sensing, robot)
    if args.output:
        atomic_write(args.output, lambda f: f.write(text.encode("utf-8")))
        print(f"wrote {args.output} ({fmt}): {source.tree.text}")
    else:
        sys.stdout.write(text)
    return 0
