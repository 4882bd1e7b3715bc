"""`swarmrules discriminate -o DIR`: Figure 2, the discrimination power of each metric."""

from __future__ import annotations

import argparse
import csv
import io
import json
from pathlib import Path

from swarmrules.cli.args import positive_int, seed_int
from swarmrules.cli.common import add_sim_options, sim_config, write_json
from swarmrules.cli.outputs import check_output_dir
from swarmrules.observation import atomic_write, locked_folder
from swarmrules.search.memory import check_trajectory

COLUMNS = (
    "channel",
    "auc",
    "same_q1",
    "same_median",
    "same_q3",
    "different_q1",
    "different_median",
    "different_q3",
)


def add_parser(sub) -> None:
    p = sub.add_parser(
        "discriminate",
        help="how well each metric tells a tree's runs from another tree's (Figure 2)",
        description="Per metric channel, the distance between two runs of the same random "
        "tree (different seeds) and between runs of two different random trees; the "
        "probability that a different-tree distance exceeds a same-tree one (AUC). Writes "
        "DIR/discrimination.png, .json and .csv.",
    )
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="output folder")
    p.add_argument("--pairs", type=positive_int, default=100, help="pairs of runs (default 100)")
    p.add_argument("--leaves", type=positive_int, default=3, help="leaves per tree (default 3)")
    p.add_argument("--seed", type=seed_int, default=0, help="random seed (default 0)")
    p.add_argument("--json", action="store_true", help="print the per-channel table as JSON")
    add_sim_options(p)
    p.set_defaults(run=run)


def _csv(rows: list[dict]) -> str:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


OUTPUT_FILES = ("discrimination.json", "discrimination.csv", "discrimination.png")


def run(args: argparse.Namespace) -> int:
    out = check_output_dir(args.output, files=OUTPUT_FILES)
    sim = sim_config(args)
    # three runs per pair are kept, then stacked: six trajectories' worth each
    check_trajectory(sim.ticks + 1, sim.agents, 6 * args.pairs, "this discrimination")
    with locked_folder(out):
        return _run(args, out, sim)


def _run(args: argparse.Namespace, out: Path, sim) -> int:
    from swarmrules.experiments.discrimination import boxplot, discriminate
    from swarmrules.experiments.figures import save_figure

    result = discriminate(args.pairs, args.seed, args.leaves, sim)
    rows = result.table()
    write_json(Path(out) / "discrimination.json", result.to_dict())
    text = _csv(rows)
    atomic_write(out / "discrimination.csv", lambda f: f.write(text.encode()))
    save_figure(boxplot(result).figure, out / "discrimination.png")
    if args.json:
        print(json.dumps({"pairs": args.pairs, "channels": rows}))
        return 0
    print(f"{'channel':15}{'AUC':>7}{'same median':>14}{'different median':>18}")
    for r in rows:
        print(
            f"{r['channel']:15}{r['auc']:7.3f}{r['same_median']:14.3f}{r['different_median']:18.3f}"
        )
    print(f"AUC: probability that a different-tree distance exceeds a same-tree one; in {out}/")
    return 0
