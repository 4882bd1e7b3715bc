"""Other people's periodic Vicsek simulators (issue 10): pyvicsek 0.3.0 and vicsekerel
1.0.0, fetched from PyPI into the cache (never installed), run with fixed seeds, written
as CSV frame,id,x,y and extracted with `swarmrules extract FILE --fps F --json` as a user
would. Prints the world extract inferred against the simulator's settings, the tree, the
verdict and the fidelity.

    .venv/bin/python benchmarks/vicsek_packages.py -o runs/vicsek
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from swarmrules.observation import Trajectory, write_csv_long
from swarmrules.video import reference_data

# (package, settings, frames per second): the simulators' own units (metres assumed)
RUNS = (
    ("pyvicsek", {"n": 60, "length": 10.0, "speed": 0.3, "noise": 0.3, "reach": 1.0}, 1.0),
    ("vicsekerel", {"n": 40, "size": (6.0, 5.0), "speed": 1.0, "noise": 0.4, "reach": 1.0}, 10.0),
)


def positions(package: str, s: dict, seed: int):
    if package == "pyvicsek":
        pos = reference_data.pyvicsek_run(
            s["n"], s["length"], s["speed"], s["noise"], s["reach"], 150, seed
        )
        return pos, (s["length"], s["length"])
    pos = reference_data.vicsekerel_run(
        s["n"], s["size"], s["speed"], s["noise"], s["reach"], 0.1, 15.0, seed
    )
    return pos, s["size"]


def run(package: str, settings: dict, fps: float, seed: int, folder: Path) -> dict:
    pos, arena = positions(package, settings, seed)
    path = folder / f"{package}.csv"
    write_csv_long(Trajectory(positions=pos, dt=1.0 / fps, arena=arena), path)
    cli = Path(sys.executable).with_name("swarmrules")  # the console script beside python
    # the README's figures are the paper grammar's (the extended one: bench_extended.py)
    cmd = [str(cli), "extract", str(path), "--fps", str(fps), "--grammar", "paper"]
    cmd += ["--json", "-o", str(folder / package)]
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if done.returncode:
        return {"package": package, "error": done.stderr.strip().splitlines()[-1]}
    record = json.loads(done.stdout)
    world = {
        k: v["value"] for k, v in record["world"].items() if isinstance(v, dict) and "how" in v
    }
    return {
        "package": f"{package} {reference_data.PACKAGES[package]}",
        "true": {"arena": list(arena), "speed": settings["speed"], "frames": len(pos)},
        "world": world,
        "tree": record["tree"],
        "verdict": record["verdict"],
        "fidelity": record["fidelity"]["words"],
        "not_reproduced": record["fidelity"].get("not_reproduced"),
        "seconds": record["seconds"],
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=0, help="seed of the simulators (0)")
    p.add_argument("-o", "--output", help="folder for the CSVs and extractions")
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(args.output or tmp)
        folder.mkdir(parents=True, exist_ok=True)
        out = [run(pkg, s, fps, args.seed, folder) for pkg, s, fps in RUNS]
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
