"""Verification, not a speed figure: the tracker's output is bit for bit as before.

Tracks a set of videos with the code of a git revision (``--base``, default ``main``; its
``src`` is unpacked into a temporary folder and run in a subprocess, as in
``verify_walls.py``) and with the working tree, and compares with ``np.array_equal`` the
raw tracked pixels, the trajectory in metres, the headings and the summary (less its
timings)::

    .venv/bin/python benchmarks/verify_tracking.py --base 50ac1e7

Videos: idtracker.ai's test_B.avi (all 508 frames, ``count=8``) and test_A.avi (the
first 300, ``count=8``) when the wheels can be fetched; the project's synthetic fish
footage (seeds 0 and 1, ``count=8``); a rendered swarm of 20 agents tracked without any
option and with ``count=20``. Exits 1 when any differs.
"""

from __future__ import annotations

import json
import pickle
import sys
import tempfile
from pathlib import Path

import numpy as np

from verify_walls import base_parser, run_base

TIMINGS = {"seconds", "first_pass_seconds", "frames_per_second"}
PX = {"scale": 1000.0}  # px/m for footage without a calibration: any scale will do


def make_cases(folder: Path) -> list[dict]:
    """The videos (written into ``folder``) and the options each is tracked with."""
    from swarmrules.config import SimConfig
    from swarmrules.synthetic import observe
    from swarmrules.trees import parse_tree
    from swarmrules.video import RenderOptions, render_video
    from swarmrules.video.reference_data import fetch_member
    from swarmrules.video.synthetic_footage import make_footage

    cases = []
    try:
        b, a = fetch_member("test_B.avi"), fetch_member("test_A.avi")
        cases += [
            {"name": "test_B", "video": str(b), "opts": {"count": 8, **PX}},
            {"name": "test_A", "video": str(a), "opts": {"count": 8, **PX, "max_frames": 300}},
        ]
    except OSError as exc:
        print(f"(idtracker.ai's clips left out: {exc})")
    for seed in (0, 1):
        path = folder / f"fish{seed}.mp4"
        make_footage(path, seed=seed, frames=200)
        cases.append({"name": f"fish seed {seed}", "video": str(path), "opts": {"count": 8, **PX}})
    traj = observe(parse_tree("sequence(separation, random, random)"), SimConfig(ticks=30), 1)
    swarm = folder / "swarm.mp4"
    render_video(traj, swarm, RenderOptions(seed=1, noise=5.0))
    cases.append({"name": "rendered swarm", "video": str(swarm), "opts": {}})
    cases.append({"name": "rendered swarm, count", "video": str(swarm), "opts": {"count": 20}})
    return cases


def run_cases(cases_path: Path, target: Path) -> None:
    """Track the cases saved at ``cases_path`` with the importable swarmrules."""
    from swarmrules.video import TrackOptions, track_video

    out = []
    for case in json.loads(cases_path.read_text()):
        r = track_video(case["video"], TrackOptions(**case["opts"]))
        summary = {k: v for k, v in r.summary.items() if k not in TIMINGS}
        out.append(
            {
                "pixels": r.pixels,
                "metres": r.trajectory.positions,
                "headings": r.trajectory.headings,
                "summary": json.dumps(summary, sort_keys=True, default=str),
            }
        )
    target.write_bytes(pickle.dumps(out))


def _same(a, b) -> bool:
    if a is None or b is None:
        return a is None and b is None
    if isinstance(a, str):
        return a == b
    return a.shape == b.shape and np.array_equal(a, b, equal_nan=True)


def main() -> None:
    args = base_parser(__doc__).parse_args()
    if args.run:
        run_cases(*args.run)
        return
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cases = make_cases(tmp)
        (tmp / "cases.json").write_text(json.dumps(cases))
        run_base(args.base, __file__, tmp / "cases.json", tmp / "before", tmp)
        run_cases(tmp / "cases.json", tmp / "after")
        before = pickle.loads((tmp / "before").read_bytes())
        after = pickle.loads((tmp / "after").read_bytes())
    bad = 0
    for case, x, y in zip(cases, before, after, strict=True):
        diff = [k for k in x if not _same(x[k], y[k])]
        if "summary" in diff:
            old, new = json.loads(x["summary"]), json.loads(y["summary"])
            diff[diff.index("summary")] = "summary " + ", ".join(
                k for k in old if old[k] != new.get(k)
            )
        bad += bool(diff)
        print(f"{case['name']:24} {'equal' if not diff else 'DIFFERS: ' + ', '.join(diff)}")
    print(f"{len(cases) - bad} of {len(cases)} videos tracked bit for bit as {args.base}")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
