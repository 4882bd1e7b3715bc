"""`swarmrules track VIDEO -o OUT.npz`: the trajectories of the agents in a video."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from swarmrules.cli.args import nonneg_int, positive_float, positive_int
from swarmrules.cli.common import progress_bar, warn
from swarmrules.cli.outputs import check_output_file
from swarmrules.errors import InputError
from swarmrules.observation import write_csv_long, write_trajectory

if TYPE_CHECKING:  # the video package imports OpenCV: only when used
    from swarmrules.video.track import TrackOptions, TrackResult

__all__ = ["add_parser", "add_track_options", "track_options", "run_tracker", "summary_lines"]

_OUTPUTS = (".npz", ".csv")


def _nonneg_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not 0.0 <= value < float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r} is not a number >= 0")
    return value


def add_track_options(p: argparse.ArgumentParser) -> None:
    """Options of the tracker that every command reading videos shares (the arena, scale
    and frame rate options are the input options of the command)."""
    g = p.add_argument_group("video input (tracking)")
    g.add_argument(
        "--roi",
        type=nonneg_int,
        nargs=4,
        metavar=("X", "Y", "W", "H"),
        help="the arena's rectangle in pixels (default: found in the video)",
    )
    g.add_argument(
        "--mask",
        metavar="IMAGE",
        help="an image the size of a frame, white where the arena is: everything else is"
        " ignored, and the arena is the white region's bounding box (unless --roi)",
    )
    g.add_argument("--count", type=positive_int, help="number of agents (default: estimated)")
    g.add_argument(
        "--area",
        type=_nonneg_float,
        nargs=2,
        metavar=("MIN", "MAX"),
        help="ignore blobs outside this area range, pixels",
    )
    g.add_argument(
        "--agent-area", type=positive_float, help="area of one agent, pixels (default: estimated)"
    )
    g.add_argument(
        "--polarity",
        choices=("auto", "dark", "light"),
        default="auto",
        help="dark agents on a light floor, or light on dark (default: auto)",
    )
    g.add_argument(
        "--threshold", type=positive_float, help="grey levels between agent and floor (auto)"
    )
    g.add_argument(
        "--background",
        choices=("auto", "median"),
        default="auto",
        help="auto: median of the frames, then agents that never move removed (default)",
    )
    g.add_argument(
        "--max-gap", type=nonneg_int, default=10, help="bridge gaps up to this many frames (10)"
    )
    g.add_argument(
        "--gate",
        type=positive_float,
        help="largest move between frames, pixels (default: one agent length)",
    )


def track_options(args: argparse.Namespace, *, tick: float | None = None) -> TrackOptions:
    from swarmrules.video.track import TrackOptions

    fps = getattr(args, "fps", None)
    dt = getattr(args, "dt", None)
    if fps is None and dt is not None:
        fps = 1.0 / dt
    return TrackOptions(
        roi=tuple(args.roi) if args.roi else None,
        mask=getattr(args, "mask", None),
        arena=tuple(args.arena) if getattr(args, "arena", None) else None,
        scale=getattr(args, "scale", None),
        count=args.count,
        area=tuple(args.area) if args.area else None,
        agent_area=args.agent_area,
        polarity=args.polarity,
        threshold=args.threshold,
        background=args.background,
        max_gap=args.max_gap,
        gate=args.gate,
        fps=fps,
        tick=tick,
    )


def run_tracker(video: str, opts: TrackOptions) -> TrackResult:
    from swarmrules.video.track import track_video

    """Track with a progress bar (on a terminal only); print the warnings."""
    with progress_bar(0, "track") as bar:

        def progress(done: int, total: int) -> None:
            bar.total = total
            bar.n = done
            bar.refresh()

        result = track_video(video, opts, progress=progress)
    for w in result.warnings:
        warn(w)
    return result


def summary_lines(s: dict) -> list[str]:
    cal = s["calibration"]
    pct = 100.0 * s["frames_all_detected"] / max(s["frames"], 1)
    return [
        f"tracked {s['video']}: {s['frames']} frames at {s['fps']:g} fps, {s['agents']} agents"
        f" ({s['polarity']}, one agent {s['agent_area_px']:g} px, threshold {s['threshold']:g})",
        f"  every agent detected in {s['frames_all_detected']} of {s['frames']} frames"
        f" ({pct:.1f}%); {s['gaps_filled']} gaps filled ({s['positions_filled']} positions);"
        f" {s['positions_missing']} positions still missing;"
        f" {s['crossings']} crossings, identities swapped back at {s['crossings_swapped']}",
        f"  calibration: {cal['px_per_m']:.4g} px/m, arena {cal['arena_m'][0]:g} x"
        f" {cal['arena_m'][1]:g} m ({cal['source']})",
        f"  {s['seconds']:.2f} s ({s['frames_per_second']:.0f} frames/s)",
    ]


def add_parser(sub) -> None:
    p = sub.add_parser(
        "track",
        help="track the agents of a video into a trajectory file",
        description="Detect and follow the agents of a top-down video and write their"
        " trajectories in metres, one frame per video frame (or per --tick seconds).",
    )
    p.add_argument("input", help="video file (.mp4, .avi, .mkv, .mov ...)")
    p.add_argument("-o", "--output", help="trajectory file to write (.npz or .csv)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument(
        "--preview",
        metavar="OUT",
        help="also write the video with the tracked identities, trails and uncertain"
        " positions drawn on: a video file (.mp4, .avi ...) or a folder for PNGs"
        " (default: none)",
    )
    g = p.add_argument_group("calibration and time")
    g.add_argument(
        "--arena", type=positive_float, nargs=2, metavar=("W", "H"), help="arena size, metres"
    )
    g.add_argument("--scale", type=positive_float, help="pixels per metre")
    g.add_argument("--fps", type=positive_float, help="frame rate, when the file's is wrong")
    g.add_argument("--tick", type=positive_float, help="resample onto this many seconds")
    add_track_options(p)
    p.set_defaults(run=run)


def _write_preview(video: str, out: Path, result: TrackResult) -> None:
    import math

    from swarmrules.video.preview import uncertain, write_preview

    frames, n, _ = result.pixels.shape
    ids = result.identities
    unsure = uncertain(frames, n, ids.fragments if ids is not None and ids.used else None)
    radius = math.sqrt(result.model.agent_area / math.pi)
    fps = result.summary["fps"]
    write_preview(Path(video), out, result.pixels, result.headings, unsure, radius, fps)


def run(args: argparse.Namespace) -> int:
    out = Path(args.output) if args.output else None
    if out is not None and out.suffix.lower() not in _OUTPUTS:
        raise InputError(f"cannot write {out}: the output must be a .npz or a .csv file")
    if out is not None:
        check_output_file(out, inputs=[args.input])
    preview = None
    if args.preview:
        from swarmrules.video.preview import check_preview_path

        preview = check_preview_path(args.preview)
    result = run_tracker(args.input, track_options(args, tick=args.tick))
    if out is not None:
        writer = write_csv_long if out.suffix.lower() == ".csv" else write_trajectory
        writer(result.trajectory, out)
    if preview is not None:
        _write_preview(args.input, preview, result)
    summary = result.summary | {"output": str(out) if out else None}
    summary["preview"] = str(preview) if preview else None
    if args.json:
        print(json.dumps(summary))
        return 0
    print("\n".join(summary_lines(summary)))
    if out is not None:
        traj = result.trajectory
        print(f"wrote {out}: {traj.frames} frames, dt {traj.dt:g} s, {traj.agents} agents")
    sys.stdout.flush()
    return 0
