"""`swarmrules export RESULT --format FMT [-o FILE]`: the tree in a format robots run."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from swarmrules.cli.args import positive_float
from swarmrules.cli.outputs import check_output_file
from swarmrules.config import SimConfig
from swarmrules.errors import InputError
from swarmrules.export import FORMATS, SUFFIXES, export_tree, load_source
from swarmrules.observation import atomic_write


def add_parser(sub) -> None:
    p = sub.add_parser(
        "export",
        help="export a tree to BehaviorTree.CPP XML, py_trees, Graphviz dot or JSON",
        description="Export the tree of RESULT: an extraction's result.json, a tree in "
        "swarmrules JSON, a BehaviorTree.CPP XML file, or a tree in text form such as "
        "'sequence(aggregation, random)'.",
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
        "--sensing-distance",
        type=positive_float,
        metavar="M",
        help="pytrees: centre distance sensed by separation (default: the result's "
        "simulation, else 1.0 m)",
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
    """--sensing-distance overrides the result's; perception comes from the result."""
    if distance is None:
        return sim
    return distance, sim.perception_range if sim else math.inf


def run(args: argparse.Namespace) -> int:
    fmt = choose_format(args.format, args.output)
    if args.output:
        check_output_file(args.output, inputs=[args.result])
    source = load_source(args.result)
    text = export_tree(source.tree, fmt, _sensing(args.sensing_distance, source.sim))
    if args.output:
        atomic_write(args.output, lambda f: f.write(text.encode("utf-8")))
        print(f"wrote {args.output} ({fmt}): {source.tree.text}")
    else:
        sys.stdout.write(text)
    return 0
