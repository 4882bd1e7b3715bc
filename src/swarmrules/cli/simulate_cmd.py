"""`swarmrules simulate TREE -o OUT.npz`: a trajectory file of a known tree."""

from __future__ import annotations

import argparse
import json

from swarmrules.cli.args import seed_int
from swarmrules.cli.common import add_sim_options, sim_config
from swarmrules.cli.outputs import check_distinct, check_output_file
from swarmrules.cli.render_cmd import add_render_options, render_options, report, write_video
from swarmrules.observation import atomic_path, write_trajectory
from swarmrules.search.memory import check_trajectory
from swarmrules.synthetic import observe
from swarmrules.trees import parse_tree


def add_parser(sub) -> None:
    p = sub.add_parser(
        "simulate",
        help="simulate a tree on every agent and write the trajectory",
        description="Simulate TREE on every agent of a swarm and write a trajectory file "
        "(.npz) holding the true tree and the seed.",
    )
    p.add_argument("tree", help="e.g. 'sequence(aggregation, north_east, random)' or 'A NE R'")
    p.add_argument("-o", "--output", required=True, help="output trajectory file (.npz)")
    p.add_argument("--seed", type=seed_int, default=0, help="random seed (default 0)")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    p.add_argument("--video", metavar="OUT.mp4", help="also render the swarm to this video")
    add_sim_options(p)
    add_render_options(p, standalone=False)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from swarmrules.video.render import check_output
    from swarmrules.video.videoio import sidecar_path

    tree = parse_tree(args.tree)
    config = sim_config(args)
    video = render_options(args, radius=config.radius, seed=args.seed) if args.video else None
    check_output_file(args.output)
    check_trajectory(config.ticks + 1, config.agents, 3, "this simulation")
    if video is not None:  # before anything is written
        check_output(args.video, video)
        check_distinct(args.output, args.video, sidecar_path(args.video))
    traj = observe(tree, config, args.seed)
    # the trajectory file appears only once the video is written too: all or nothing
    with atomic_path(args.output) as tmp:
        write_trajectory(traj, tmp)
        rendered = write_video(traj, args.video, video) if video is not None else None
    summary = {
        "tree": tree.text,
        "seed": args.seed,
        "frames": traj.frames,
        "agents": traj.agents,
        "output": str(args.output),
    }
    if rendered is not None:
        summary["video"] = rendered
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"wrote {args.output}: {tree.text}, {traj.agents} agents, {traj.frames} frames")
        if rendered is not None:
            report(rendered, False)
    return 0
