"""`swarmrules render TRAJ -o OUT.mp4`: a top-down video of a trajectory file."""

from __future__ import annotations

import argparse
import json
from typing import TYPE_CHECKING

from swarmrules.cli.args import Deprecated, nonneg_int, positive_float, positive_int, seed_int
from swarmrules.cli.common import progress_bar
from swarmrules.cli.outputs import check_output_file
from swarmrules.config import SimConfig
from swarmrules.errors import InputError
from swarmrules.observation import read_trajectory

if TYPE_CHECKING:  # the video package imports OpenCV: only when used
    from swarmrules.video.render import RenderOptions

__all__ = ["add_parser", "add_render_options", "render_options", "run"]


def _quality(text: str) -> int:
    value = positive_int(text)
    if value > 100:
        raise argparse.ArgumentTypeError(f"{text!r} is not a quality between 1 and 100")
    return value


def _lighting(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not 0.0 <= value <= 0.9:
        raise argparse.ArgumentTypeError(f"{text!r} is not between 0 and 0.9")
    return value


def _nonneg_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (value >= 0.0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"{text!r} is not a number >= 0")
    return value


def add_render_options(p: argparse.ArgumentParser, *, standalone: bool) -> None:
    """The picture and its degradations. ``standalone``: also --radius and --seed (the
    `simulate` command has its own)."""
    g = p.add_argument_group("video (rendering)")
    g.add_argument("--px-per-m", type=positive_float, default=64.0, help="pixels per metre (64)")
    g.add_argument("--margin", type=nonneg_int, default=0, help="pixels of surround (0)")
    g.add_argument(
        "--video-fps",
        dest="video_fps",
        metavar="FPS",
        type=positive_float,
        help="video frames per second of trajectory time (default: 10 per tick)",
    )
    g.add_argument(
        "--fps", dest="video_fps", type=positive_float, action=Deprecated, new="--video-fps"
    )
    if standalone:
        g.add_argument("--radius", type=positive_float, help="agent radius in metres (0.25)")
        g.add_argument("--seed", type=seed_int, default=0, help="seed of the noise (0)")
    d = p.add_argument_group("video degradations (for testing the tracker)")
    d.add_argument("--noise", type=_nonneg_float, default=0.0, help="Gaussian noise sigma, grey")
    d.add_argument("--blur", type=_nonneg_float, default=0.0, help="Gaussian blur sigma, pixels")
    d.add_argument("--quality", type=_quality, help="JPEG quality of each frame, 1-100")
    d.add_argument("--lighting", type=_lighting, default=0.0, help="uneven light, 0-0.9")
    d.add_argument("--downscale", type=positive_int, default=1, help="lower resolution by K")
    d.add_argument("--light-agents", action="store_true", help="light agents on a dark floor")
    d.add_argument("--codec", help="FOURCC (default mp4v for .mp4, MJPG for .avi)")


def render_options(args: argparse.Namespace, *, radius: float, seed: int) -> RenderOptions:
    from swarmrules.video.render import RenderOptions

    return RenderOptions(
        px_per_m=args.px_per_m,
        margin=args.margin,
        fps=args.video_fps,
        radius=radius,
        noise=args.noise,
        blur=args.blur,
        quality=args.quality,
        lighting=args.lighting,
        downscale=args.downscale,
        light_agents=args.light_agents,
        codec=args.codec,
        seed=seed,
    )


def add_parser(sub) -> None:
    p = sub.add_parser(
        "render",
        help="render a trajectory file as a top-down video",
        description="Render a trajectory as a top-down video (.mp4 MPEG-4 or .avi MJPEG) and"
        " write its calibration to OUT.json next to it, so that `swarmrules track` recovers"
        " metres.",
    )
    p.add_argument("input", help="trajectory file (.npz, .csv, idtracker.ai .npy)")
    p.add_argument("-o", "--output", required=True, help="video to write (.mp4 or .avi)")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    g = p.add_argument_group("input trajectory")
    g.add_argument("--dt", type=positive_float, help="seconds per frame (CSV input)")
    g.add_argument("--scale", type=positive_float, help="input is in pixels: pixels per metre")
    g.add_argument(
        "--arena", type=positive_float, nargs=2, metavar=("W", "H"), help="arena size in metres"
    )
    g.add_argument("--allow-pickle", action="store_true", help="allow pickled files you trust")
    add_render_options(p, standalone=True)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from swarmrules.video.render import check_output
    from swarmrules.video.videoio import sidecar_path

    for path in (args.output, sidecar_path(args.output)):
        check_output_file(path, inputs=[args.input])
    traj = read_trajectory(
        args.input,
        dt=args.dt,
        scale=args.scale,
        arena=tuple(args.arena) if args.arena else None,
        allow_pickle=args.allow_pickle,
    )
    radius = args.radius or float(traj.meta.get("radius", SimConfig().radius))
    opts = render_options(args, radius=radius, seed=args.seed)
    check_output(args.output, opts)
    info = write_video(traj, args.output, opts)
    report(info, args.json)
    return 0


def write_video(traj, output: str, opts: RenderOptions) -> dict:
    from swarmrules.video.render import render_video

    """Render with a progress bar (on a terminal only)."""
    fps = opts.fps or 10.0 / traj.dt
    total = int(traj.duration * fps + 1e-9) + 1
    if total > 10_000_000:
        raise InputError(f"{total} video frames is too many; lower --fps")
    with progress_bar(total, "render") as bar:
        return render_video(traj, output, opts, progress=lambda _k: bar.update())


def report(info: dict, as_json: bool) -> None:
    if as_json:
        print(json.dumps(info))
    else:
        w, h = info["size"]
        print(
            f"wrote {info['output']}: {info['frames']} frames, {w} x {h} px, {info['fps']:g} fps"
            f" ({info['frames_per_step']:g} per tick), calibration in {info['calibration_file']}"
        )
