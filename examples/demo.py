"""The main job, end to end, with the command line tool a user would run:

1. draw a random 3-leaf target tree (fixed seed) and simulate a swarm with it;
2. render that swarm as a top-down video;
3. extract the controller from the video alone (track, then search the paper's grammar:
   from a video the extended grammar's windows restart from measured states, and on
   this video it answers a wrong tree; see README, "The extended grammar");
4. extract it from the trajectory file with the default, the extended grammar (the
   simplest tree within seed noise: here a paper tree);
5. write the reports (report.html, figures, result.json) and say where they are.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

from swarmrules.trees import multiset_exact, parse_tree, random_tree, set_jaccard

SEED = 2022
OUT = Path("demo-output")


def swarmrules(*args: str) -> str:
    exe = shutil.which("swarmrules") or str(Path(sys.executable).with_name("swarmrules"))
    done = subprocess.run([exe, *args], capture_output=True, text=True)
    if done.returncode:
        sys.exit(done.stderr.strip() or f"swarmrules {args[0]} failed")
    return done.stdout


def show(result: dict, target, folder: Path) -> None:
    print(f"  extracted tree:  {result['tree']}")
    if result["paper_tree"]:  # a tree of the paper's grammar: compare it with the target
        found = parse_tree(result["paper_tree"])
        exact = "exact" if multiset_exact(found, target) else "no"
        print(f"  match:           {exact} (set Jaccard {set_jaccard(found, target):.2f})")
    else:
        print("  match:           no (a tree beyond the paper's grammar)")
    print(f"  fitness:         {result['fitness']:.4f}")
    print(f"  verdict:         {result['verdict']}")
    print(f"  fidelity:        {result['fidelity']['level']}")
    print(f"  evaluations:     {result['evaluations']} distinct trees simulated")
    print(f"  search time:     {result['seconds']:.2f} s (after compilation)")
    print(f"  report:          {folder / 'report.html'}")


def main() -> None:
    target = random_tree(SEED, 3)
    OUT.mkdir(exist_ok=True)
    observation, video = OUT / "swarm.npz", OUT / "swarm.mp4"
    print(f"target tree:     {target.text}  (seed {SEED})")
    swarmrules("simulate", target.text, "--seed", str(SEED), "-o", str(observation))
    swarmrules("render", str(observation), "-o", str(video))
    print(f"video:           {video}")
    print("from the video (tracked), the paper's grammar:")
    args = ("--json", "--grammar", "paper", "-o", str(OUT))
    show(json.loads(swarmrules("extract", str(video), *args)), target, OUT)
    print("from the trajectory file, the default (extended grammar):")
    extended = OUT / "extended"
    result = json.loads(swarmrules("extract", str(observation), "--json", "-o", str(extended)))
    show(result, target, extended)


if __name__ == "__main__":
    main()
