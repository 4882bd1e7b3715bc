"""Benchmark of the tracker on real footage: idtracker.ai's test_B.avi (8 zebrafish).

    .venv/bin/python benchmarks/bench_real_tracking.py            # the figures
    .venv/bin/python benchmarks/bench_real_tracking.py --json     # one JSON object

Not a test. The idtrackerai 6.0.14 and trajectorytools 0.4.2 wheels are fetched with
``pip download`` into ~/.cache/swarmrules (``/work/cache/wheels`` is reused when it holds
them); test_B.avi is tracked with nothing but ``count=8`` and a scale, and the tracked
pixels are scored against idtracker.ai's trajectories of the clip, counting only what
idtracker.ai has positions for (``evaluate.score_reference``): the share of frames with
all 8 fish within 29 px (half a body length), idtracker.ai's identity accuracy (one
global map of identities), the median error, the identity switches and frames/s (the
whole ``track_video`` call, both passes, decoding included; best of ``--repeats``, and
the first run of the process, which also loads the compiled split kernel).

Measured (issue 11, on the 2 shared cores): all 8 within 29 px in 99.2% of frames,
identity accuracy 98.98%, median error 1.89 px, 28 switches; 145 frames/s at load 4.2
(the first run 103; the code before issue 11's speed-ups, same moment: 97), 172 at load
3.9-4.7, 117 at load 6.5 (before: 76), 81 at load 6.4-6.9 (before: 49).
"""

from __future__ import annotations

import argparse
import json
import os
import time

SCALE = 1000.0  # px/m: any scale will do, the figures are in pixels


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2, help="best of N tracking runs")
    parser.add_argument("--frames", type=int, help="score only the first N frames")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()

    from swarmrules.video import TrackOptions, track_video
    from swarmrules.video.evaluate import score_reference
    from swarmrules.video.reference_data import fetch_member, reference_trajectories

    try:
        video = fetch_member("test_B.avi")
        reference, body = reference_trajectories()
    except OSError as exc:
        raise SystemExit(f"error: cannot fetch idtracker.ai's test data: {exc}") from None
    times, result = [], None
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        result = track_video(video, TrackOptions(count=8, scale=SCALE))
        times.append(time.perf_counter() - t0)
    best = min(times)
    tracked = result.calibration.to_pixels(result.trajectory.positions)
    n = min(args.frames or len(reference), len(reference), len(tracked))
    row = score_reference(reference[:n], tracked[:n], 0.5 * body)
    row |= {
        "frames": int(result.summary["frames"]),
        "frames_per_second": result.summary["frames"] / best,
        # the first run of a process also loads the compiled split kernel (numba cache)
        "first_run_frames_per_second": result.summary["frames"] / times[0],
        "load_average": os.getloadavg()[0],
        "agent_area_px": result.model.agent_area,
    }
    if args.json:
        print(json.dumps(row))
        return
    print(f"test_B.avi, 8 zebrafish, count=8 only, vs idtracker.ai ({row['frames_scored']} frames)")
    print(f"  all 8 within {0.5 * body:g} px: {100 * row['all_within']:.1f}% of frames")
    print(f"  identity accuracy: {100 * row['identity_accuracy']:.2f}%")
    print(f"  median error: {row['median_error']:.2f} px; identity switches: {row['switches']}")
    print(
        f"  {row['frames_per_second']:.0f} frames/s, the first run of the process"
        f" {row['first_run_frames_per_second']:.0f} (decoding included; load average"
        f" {row['load_average']:.1f} on {os.cpu_count()} cores)"
    )


if __name__ == "__main__":
    main()
