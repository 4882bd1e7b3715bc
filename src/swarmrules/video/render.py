"""Rendering a trajectory to a top-down video (with optional degradations for testing).

The picture: a light arena (grey 225) on a darker surround (grey 150, only visible with a
margin), agents as dark filled discs (grey 30) of their true radius, anti-aliased by exact
pixel coverage so that the tracked centres are unbiased to well under a pixel. With
``light_agents`` the picture is inverted (light agents on a dark arena).

Time: frame k shows the swarm at t = k / fps seconds of trajectory time, positions
linearly interpolated between the trajectory's frames (agents move in straight lines
within a tick), so the video plays in real time and ``fps`` frames per second of
trajectory time means fps * dt frames per tick. Default: 10 frames per trajectory frame.

Degradations, applied in the order a camera would: uneven lighting (multiplicative,
darker to the right and towards the corners), Gaussian blur (optics), lower resolution
(box averaging by an integer factor), Gaussian noise (sensor), JPEG compression of each
frame at a quality (on top of the container codec's own compression).

A calibration file ``<video>.json`` is written next to the video (see ``videoio``) so
that ``track`` recovers metres without options.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from swarmrules.errors import InputError
from swarmrules.observation import Trajectory, atomic_path
from swarmrules.video.calibration import Calibration
from swarmrules.video.videoio import FOURCC_BY_SUFFIX, open_writer, probe_writer, write_sidecar

__all__ = ["RenderOptions", "render_video", "frame_times", "positions_at", "video_calibration"]

ARENA, SURROUND, AGENT = 225.0, 150.0, 30.0
DEFAULT_FRAMES_PER_STEP = 10
MAX_PIXELS = 4096 * 4096


@dataclass(frozen=True, kw_only=True)
class RenderOptions:
    """How to draw a trajectory. Lengths of the picture in pixels, of the world in metres.

    px_per_m: pixels per metre; margin: pixels of surround around the arena; fps: video
    frames per second of trajectory time (None: 10 per trajectory frame); radius: agent
    radius (m); noise: Gaussian noise sigma (grey levels); blur: Gaussian blur sigma (px,
    before downscaling); quality: JPEG quality 1-100 of each frame (None: none);
    lighting: 0-0.9, how much darker the darkest corner is; downscale: integer factor of
    lower resolution; light_agents: light agents on a dark arena; codec: FOURCC (None:
    from the extension, mp4v for .mp4, MJPG for .avi); seed: noise seed.
    """

    px_per_m: float = 64.0
    margin: int = 0
    fps: float | None = None
    radius: float = 0.25
    noise: float = 0.0
    blur: float = 0.0
    quality: int | None = None
    lighting: float = 0.0
    downscale: int = 1
    light_agents: bool = False
    codec: str | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        checks = [
            ("px_per_m", self.px_per_m, 0.0, 1e5, True),
            ("margin", self.margin, 0, 10_000, False),
            ("radius", self.radius, 0.0, 1e4, True),
            ("noise", self.noise, 0.0, 255.0, False),
            ("blur", self.blur, 0.0, 100.0, False),
            ("lighting", self.lighting, 0.0, 0.9, False),
            ("downscale", self.downscale, 1, 64, False),
            ("seed", self.seed, 0, 2**63 - 1, False),
        ]
        if self.fps is not None:
            checks.append(("fps", self.fps, 0.0, 1000.0, True))
        if self.quality is not None:
            checks.append(("quality", self.quality, 1, 100, False))
        for name, value, lo, hi, open_lo in checks:
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise InputError(f"render {name} must be a number, got {value!r}")
            bad = not math.isfinite(value) or value > hi or (value <= lo if open_lo else value < lo)
            if bad:
                raise InputError(f"render {name} must be in {'(' if open_lo else '['}{lo}, {hi}]")
        for name in ("margin", "downscale", "seed") + (("quality",) if self.quality else ()):
            if int(getattr(self, name)) != getattr(self, name):
                raise InputError(f"render {name} must be a whole number")
        if self.codec is not None and len(self.codec) != 4:
            raise InputError(f"codec must be a four-character code (mp4v), got {self.codec!r}")


def frame_times(traj: Trajectory, fps: float) -> np.ndarray:
    """(frames,) seconds of trajectory time shown by each video frame: k / fps."""
    n = math.floor(traj.duration * fps + 1e-9) + 1
    return np.arange(n) / fps


def positions_at(traj: Trajectory, times: np.ndarray) -> np.ndarray:
    """(len(times), agents, 2) positions linearly interpolated in time; NaN propagates."""
    where = np.clip(np.asarray(times, dtype=np.float64) / traj.dt, 0.0, traj.frames - 1)
    lo = np.minimum(np.floor(where + 1e-9).astype(np.intp), traj.frames - 1)
    hi = np.minimum(lo + 1, traj.frames - 1)
    w = np.clip(where - lo, 0.0, 1.0)[:, None, None]
    pos = traj.positions
    # a frame on a step shows that step alone (0 * NaN of the next step would be NaN)
    return np.where(w == 0.0, pos[lo], (1.0 - w) * pos[lo] + w * pos[hi])


@dataclass(frozen=True)
class _Canvas:
    """The full-resolution picture: size (width, height) px and its calibration."""

    size: tuple[int, int]
    calibration: Calibration
    downscale: int


def _canvas(arena: tuple[float, float], opts: RenderOptions) -> _Canvas:
    s, m, k = float(opts.px_per_m), int(opts.margin), int(opts.downscale)
    aw, ah = arena[0] * s, arena[1] * s
    # Codecs want even sizes: pad the right and bottom margins so that the final
    # (downscaled) frame has even width and height.
    mult = 2 * k
    w = math.ceil((math.ceil(aw - 1e-9) + 2 * m) / mult) * mult
    h = math.ceil((math.ceil(ah - 1e-9) + 2 * m) / mult) * mult
    if w * h > MAX_PIXELS * k * k or w // k < 16 or h // k < 16:
        raise InputError(
            f"a {w // k} x {h // k} px video is not possible; choose px_per_m, margin and"
            " downscale for a frame between 16 and 4096 pixels a side"
        )
    cal = Calibration((m - 0.5, m - 0.5), s, (float(arena[0]), float(arena[1])), "render")
    return _Canvas((w, h), cal, k)


def video_calibration(canvas: _Canvas) -> Calibration:
    """The calibration of the written (possibly downscaled) video."""
    k = canvas.downscale
    (u0, v0), s = canvas.calibration.origin, canvas.calibration.scale
    # Box-averaging k x k pixels maps the centre of full pixel j to (j + 0.5) / k - 0.5.
    origin = ((u0 + 0.5) / k - 0.5, (v0 + 0.5) / k - 0.5)
    return Calibration(origin, s / k, canvas.calibration.arena, "render")


def _coverage(n: int, lo: float, hi: float) -> np.ndarray:
    """(n,) fraction of each pixel [j - 0.5, j + 0.5] inside the interval [lo, hi]."""
    j = np.arange(n, dtype=np.float64)
    return np.clip(np.minimum(j + 0.5, hi) - np.maximum(j - 0.5, lo), 0.0, 1.0)


def _background(canvas: _Canvas, arena_level: float, surround_level: float) -> np.ndarray:
    """(h, w) float32: the arena rectangle (exact partial pixels at its edges) on the
    surround."""
    w, h = canvas.size
    u0, v0, rw, rh = canvas.calibration.rect
    inside = np.outer(_coverage(h, v0, v0 + rh), _coverage(w, u0, u0 + rw))
    return (surround_level + (arena_level - surround_level) * inside).astype(np.float32)


def _lighting(size: tuple[int, int], amount: float) -> np.ndarray | None:
    """(h, w) float32 multiplicative light: 1 at the brightest point, 1 - amount at the
    darkest corner; a horizontal gradient plus a vignette."""
    if amount <= 0:
        return None
    w, h = size
    u = np.linspace(0.0, 1.0, w, dtype=np.float32)[None, :]
    v = np.linspace(-1.0, 1.0, h, dtype=np.float32)[:, None]
    r2 = ((2 * u - 1) ** 2 + v**2) / 2.0
    return (1.0 - amount * (0.6 * u + 0.4 * r2)).astype(np.float32)


def draw_discs(img: np.ndarray, centres: np.ndarray, radius: float, level: float) -> None:
    """Paint filled discs into img (h, w) float32, in place.

    centres: (n, 2) pixel coordinates (u, v), NaN rows skipped; radius in pixels. Each
    pixel is blended by the fraction of it the disc covers (approximated by the signed
    distance of its centre to the circle, clipped to [0, 1]), so a threshold at half the
    contrast gives back exactly the pixels whose centres are inside the disc.
    """
    h, w = img.shape
    reach = radius + 1.0
    for u, v in centres:
        if not (math.isfinite(u) and math.isfinite(v)):
            continue
        c0, c1 = max(int(u - reach), 0), min(int(u + reach) + 2, w)
        r0, r1 = max(int(v - reach), 0), min(int(v + reach) + 2, h)
        if c0 >= c1 or r0 >= r1:
            continue
        du = np.arange(c0, c1, dtype=np.float32) - np.float32(u)
        dv = np.arange(r0, r1, dtype=np.float32) - np.float32(v)
        dist = np.sqrt(du[None, :] ** 2 + dv[:, None] ** 2)
        alpha = np.clip(radius + 0.5 - dist, 0.0, 1.0)
        patch = img[r0:r1, c0:c1]
        patch += alpha * (np.float32(level) - patch)


def _degrade(
    img: np.ndarray, light: np.ndarray | None, opts: RenderOptions, rng: np.random.Generator
) -> np.ndarray:
    """Full-resolution float32 picture -> final uint8 BGR frame."""
    if light is not None:
        img = img * light
    if opts.blur > 0:
        img = cv2.GaussianBlur(img, (0, 0), opts.blur)
    k = int(opts.downscale)
    if k > 1:
        h, w = img.shape
        img = cv2.resize(img, (w // k, h // k), interpolation=cv2.INTER_AREA)
    if opts.noise > 0:
        img = img + np.float32(opts.noise) * rng.standard_normal(img.shape, dtype=np.float32)
    frame = np.clip(img + 0.5, 0, 255).astype(np.uint8)
    if opts.quality is not None:
        ok, buf = cv2.imencode(".jpg", frame, [cv2.IMWRITE_JPEG_QUALITY, int(opts.quality)])
        frame = cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE) if ok else frame
    return cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR)


def _fourcc(path: Path, opts: RenderOptions) -> str:
    if opts.codec:
        return opts.codec
    suffix = path.suffix.lower()
    if suffix not in FOURCC_BY_SUFFIX:
        raise InputError(
            f"cannot write {path}: unknown video extension {suffix or '(none)'!r}; use one of"
            f" {', '.join(sorted(FOURCC_BY_SUFFIX))}"
        )
    return FOURCC_BY_SUFFIX[suffix]


def check_output(path: str | os.PathLike[str], opts: RenderOptions) -> Path:
    """Raise InputError now if ``path`` cannot take a video (before any work is done)."""
    path = Path(path)
    _fourcc(path, opts)
    if path.is_dir():
        raise InputError(f"cannot write {path}: it is a folder")
    if not path.parent.is_dir():
        raise InputError(f"cannot write {path}: folder {path.parent} does not exist")
    probe_writer(path, _fourcc(path, opts))  # an unknown codec fails now, not after the work
    return path


def render_video(
    traj: Trajectory,
    path: str | os.PathLike[str],
    opts: RenderOptions | None = None,
    *,
    progress: Callable[[int], object] | None = None,
) -> dict:
    """Write ``traj`` as a video at ``path`` (+ ``<path>.json`` calibration), atomically.

    Returns a summary: frames, fps, size (width, height), frames per trajectory step,
    the calibration, and the paths written. ``progress(k)`` is called after each frame.
    """
    opts = opts or RenderOptions()
    path = check_output(path, opts)
    fps = float(opts.fps) if opts.fps else DEFAULT_FRAMES_PER_STEP / traj.dt
    fourcc = _fourcc(path, opts)
    canvas = _canvas(traj.arena, opts)
    final_cal = video_calibration(canvas)
    times = frame_times(traj, fps)
    centres = canvas.calibration.to_pixels(positions_at(traj, times))  # (frames, n, 2)
    arena_level, surround_level, agent_level = (
        (255.0 - ARENA, 255.0 - SURROUND + 40.0, 255.0 - AGENT)
        if opts.light_agents
        else (ARENA, SURROUND, AGENT)
    )
    base = _background(canvas, arena_level, surround_level)
    light = _lighting(canvas.size, opts.lighting)
    radius_px = opts.radius * canvas.calibration.scale
    rng = np.random.default_rng(np.random.SeedSequence(opts.seed))
    size = (canvas.size[0] // canvas.downscale, canvas.size[1] // canvas.downscale)
    with atomic_path(path) as tmp:
        writer = open_writer(tmp, path, fourcc, fps, size)
        try:
            for k, frame_centres in enumerate(centres):
                img = base.copy()
                draw_discs(img, frame_centres, radius_px, agent_level)
                writer.write(_degrade(img, light, opts, rng))
                if progress:
                    progress(k)
        finally:
            writer.release()
        if tmp.stat().st_size == 0:
            raise InputError(f"cannot write {path}: the encoder produced an empty file")
        extra = {
            "fps": fps,
            "frames": int(len(times)),
            "frames_per_step": fps * traj.dt,
            "size_px": list(size),
            "agents": traj.agents,
            "radius_m": opts.radius,
            "tree": traj.tree,
            "seed": traj.seed,
            "world": traj.world,  # the simulation's settings travel with its video
            "render": dataclasses.asdict(opts) | {"codec": fourcc, "fps": fps},
        }
        sidecar = write_sidecar(path, final_cal, extra)
    return {
        "output": str(path),
        "calibration_file": str(sidecar),
        "frames": int(len(times)),
        "fps": fps,
        "frames_per_step": fps * traj.dt,
        "size": list(size),
        "codec": fourcc,
        "calibration": final_cal.to_dict(),
    }
