"""`swarmrules snapshots OBS RESULT -o FIG.png`: Figure 4, original and extracted swarms."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from swarmrules.cli.args import nonneg_float, seed_int
from swarmrules.cli.common import add_input_options, load_trajectory, warn
from swarmrules.cli.outputs import check_output_file
from swarmrules.config import SimConfig
from swarmrules.errors import InputError
from swarmrules.trees import Tree, parse_tree


def add_parser(sub) -> None:
    p = sub.add_parser(
        "snapshots",
        help="draw the observed swarm (red) and the extracted one (green) at a few times",
        description="Re-simulate the extracted tree from the observation's first frame and "
        "draw both swarms at the chosen times, with both trees.",
    )
    p.add_argument("obs", help="the observation (trajectory file)")
    p.add_argument(
        "result",
        help="the extraction: result.json of 'extract -o', a benchmark record, or a tree",
    )
    p.add_argument("-o", "--output", required=True, help="output image (.png)")
    p.add_argument(
        "--times",
        type=nonneg_float,
        nargs="+",
        default=[0.0, 20.0, 40.0],
        help="times to draw, seconds from the start (default 0 20 40)",
    )
    p.add_argument("--seed", type=seed_int, default=0, help="headings seed of the re-run")
    add_input_options(p)
    p.set_defaults(run=run)


def _sim_from(data: dict) -> SimConfig:
    sim = dict(data.get("sim") or {})
    if not sim:
        return SimConfig()
    if sim.get("perception_range") is None:
        sim["perception_range"] = math.inf
    sim["arena"] = tuple(sim.get("arena", (8.0, 8.0)))
    try:
        return SimConfig(**sim)
    except TypeError as exc:
        raise InputError(f"the result's simulation settings are not readable: {exc}") from None


def read_result(text: str) -> tuple[Tree, Tree | None, SimConfig]:
    """(extracted tree, true tree if the result names it, simulation settings)."""
    path = Path(text)
    if not path.is_file():
        return parse_tree(text), None, SimConfig()
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"cannot read {path}: {exc}") from None
    except RecursionError:  # json recurses once per level of nesting
        raise InputError(f"cannot read {path}: the JSON is nested too deeply") from None
    if not isinstance(data, dict) or not isinstance(data.get("tree"), str):
        raise InputError(f"{path} holds no extracted tree (a 'tree' field)")
    truth = data.get("true_tree") or data.get("target")
    return parse_tree(data["tree"]), parse_tree(truth) if truth else None, _sim_from(data)


def run(args: argparse.Namespace) -> int:
    from swarmrules.experiments.figures import save_figure
    from swarmrules.experiments.snapshots import snapshot_figure

    out = Path(args.output)
    if out.suffix.lower() != ".png":
        raise InputError(f"output {out} must be a .png file")
    check_output_file(out, inputs=[args.obs, args.result])
    extracted, truth, sim = read_result(args.result)
    obs = load_trajectory(args, args.obs)
    if obs.tree:  # the red swarm is the observation: its own tree names it
        own = parse_tree(obs.tree)
        if truth is not None and truth.canonical != own.canonical:
            warn(f"the result's true tree {truth.text} is not the observation's {own.text}")
        truth = own
    fig = snapshot_figure(obs, extracted, times=args.times, sim=sim, seed=args.seed, original=truth)
    save_figure(fig, out)
    print(
        f"wrote {out}: original {truth.text if truth else '(unknown)'} in red, "
        f"extracted {extracted.text} in green"
    )
    return 0
