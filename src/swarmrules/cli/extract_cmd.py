"""`swarmrules extract INPUT`: the behaviour tree that reproduces an observed swarm."""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

from swarmrules import __version__
from swarmrules.cli.args import nonneg_float, nonneg_int, positive_int, seed_int, unit_float
from swarmrules.cli.common import (
    add_input_options,
    add_search_options,
    add_world_options,
    given_world,
    load_trajectory,
    progress_bar,
    search_options,
    warn,
    write_json,
)
from swarmrules.cli.outputs import check_output_dir
from swarmrules.cli.track_cmd import add_track_options, run_tracker, summary_lines, track_options
from swarmrules.config import VIDEO_START_NOISE, SearchConfig
from swarmrules.errors import InputError
from swarmrules.export.extended import to_btcpp_extended, to_dot_extended
from swarmrules.observation import atomic_write, detect_format, locked_folder, write_trajectory
from swarmrules.observation.formats import WORLD_NUMBERS, npz_shape
from swarmrules.report import assess, write_report
from swarmrules.report.confidence import check_seeds
from swarmrules.report.extended import assess_extended, one_run_fidelity
from swarmrules.report.html import EXTENDED_FIGURES
from swarmrules.search.cluster import on_cluster
from swarmrules.search.extended import extract_extended, parse_library
from swarmrules.search.extract import first_batch
from swarmrules.search.gp import GPConfig
from swarmrules.search.memory import check_extraction
from swarmrules.trees.extended import parse_node
from swarmrules.world import extract_in_world
from swarmrules.world.infer import check_fit, infer_world
from swarmrules.world.model import to_model
from swarmrules.world.record import world_rows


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
    g.add_argument("--elitism", type=nonneg_int, help="best trees copied unchanged (default 3)")
    g.add_argument("--tournament", type=positive_int, help="tournament size (default 3)")
    g.add_argument(
        "--crossover",
        type=unit_float,
        help="crossover probability per pair (default 0.5; extended grammar 0.6)",
    )
    g.add_argument(
        "--mutation",
        type=unit_float,
        help="mutation probability per child (default 0.3; extended grammar 0.5)",
    )
    g.add_argument("--seed", type=seed_int, default=0, help="search seed")
    g.add_argument(
        "--start-noise",
        type=nonneg_float,
        default=None,
        metavar="M",
        help="measurement error (m) of the observed first frame: each replicate starts "
        "from a draw around it (default 0 for trajectory files, 0.002 for video)",
    )
    g.add_argument("--top", type=positive_int, default=5, help="alternatives to show")
    g.add_argument(
        "--no-sensing-fit",
        dest="sensing_fit",
        action="store_false",
        help="do not fit the sensing range with the tree nor score the finalists on "
        "fresh runs: one plain search at one body length",
    )
    x = p.add_argument_group("grammar (docs/model.md, The extended grammar)")
    x.add_argument(
        "--grammar",
        choices=("paper", "extended"),
        default=None,
        help="extended (default): nested Sequence/Fallback with conditions, searched by "
        "genetic programming, answered with the simplest tree within seed noise; paper: "
        "a Sequence of --leaves of the nine actions (the default with --search exhaustive)",
    )
    x.add_argument(
        "--actions",
        default=None,
        help="extended: comma list of actions, 'paper' or 'all' (default all)",
    )
    x.add_argument(
        "--conditions",
        default=None,
        help="extended: comma list of conditions, 'none' or 'all' (default all)",
    )
    x.add_argument(
        "--channels",
        default=None,
        help="extended: comma list of metric channels, 'paper' or 'all' (default all 13)",
    )
    x.add_argument(
        "--max-nodes", type=positive_int, default=8, help="extended: tree size limit (nodes)"
    )
    x.add_argument("--max-depth", type=positive_int, default=2, help="extended: tree depth limit")
    x.add_argument(
        "--polish",
        type=nonneg_int,
        default=3,
        help="extended: steepest descent after the GP from the N best trees and the N best "
        "without random (0: none, faster)",
    )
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
        "--scheduler",
        metavar="ADDRESS",
        help="Dask scheduler, e.g. tcp://host:8786: the extraction's batches of runs go to "
        "its workers (the same results as here; docs/model.md, Big swarms)",
    )
    r.add_argument(
        "--confidence-seeds",
        type=positive_int,
        default=16,
        metavar="M",
        help="fresh seed sets for the verdict and the fidelity, at least 2 (default 16)",
    )
    add_input_options(p)
    add_world_options(p)
    add_track_options(p)
    p.set_defaults(run=run)


def search_config(args: argparse.Namespace, *, video: bool = False) -> SearchConfig:
    start_noise = args.start_noise
    if start_noise is None:
        start_noise = VIDEO_START_NOISE if video else 0.0
    return SearchConfig(**search_options(args, start_noise), **ga_options(args), seed=args.seed)


def ga_options(args: argparse.Namespace) -> dict:
    """The GA flags given: each grammar's search keeps its own defaults for the others
    (SearchConfig's for the paper GA, GPConfig's for the genetic programming)."""
    names = ("elitism", "tournament", "crossover", "mutation")
    return {k: getattr(args, k) for k in names if getattr(args, k) is not None}


OUTPUT_FILES = ("result.json", "observation.npz", "tracked.npz", "report.html")
OUTPUT_FILES += ("controller.xml", "tree.dot")  # the extended grammar
OUTPUT_FILES += tuple(f"{name}.png" for name in EXTENDED_FIGURES)


def run(args: argparse.Namespace) -> int:
    args.grammar = grammar(args)
    check_seeds(args.confidence_seeds)  # refused before the search, not after it
    video = Path(args.input).is_file() and detect_format(args.input) == "video"
    search = search_config(args, video=video)
    out = None
    if args.output:
        out = check_output_dir(args.output, inputs=[args.input], files=OUTPUT_FILES)
    with contextlib.ExitStack() as stack:
        if out is not None:  # a second run into the same folder stops here, at once
            stack.enter_context(locked_folder(out))
        if args.scheduler:
            stack.enter_context(_cluster(args.scheduler))
        return _run(args, search, video, out)


@contextlib.contextmanager
def _cluster(address: str):
    """The block's batches on the Dask cluster at ``address`` (search.cluster); an
    unreachable scheduler or one without workers is an InputError before any work."""
    from swarmrules.experiments.runner import connect, dask_timeout, quiet_dask

    with quiet_dask(False):
        client = connect(address, dask_timeout())
        try:
            with on_cluster(client, address):
                yield
        finally:
            with contextlib.suppress(Exception):
                client.close(timeout=2)


def check_memory(frames: int, agents: int, search: SearchConfig, args) -> None:
    """Refuse, before the search, an extraction of ``frames`` ticks that the memory
    budget cannot hold."""
    check_extraction(
        frames,
        agents,
        search.replicates,
        first_batch(search),
        alternatives=args.alternatives,
        seeds=args.confidence_seeds,
    )


def _check_npz_memory(args: argparse.Namespace, search: SearchConfig) -> None:
    """From a swarmrules .npz's headers alone: refuse an extraction that cannot fit even
    at the given --tick, or at one frame per tick when the tick is still to be inferred
    (an upper bound: the message suggests a longer --tick)."""
    shape = npz_shape(args.input)
    if shape is None:
        return
    frames, agents, dt = shape
    if args.tick and dt and dt < args.tick:  # it is resampled onto the tick first
        frames = int((frames - 1) * dt / args.tick + 1e-9) + 1
    check_memory(frames, agents, search, args)


def grammar(args: argparse.Namespace) -> str:
    """The grammar searched: extended unless asked, or implied by an exhaustive search
    (it enumerates the paper's Sequences)."""
    if args.grammar == "extended" and args.search == "exhaustive":
        raise InputError("--search exhaustive enumerates the paper grammar: use --grammar paper")
    return args.grammar or ("paper" if args.search == "exhaustive" else "extended")


def _run(args, search: SearchConfig, video: bool, out: Path | None) -> int:
    tracking = None
    if video and args.radius and args.arena and args.count:
        check_fit(args.count, args.radius, tuple(args.arena), "m")  # before tracking
    if video:
        # a video: track it first (every frame; extract resamples onto the tick itself)
        tracked = run_tracker(args.input, track_options(args))
        traj, tracking = tracked.trajectory, tracked.summary
        sys.stderr.write("\n".join(summary_lines(tracking)) + "\n")
    else:
        _check_npz_memory(args, search)  # seconds, before the file is read
        traj = load_trajectory(args)
    given = given_world(args, traj)
    run = _run_extended if args.grammar == "extended" else _run_paper
    record, judged, world = run(args, search, traj, given)
    record |= {
        "input": str(args.input),
        "true_tree": traj.tree,
        "world": world.to_dict(),
        "robot": world.robot_settings(),
        "versions": {"swarmrules": __version__, "python": platform.python_version()},
    }
    record |= judged.confidence.to_dict()
    if tracking is not None:
        record["tracking"] = tracking
    if out:
        saved = _placed(traj, world)
        _write_outputs(out, saved, record, None if args.no_report else judged)
    if args.json:
        print(json.dumps({k: v for k, v in record.items() if k != "history"}))
    else:
        _print_text(record, out)
    return 0


def _verdict_bar(args, assess_fn, result, obs):
    with progress_bar(args.confidence_seeds, "verdict") as bar:
        return assess_fn(
            result,
            obs,
            alternatives=args.alternatives,
            seeds=args.confidence_seeds,
            progress=bar.update,
        )


def _run_paper(args, search: SearchConfig, traj, given):
    """The paper's grammar: the world inferred and the sensing range fitted with the
    tree (``extract_in_world``), then the verdict. Returns (record, assessment, world)."""
    total = 1 if search.method == "exhaustive" else search.generations
    with progress_bar(total, "extract") as bar:
        found = extract_in_world(
            traj,
            search,
            given,
            progress=lambda *_: bar.update(),
            fit=args.sensing_fit,
            check=lambda obs, _sim: check_memory(obs.frames, obs.agents, search, args),
        )
    result, obs = found.result, found.obs
    for w in result.warnings:
        warn(w)
    start = time.perf_counter()
    judged = _verdict_bar(args, assess, result, obs)
    verdict_seconds = time.perf_counter() - start
    record = {"grammar": "paper"} | result.to_dict(top=args.top)
    record["paper_tree"] = record["tree"]  # as the extended grammar's record says it
    record["timings"] = {
        "infer_world": found.infer_seconds,
        "total": result.seconds,  # the search, the world and the sensing fit
        "verdict": verdict_seconds,  # the fresh seed sets, the fidelity and its run
    }
    return record, judged, found.world


def _run_extended(args, search: SearchConfig, traj, given):
    """The extended grammar: the world inferred as for the paper grammar, genetic
    programming over the chosen library, then the same verdict and fidelity. The
    sensing range is not fitted: the extended actions' ranges are tree parameters."""
    actions, conditions = parse_library(args.actions, args.conditions)
    gp = GPConfig(
        actions=actions,
        conditions=conditions,
        max_size=args.max_nodes,
        max_depth=args.max_depth,
        population=max(search.population, 2),
        generations=search.generations,
        **ga_options(args),
    )
    start = time.perf_counter()
    world, ticked, warnings = infer_world(traj, given)
    obs, sim = to_model(world, ticked)
    infer_seconds = time.perf_counter() - start
    check_memory(obs.frames, obs.agents, search, args)
    with progress_bar(gp.generations, "extract") as bar:
        result = extract_extended(
            obs,
            search,
            sim,
            gp,
            args.channels,
            polish=args.polish,
            progress=lambda *_: bar.update(),
        )
    for w in warnings + result.warnings:
        warn(w)
    judged = _verdict_bar(args, assess_extended, result, obs)
    one_run = one_run_fidelity(result, obs, seeds=args.confidence_seeds)
    if world.sensing.confidence != "exact":
        world = world.with_sensing(world.sensing.value, SENSING_NOT_FITTED, "none")
    paper = result.paper_tree
    record = result.to_dict(top=args.top) | {
        "paper_tree": None if paper is None else paper.text,
        "leaves": None if paper is None else paper.names,
        "codes": None if paper is None else paper.codes,
        "timings": {"infer_world": infer_seconds, "total": time.perf_counter() - start},
        "fidelity_one_run": one_run.to_dict(),
    }
    return record, judged, world


SENSING_NOT_FITTED = (
    "not fitted (extended grammar: ranges are the trees' parameters; `separation` "
    "senses at the default, one body length)"
)


def _placed(traj, world):
    """The observation in its inferred arena (south-west corner at the origin) with its
    world settings, so that `extract observation.npz` runs in the same world."""
    pos = traj.positions - np.asarray(world.origin)
    if world.boundary.value == "periodic":
        pos = np.mod(pos, np.asarray(world.arena.value))
    arena = tuple(world.arena.value)
    return dataclasses.replace(traj, positions=pos, arena=arena, world=_world_settings(world))


def _world_settings(world) -> dict:
    """The world as a swarmrules .npz stores it, so `extract observation.npz` runs in
    the same world (in the file's units)."""
    out = {name: float(getattr(world, name).value) for name in WORLD_NUMBERS}
    return out | {"boundary": str(world.boundary.value)}


def _write_outputs(out: Path, traj, record: dict, judged=None) -> None:
    write_trajectory(traj, out / "observation.npz")
    if "tracking" in record:
        write_trajectory(traj, out / "tracked.npz")  # the video's tracked trajectory
    write_json(out / "result.json", record)
    if record["grammar"] == "extended":
        tree = parse_node(record["tree"])
        atomic_write(out / "controller.xml", lambda f: f.write(to_btcpp_extended(tree).encode()))
        atomic_write(out / "tree.dot", lambda f: f.write(to_dot_extended(tree).encode()))
    if judged is not None:  # after result.json: a failing figure must not lose the result
        record["report"] = str(write_report(out, judged, record))


def _print_text(record: dict, out: Path | None) -> None:
    extended = record["grammar"] == "extended"
    if record["true_tree"]:
        print(f"true tree:      {record['true_tree']}")
    if extended:
        print(f"extracted tree: {record['tree']}  (the simplest within seed noise)")
        if record["paper_tree"]:
            print(f"paper notation: {record['codes']}  (a tree of the paper's grammar)")
        print(f"best tree:      {record['best_tree']}  score {record['best_fitness']:.4f}")
    else:
        print(f"extracted tree: {record['tree']}")
    noise = f"   seed noise {record['seed_noise']:.4f}" if extended else ""
    print(
        f"fitness {record['fitness']:.4f}{noise}   {record['evaluations']} distinct trees "
        f"simulated   {record['seconds']:.2f} s"
    )
    if extended:
        print("fit against complexity:")
        for row in record["fit_by_size"]:
            print(f"  {row['complexity']:3d}  {row['fitness']:9.4f}  {row['tree']}")
    print("closest alternatives:")
    for alt in [a for a in record["ranking"] if a["tree"] != record["tree"]][
        : len(record["ranking"]) - 1
    ]:
        print(f"  {alt['fitness']:9.4f}  {alt['tree']}")
    print(f"verdict:        {record['verdict']} ({record['verdict_explanation']})")
    print(f"fidelity:       {record['fidelity']['words']}")
    if extended:
        print(f"  one run:      {record['fidelity_one_run']['words']}")
    print("world:")
    for name, value, confidence, how in world_rows(record["world"]):
        print(f"  {name:15s} {value:24s} {confidence:7s} {how}")
    if out:
        print(f"results in {out}/")
    if record.get("report"):
        print(f"report:         {record['report']}")
