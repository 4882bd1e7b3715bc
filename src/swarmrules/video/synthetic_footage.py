"""A realistic test video of animals in a tank, with its ground truth.

What real footage has and our renders do not: elongated dark animals (ellipses, each a
little different in size and shade) that turn smoothly; a tank that does not fill the
frame and is not centred, with a dark rim, on a textured darker surround; a bright
rectangular object in the tank; vignetting; a little optical blur and sensor noise;
JPEG blocking on top of the MPEG-4 codec; and pairs of animals that swim side by side,
touching, for a few frames.

Run as a script to write one: ``python -m swarmrules.video.synthetic_footage OUT.mp4``.
"""

from __future__ import annotations

import argparse
import math
import os
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from swarmrules.observation import atomic_path
from swarmrules.video.videoio import open_writer

__all__ = ["Footage", "make_footage"]

FRAME = (640, 480)  # width, height
TANK = (96, 52, 480, 380)  # x, y, width, height in pixels: off-centre, not filling
TANK_M = (0.60, 0.475)  # metres: 800 px per metre
OBSTACLE = (390, 300, 70, 46)  # x, y, width, height: a bright object in the tank
FLOOR, RIM, SURROUND, OBJECT = 205.0, 60.0, 100.0, 252.0
LENGTH, WIDTH = 13.0, 4.5  # semi-axes of an animal, pixels


@dataclass(frozen=True)
class Footage:
    """positions: (frames, animals, 2) true centres in pixels (u, v); headings:
    (frames, animals) radians; touching: (first frame, last frame, i, j) episodes;
    tank: (x, y, width, height) pixels; tank_m: its size in metres."""

    path: Path
    positions: np.ndarray
    headings: np.ndarray
    fps: float
    touching: list[tuple[int, int, int, int]]
    tank: tuple[int, int, int, int]
    tank_m: tuple[float, float]


def _swim(rng: np.random.Generator, frames: int, animals: int) -> tuple[np.ndarray, np.ndarray]:
    """Correlated random walks inside the tank: (frames, animals, 2) and headings."""
    x, y, w, h = TANK
    pad = LENGTH + 4
    pos = np.empty((frames, animals, 2))
    head = np.empty((frames, animals))
    p = np.column_stack(
        [rng.uniform(x + pad, x + w - pad, animals), rng.uniform(y + pad, y + h - pad, animals)]
    )
    theta = rng.uniform(-math.pi, math.pi, animals)
    speed = rng.uniform(1.8, 3.2, animals)  # pixels per frame
    centre = np.array([x + w / 2, y + h / 2])
    for f in range(frames):
        theta = theta + rng.normal(0.0, 0.12, animals)
        step = speed[:, None] * np.column_stack([np.cos(theta), np.sin(theta)])
        nxt = p + step
        out = (
            (nxt[:, 0] < x + pad)
            | (nxt[:, 0] > x + w - pad)
            | (nxt[:, 1] < y + pad)
            | (nxt[:, 1] > y + h - pad)
        )
        if out.any():  # turn back towards the middle of the tank
            to_c = centre - p[out]
            theta[out] = np.arctan2(to_c[:, 1], to_c[:, 0]) + rng.normal(0, 0.4, out.sum())
            nxt[out] = p[out] + speed[out, None] * np.column_stack(
                [np.cos(theta[out]), np.sin(theta[out])]
            )
        p = nxt
        pos[f], head[f] = p, theta
    return pos, head


def _inside(p: np.ndarray) -> bool:
    x, y, w, h = TANK
    return bool(x + 6 <= p[0] <= x + w - 6 and y + 6 <= p[1] <= y + h - 6)


def _touch(
    pos: np.ndarray, head: np.ndarray, episodes: int, hold: int
) -> list[tuple[int, int, int, int]]:
    """Make ``episodes`` pairs swim side by side, touching, for ``hold`` frames (in place).

    The pair is the nearest one at the episode's first frame; the second animal is
    blended onto a place alongside the first over ``ramp`` frames before and after.
    """
    frames, animals, _ = pos.shape
    ramp = 12
    out = []
    slots = np.linspace(ramp + 5, frames - hold - ramp - 5, episodes).astype(int)
    busy = np.zeros((frames, animals), dtype=bool)
    for f0 in slots:
        d = np.linalg.norm(pos[f0, :, None] - pos[f0, None], axis=2)
        d[np.eye(animals, dtype=bool)] = np.inf
        d[busy[f0 - ramp : f0 + hold + ramp].any(axis=0)] = np.inf
        i, j = np.unravel_index(int(np.argmin(d)), d.shape)
        # j joins i on the side it comes from, as an animal would (not through i)
        f_in = f0 - ramp
        rel = pos[f_in, j] - pos[f_in, i]
        cross = math.cos(head[f_in, i]) * rel[1] - math.sin(head[f_in, i]) * rel[0]
        side = 1.0 if cross > 0 else -1.0
        for f in range(f0 - ramp, f0 + hold + ramp):
            if f < f0:
                w = (f - (f0 - ramp) + 1) / (ramp + 1)
            elif f < f0 + hold:
                w = 1.0
            else:
                w = 1.0 - (f - (f0 + hold) + 1) / (ramp + 1)
            normal = np.array([-math.sin(head[f, i]), math.cos(head[f, i])])
            target = pos[f, i] + side * normal * (2 * WIDTH - 0.5)  # bodies just touch
            if not _inside(target):
                side = -side
                target = pos[f, i] + side * normal * (2 * WIDTH - 0.5)
            pos[f, j] = (1 - w) * pos[f, j] + w * target
            if w >= 1.0:
                head[f, j] = head[f, i]
        busy[f0 - ramp : f0 + hold + ramp, [i, j]] = True
        out.append((int(f0), int(f0 + hold - 1), int(i), int(j)))
    return out


def _scene(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """The static picture (h, w) float32 and the (h, w) float32 light falloff."""
    w, h = FRAME
    texture = cv2.GaussianBlur(rng.normal(0.0, 25.0, (h, w)).astype(np.float32), (0, 0), 3)
    img = SURROUND + texture
    x, y, tw, th = TANK
    cv2.rectangle(img, (x - 4, y - 4), (x + tw + 3, y + th + 3), RIM, -1)
    img[y : y + th, x : x + tw] = FLOOR
    ox, oy, ow, oh = OBSTACLE
    img[oy : oy + oh, ox : ox + ow] = OBJECT
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    r2 = ((xx - 0.55 * w) / w) ** 2 + ((yy - 0.45 * h) / h) ** 2
    light = (1.0 - 0.45 * r2).astype(np.float32)
    return img.astype(np.float32), light


def make_footage(
    path: str | os.PathLike[str],
    *,
    seed: int = 0,
    frames: int = 300,
    fps: float = 25.0,
    animals: int = 8,
    episodes: int = 4,
    hold: int = 8,
    quality: int = 45,
    noise: float = 3.0,
) -> Footage:
    """Write the test video to ``path`` (.mp4 or .avi), atomically; return its truth."""
    path = Path(path)
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    pos, head = _swim(rng, frames, animals)
    touching = _touch(pos, head, episodes, hold)
    base, light = _scene(rng)
    shades = rng.uniform(45.0, 75.0, animals)
    scale = rng.uniform(0.9, 1.1, animals)
    fourcc = "MJPG" if path.suffix.lower() == ".avi" else "mp4v"
    with atomic_path(path) as tmp:
        writer = open_writer(tmp, path, fourcc, fps, FRAME)
        try:
            for f in range(frames):
                img = base.copy()
                for a in range(animals):
                    centre = (round(pos[f, a, 0] * 16), round(pos[f, a, 1] * 16))
                    axes = (round(LENGTH * scale[a] * 16), round(WIDTH * scale[a] * 16))
                    angle = math.degrees(head[f, a])
                    cv2.ellipse(img, centre, axes, angle, 0, 360, shades[a], -1, cv2.LINE_AA, 4)
                img = cv2.GaussianBlur(img * light, (0, 0), 0.8)
                img += rng.normal(0.0, noise, img.shape).astype(np.float32)
                frame = np.clip(img + 0.5, 0, 255).astype(np.uint8)
                ok, buf = cv2.imencode(".jpg", frame, [cv2.IMWRITE_JPEG_QUALITY, quality])
                frame = cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE) if ok else frame
                writer.write(cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR))
        finally:
            writer.release()
    return Footage(path, pos, head, fps, touching, TANK, TANK_M)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("output", help="video file to write (.mp4 or .avi)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--frames", type=int, default=300)
    args = parser.parse_args(argv)
    foot = make_footage(args.output, seed=args.seed, frames=args.frames)
    print(
        f"wrote {foot.path}: {foot.positions.shape[1]} animals, {foot.positions.shape[0]} frames"
        f" at {foot.fps:g} fps; tank {TANK_M[0]} x {TANK_M[1]} m; touching episodes"
        f" {foot.touching}"
    )


if __name__ == "__main__":
    main()
