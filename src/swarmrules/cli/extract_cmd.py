"""`swarmrules extract INPUT`: the behaviour tree that reproduces an observed swarm."""

from __future__ import annotations

import argparse
import json
import platform
import sys
from pathlib import Path

from swarmrules import __version__
from swarmrules.cli.args import nonneg_float, nonneg_int, positive_int, seed_int, unit_float
from swarmrules.cli.common import (
    add_input_options,
    add_search_options,
    add_sim_options,
    load_trajectory,
    progress_bar,
    search_options,
    sim_config,
    warn,
    write_json,
)
from swarmrules.cli.outputs import check_output_dir
from swarmrules.cli.track_cmd import add_track_options, run_tracker, summary_lines, track_options
from swarmrules.config import VIDEO_START_NOISE, SearchConfig
from swarmrules.observation import detect_format, locked_folder, write_trajectory
from swarmrules.observation.formats import npz_shape
from swarmrules.report import assess, write_report
from swarmrules.search import extract
from swarmrules.search.extract import first_batch
from swarmrules.search.memory import check_extraction


def add_parser(sub) -> None:
    p = sub.add_parser(
        "extract",
        help="extract the behaviour tree of an observed swarm",
        description="Search for the behaviour tree whose simulated swarm best reproduces "
        "the swarm metrics of INPUT.",
    )
    p.add_argument("input", help="trajectory file (.npz, .csv, idtracker.ai .npy) or a video")
    p.add_argument(
        "-o", "--output", help="output folder (result.json, observation.npz, tracked.npz)"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    g = add_search_options(p)
    g.add_argument("--elitism", type=nonneg_int, default=3)
    g.add_argument("--tournament", type=positive_int, default=3)
    g.add_argument("--crossover", type=unit_float, default=0.5)
    g.add_argument("--mutation", type=unit_float, default=0.3)
    g.add_argument("--seed", type=seed_int, default=0, help="search seed (default 0)")
    g.add_argument(
        "--start-noise",
        type=nonneg_float,
        default=None,
        metavar="M",
        help="measurement error (m) of the observed first frame: each replicate starts "
        "from a draw around it (default 0 for trajectory files, 0.002 for video)",
    )
    g.add_argument("--top", type=positive_int, default=5, help="alternatives to show")
    r = p.add_argument_group("report and confidence")
    r.add_argument("--no-report", action="store_true", help="no report.html or figures in -o")
    r.add_argument(
        "--alternatives",
        type=positive_int,
        default=5,
        metavar="K",
        help="best distinct trees re-simulated on fresh seeds for the verdict (default 5)",
    )
    r.add_argument(
        "--confidence-seeds",
        type=positive_int,
        default=16,
        metavar="M",
        help="fresh seed sets for the verdict and the fidelity, at least 2 (default 16)",
    )
    add_input_options(p)
    add_sim_options(p, world=False)
    add_track_options(p)
    p.set_defaults(run=run)


def search_config(args: argparse.Namespace, *, video: bool = False) -> SearchConfig:
    start_noise = args.start_noise
    if start_noise is None:
        start_noise = VIDEO_START_NOISE if video else 0.0
    return SearchConfig(
        **search_options(args, start_noise),
        elitism=args.elitism,
        tournament=args.tournament,
        crossover=args.crossover,
        mutation=args.mutation,
        seed=args.seed,
    )


FIGURES = ("tree", "snapshots", "learning_curve", "metrics", "alternatives")  # report/html.py
OUTPUT_FILES = ("result.json", "observation.npz", "tracked.npz", "report.html")
OUTPUT_FILES += tuple(f"{name}.png" for name in FIGURES)


def run(args: argparse.Namespace) -> int:
    video = Path(args.input).is_file() and detect_format(args.input) == "video"
    search, sim = search_config(args, video=video), sim_config(args)
    if not args.output:
        return _run(args, search, sim, video, None)
    out = check_output_dir(args.output, inputs=[args.input], files=OUTPUT_FILES)
    with locked_folder(out):  # a second run into the same folder stops here, at once
        return _run(args, search, sim, video, out)


def check_memory(
    frames: int, agents: int, dt: float, search: SearchConfig, sim, args: argparse.Namespace
) -> None:
    """Refuse, before the search, an extraction the memory budget cannot hold."""
    if dt < sim.tick:  # it is resampled onto the tick first
        frames = int((frames - 1) * dt / sim.tick + 1e-9) + 1
    check_extraction(
        frames,
        agents,
        search.replicates,
        first_batch(search),
        alternatives=args.alternatives,
        seeds=args.confidence_seeds,
    )


def _run(args, search: SearchConfig, sim, video: bool, out: Path | None) -> int:
    tracking = None
    if video:
        # a video: track it first (every frame; extract resamples onto the tick itself)
        tracked = run_tracker(args.input, track_options(args))
        traj, tracking = tracked.trajectory, tracked.summary
        sys.stderr.write("\n".join(summary_lines(tracking)) + "\n")
    else:
        shape = npz_shape(args.input)  # seconds before the file is read
        if shape is not None:
            check_memory(shape[0], shape[1], shape[2] or sim.tick, search, sim, args)
        traj = load_trajectory(args)
    check_memory(traj.frames, traj.agents, traj.dt, search, sim, args)
    total = 1 if search.method == "exhaustive" else search.generations
    with progress_bar(total, "extract") as bar:
        result = extract(traj, search, sim, progress=lambda *_: bar.update())
    for w in result.warnings:
        warn(w)
    judged = assess(result, traj, alternatives=args.alternatives, seeds=args.confidence_seeds)
    record = result.to_dict(top=args.top) | {
        "input": str(args.input),
        "true_tree": traj.tree,
        "versions": {"swarmrules": __version__, "python": platform.python_version()},
    }
    record |= judged.confidence.to_dict()
    if tracking is not None:
        record["tracking"] = tracking
    if out:
        _write_outputs(out, traj, record, None if args.no_report else judged)
    if args.json:
        print(json.dumps({k: v for k, v in record.items() if k != "history"}))
    else:
        _print_text(record, out)
    return 0


def _write_outputs(out: Path, traj, record: dict, judged=None) -> None:
    write_trajectory(traj, out / "observation.npz")
    if "tracking" in record:
        write_trajectory(traj, out / "tracked.npz")  # the video's tracked trajectory
    write_json(out / "result.json", record)
    if judged is not None:  # after result.json: a failing figure must not lose the result
        record["report"] = str(write_report(out, judged, record))


def _print_text(record: dict, out: Path | None) -> None:
    if record["true_tree"]:
        print(f"true tree:      {record['true_tree']}")
    print(f"extracted tree: {record['tree']}")
    print(
        f"fitness {record['fitness']:.4f}   {record['evaluations']} distinct trees simulated"
        f"   {record['seconds']:.2f} s"
    )
    print("closest alternatives:")
    for alt in record["ranking"][1:]:
        print(f"  {alt['fitness']:9.4f}  {alt['tree']}")
    print(f"verdict:        {record['verdict']} ({record['verdict_explanation']})")
    print(f"fidelity:       {record['fidelity']['words']}")
    if out:
        print(f"results in {out}/")
    if record.get("report"):
        print(f"report:         {record['report']}")
