"""`swarmrules benchmark -o DIR`: the paper's evaluation, resumable, local or on Dask."""

from __future__ import annotations

import argparse
import importlib
import json
import threading

from swarmrules.cli.args import positive_int, seed_int
from swarmrules.cli.common import (
    add_search_options,
    add_sim_options,
    progress_bar,
    search_options,
    sim_config,
)
from swarmrules.cli.outputs import check_output_dir
from swarmrules.config import SearchConfig
from swarmrules.errors import InputError
from swarmrules.observation import locked_folder
from swarmrules.search.extract import first_batch
from swarmrules.search.memory import check_extraction


def add_parser(sub) -> None:
    p = sub.add_parser(
        "benchmark",
        help="reproduce the paper's evaluation on random target trees",
        description="Draw random target trees (cancelling pairs redrawn), simulate each "
        "from its own random start, extract its tree and compare it with the truth. One "
        "record per target is saved in DIR as soon as it is done: run the same command "
        "again to resume; a finished folder is summarised again without computing.",
    )
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="results folder")
    p.add_argument("--json", action="store_true", help="print one JSON summary on stdout")
    p.add_argument("--targets", type=positive_int, default=100, help="targets (default 100)")
    p.add_argument("--seed", type=seed_int, default=0, help="benchmark seed (default 0)")
    p.add_argument(
        "--from",
        dest="source",
        choices=("trajectory", "video"),
        default="trajectory",
        help="observe the simulated trajectory, or a video of it tracked back",
    )
    add_search_options(p)
    r = p.add_argument_group("where to run").add_mutually_exclusive_group()
    r.add_argument("--workers", type=positive_int, help="local processes (default: one per core)")
    r.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="Dask scheduler, e.g. tcp://host:8786; the run stops when it has no worker, or"
        " does not answer, for SWARMRULES_DASK_TIMEOUT seconds (default 60)",
    )
    p.add_argument("--batch", type=positive_int, help="targets per task (default: automatic)")
    p.add_argument(
        "--verbose",
        action="store_true",
        help="let Dask log to stderr (default: only swarmrules' own lines)",
    )
    add_sim_options(p)
    p.set_defaults(run=run)


def benchmark_config(args: argparse.Namespace):
    from swarmrules.experiments.targets import BenchmarkConfig

    search = SearchConfig(**search_options(args))
    return BenchmarkConfig(
        targets=args.targets,
        seed=args.seed,
        source=args.source,
        search=search,
        sim=sim_config(args),
    )


def _import_in_background(module: str) -> None:
    # matplotlib takes ~0.5 s to import; the main thread mostly waits on workers meanwhile
    threading.Thread(target=importlib.import_module, args=(module,), daemon=True).start()


def run(args: argparse.Namespace) -> int:
    from swarmrules.experiments.runner import quiet_dask
    from swarmrules.experiments.store import OUTPUT_FILES

    out = check_output_dir(args.output, files=OUTPUT_FILES)
    config = benchmark_config(args)
    check_memory(config)
    with locked_folder(out), quiet_dask(args.verbose):
        return _run(args, config)


def check_memory(config) -> None:
    """Refuse, before any target, a benchmark whose extractions cannot fit the budget."""
    search, sim = config.search, config.sim
    check_extraction(
        sim.ticks + 1,
        sim.agents,
        search.replicates,
        first_batch(search),
        alternatives=0,
        what="each target's extraction",
    )


def _run(args: argparse.Namespace, config) -> int:
    from swarmrules.experiments.runner import run_benchmark

    _import_in_background("swarmrules.experiments.figures")
    bar = None

    def start(n: int) -> None:
        nonlocal bar
        bar = progress_bar(n, "benchmark")

    def done(record: dict) -> None:
        bar.update()
        bar.set_postfix_str(f"last J={record['set_jaccard']:.2f}", refresh=False)

    try:
        report = run_benchmark(
            config,
            args.output,
            workers=args.workers,
            scheduler=args.scheduler,
            batch=args.batch,
            on_start=start,
            on_record=done,
        )
    finally:
        if bar is not None:
            bar.close()
    summary = write_outputs(report)
    extra = {
        "leaves": config.search.leaves,
        "protocol": config.search.protocol,
        "score": config.search.score,
        "replicates": config.search.replicates,
        "search": config.search.method,
        "novelty": config.search.novelty,
        "source": config.source,
        "computed": report.computed,
        "mean_multiset_jaccard": summary["mean_multiset_jaccard"],
        "output": str(args.output),
    }
    if args.json:
        from swarmrules.experiments.summary import json_summary

        print(json.dumps(json_summary(summary, extra)))
    else:
        print_text(summary, config, report)
    return 0


def write_outputs(report) -> dict:
    """summary.json, records.csv and the figures; returns the summary."""
    from swarmrules.experiments.figures import write_figures
    from swarmrules.experiments.summary import action_table, records_csv, summarise

    store = report.store
    records = store.sorted_records()
    if not records:
        raise InputError(f"{store.root} holds no finished target yet")
    summary = summarise(records, report.seconds)
    store.write_output(
        "summary.json",
        {
            "summary": summary,
            "complete": store.complete,
            "config": store.config.to_dict(),
            "actions": action_table(records),
        },
    )
    store.write_output("records.csv", records_csv(records))
    write_figures(store.root, records, store.config.search.leaves)
    return summary


def print_text(summary: dict, config, report) -> None:
    from swarmrules.experiments.summary import format_table

    s = config.search
    title = (
        f"{summary['targets']} targets, {s.leaves} leaves, {s.method} "
        f"(population {s.population}, generations {s.generations}"
        f"{'' if s.novelty else ', no novelty'}), protocol {s.protocol}, "
        f"score {s.score} x{s.replicates}, from {config.source}, seed {config.seed}"
    )
    print(format_table(summary, s.leaves, title))
    if not report.store.complete:
        print(f"{len(report.store.pending)} targets still to compute: run again to resume")
    kept = summary["targets"] - report.computed
    print(f"results in {report.store.root}/ ({report.computed} computed now, {kept} kept)")
