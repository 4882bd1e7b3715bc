"""Pixels to metres: the arena's rectangle in the image and its size in metres.

Pixel coordinates are continuous image coordinates: x (u) to the right, y (v) down, the
centre of pixel (row i, column j) at (u, v) = (j, i). The arena is an axis-aligned
rectangle in the image whose top-left (north-west) corner is at ``origin`` = (u0, v0);
one metre is ``scale`` pixels on both axes. The model's frame has its origin at the
arena's south-west corner, x east, y north, so

    x = (u - u0) / scale,        y = H - (v - v0) / scale.

The rectangle is found in the background image when it is not given: the arena is the
region that differs sharply (a step of at least ``EDGE_STEP`` grey levels) from its
surround along straight vertical and horizontal edges; with no such edge on a side, the
arena reaches the frame's border on that side (the arena fills the frame).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from swarmrules.errors import InputError

__all__ = ["Calibration", "find_arena_rect", "roi_slices", "calibrate"]

EDGE_STEP = 12.0  # grey levels: a smaller step is lighting, not the arena's edge
ASPECT_TOLERANCE = 0.05  # the rectangle's aspect may differ this much from --arena


@dataclass(frozen=True)
class Calibration:
    """origin: (u0, v0) pixels, the arena's north-west corner; scale: pixels per metre;
    arena: (width, height) metres; source: where it came from (for the summary)."""

    origin: tuple[float, float]
    scale: float
    arena: tuple[float, float]
    source: str

    @property
    def rect(self) -> tuple[float, float, float, float]:
        """(u0, v0, width, height) of the arena in pixels."""
        return (*self.origin, self.arena[0] * self.scale, self.arena[1] * self.scale)

    def to_metres(self, px: np.ndarray) -> np.ndarray:
        """(..., 2) pixel coordinates (u, v) -> (..., 2) metres (x, y); NaN stays NaN."""
        px = np.asarray(px, dtype=np.float64)
        x = (px[..., 0] - self.origin[0]) / self.scale
        y = self.arena[1] - (px[..., 1] - self.origin[1]) / self.scale
        return np.stack([x, y], axis=-1)

    def to_pixels(self, xy: np.ndarray) -> np.ndarray:
        """(..., 2) metres -> (..., 2) pixel coordinates; the inverse of ``to_metres``."""
        xy = np.asarray(xy, dtype=np.float64)
        u = self.origin[0] + xy[..., 0] * self.scale
        v = self.origin[1] + (self.arena[1] - xy[..., 1]) * self.scale
        return np.stack([u, v], axis=-1)

    def to_dict(self) -> dict:
        return {
            "origin_px": [float(v) for v in self.origin],
            "px_per_m": float(self.scale),
            "arena_m": [float(v) for v in self.arena],
            "source": self.source,
        }


def roi_slices(rect: tuple[float, float, float, float], shape: tuple[int, int]):
    """(row slice, column slice) of the pixels whose centres lie in ``rect``, in a frame of
    ``shape`` (height, width). Raises InputError when no pixel is inside."""
    u0, v0, w, h = rect
    c0, c1 = max(math.ceil(u0 - 1e-6), 0), min(math.floor(u0 + w + 1e-6), shape[1] - 1)
    r0, r1 = max(math.ceil(v0 - 1e-6), 0), min(math.floor(v0 + h + 1e-6), shape[0] - 1)
    if c1 - c0 < 1 or r1 - r0 < 1:
        raise InputError(
            f"the arena rectangle {w:g} x {h:g} px at ({u0:g}, {v0:g}) lies outside the"
            f" {shape[1]} x {shape[0]} video"
        )
    # A pixel whose centre is exactly on the far edge belongs to the next pixel's cell.
    if c1 >= u0 + w - 1e-6 and c1 > c0:
        c1 -= 1
    if r1 >= v0 + h - 1e-6 and r1 > r0:
        r1 -= 1
    return slice(r0, r1 + 1), slice(c0, c1 + 1)


def _edges(profile: np.ndarray) -> tuple[float, float]:
    """Continuous positions (lo, hi) of the arena's two edges along one axis.

    profile: (N,) grey level of each column (or row) inside the arena's extent on the
    other axis. The arena's edges are the strongest steps of opposite sign, one in each
    half; a side without a step of EDGE_STEP grey levels is the frame's border.
    """
    n = profile.size
    lo, hi = -0.5, n - 0.5
    if n < 8:
        return lo, hi
    p = profile.astype(np.float64)
    step = np.full(n, 0.0)
    step[2:-2] = p[4:] - p[:-4]  # a 4-pixel step tolerates anti-aliasing and blur
    half = n // 2
    i_lo = int(np.argmax(np.abs(step[:half])))
    i_hi = half + int(np.argmax(np.abs(step[half:])))
    s_lo, s_hi = step[i_lo], step[i_hi]
    if abs(s_lo) >= EDGE_STEP and abs(s_hi) >= EDGE_STEP and np.sign(s_lo) == np.sign(s_hi):
        # Both steps the same way: only one is the arena's edge, keep the stronger.
        if abs(s_lo) >= abs(s_hi):
            s_hi = 0.0
        else:
            s_lo = 0.0
    if abs(s_lo) >= EDGE_STEP:
        lo = _crossing(p, i_lo)
    if abs(s_hi) >= EDGE_STEP:
        hi = _crossing(p, i_hi)
    return lo, hi


def _crossing(p: np.ndarray, i: int) -> float:
    """Where p crosses the mid-level between its values 3 px either side of index i."""
    a, b = p[max(i - 3, 0)], p[min(i + 3, p.size - 1)]
    mid = 0.5 * (a + b)
    for j in range(max(i - 3, 0), min(i + 3, p.size - 1)):
        if (p[j] - mid) * (p[j + 1] - mid) <= 0 and p[j] != p[j + 1]:
            # pixel centres are at whole coordinates: a sharp edge crosses at j + 0.5
            return j + (mid - p[j]) / (p[j + 1] - p[j])
    return float(i)


def find_arena_rect(background: np.ndarray) -> tuple[float, float, float, float]:
    """(u0, v0, width, height) pixels of the arena in a (h, w) uint8 background image.

    The median over the other axis makes the profiles blind to agents, obstacles and
    other features covering less than half of a row or column; the row extent is found
    first, then the columns are profiled over those rows only (and once more the rows
    over those columns), so an arena that covers only part of the frame is found too.
    """
    img = np.asarray(background, dtype=np.float32)
    h, w = img.shape
    r0, r1 = -0.5, h - 0.5
    c0, c1 = _edges(np.median(img, axis=0))
    for _ in range(2):
        cols = slice(max(math.ceil(c0), 0), min(math.floor(c1) + 1, w))
        r0, r1 = _edges(np.median(img[:, cols], axis=1))
        rows = slice(max(math.ceil(r0), 0), min(math.floor(r1) + 1, h))
        c0, c1 = _edges(np.median(img[rows, :], axis=0))
    return (c0, r0, c1 - c0, r1 - r0)


def calibrate(
    shape: tuple[int, int],
    background: np.ndarray,
    *,
    roi: tuple[float, float, float, float] | None = None,
    arena: tuple[float, float] | None = None,
    scale: float | None = None,
    sidecar: Calibration | None = None,
) -> tuple[Calibration, list[str]]:
    """The calibration of a video, and warnings.

    Explicit options win: ``roi`` (x, y, width, height in pixels: the arena's rectangle)
    or else the rectangle found in ``background``; then ``scale`` (pixels per metre) or
    ``arena`` (metres) turn it into metres. With none of them, the render sidecar's
    calibration is used. Raises InputError when metres cannot be recovered.
    """
    warnings: list[str] = []
    if roi is None and arena is None and scale is None:
        if sidecar is not None:
            return sidecar, warnings
        raise InputError(
            "cannot convert pixels to metres: give the arena's size (--arena W H, metres)"
            " or the scale (--scale, pixels per metre); videos rendered by swarmrules carry"
            " it in a <video>.json file next to them"
        )
    if roi is not None:
        u0, v0, rw, rh = (float(v) for v in roi)
        if u0 < -0.5 or v0 < -0.5 or u0 + rw > shape[1] + 0.5 or v0 + rh > shape[0] + 0.5:
            raise InputError(
                f"the region {rw:g} x {rh:g} px at ({u0:g}, {v0:g}) does not fit in the"
                f" {shape[1]} x {shape[0]} video"
            )
        # --roi X Y W H counts whole pixels: its top-left pixel's edge is at X - 0.5.
        rect, source = (u0 - 0.5, v0 - 0.5, rw, rh), "region of interest"
    else:
        rect, source = find_arena_rect(background), "arena found in the video"
    u0, v0, rw, rh = rect
    if scale is not None:
        s = float(scale)
        size = (arena[0], arena[1]) if arena is not None else (rw / s, rh / s)
        return Calibration((u0, v0), s, size, f"{source}, scale given"), warnings
    sx, sy = rw / arena[0], rh / arena[1]
    if abs(sx - sy) > ASPECT_TOLERANCE * max(sx, sy):
        warnings.append(
            f"the arena in the video is {rw:.0f} x {rh:.0f} px, which does not have the"
            f" aspect of {arena[0]:g} x {arena[1]:g} m ({sx:.1f} vs {sy:.1f} px/m); using"
            " the mean scale (check --arena or give --roi)"
        )
    s = 0.5 * (sx + sy)
    return Calibration((u0, v0), s, (arena[0], arena[1]), f"{source}, arena size given"), warnings
