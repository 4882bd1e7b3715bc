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

import cv2
import numpy as np

from swarmrules.errors import InputError

__all__ = ["Calibration", "find_arena_circle", "find_arena_rect", "roi_slices", "calibrate"]

EDGE_STEP = 12.0  # grey levels: a smaller 4-pixel step is lighting, not the arena's edge
FAINT_STEP = 6.0  # grey levels of a faint wall: a line, or a step between 12-pixel means
FAINT_REACH = 12  # pixels either side of a faint wall compared
CIRCLE_GRADIENT = 0.8  # grey levels per pixel: edge points of a round tank's wall
CIRCLE_TRIES = 400  # random circles tried
CIRCLE_COVER = 0.7  # share of a circle's arc its edge points must cover
ASPECT_TOLERANCE = 0.05  # the rectangle's aspect may differ this much from --arena


@dataclass(frozen=True)
class Calibration:
    """origin: (u0, v0) pixels, the arena's north-west corner; scale: pixels per metre;
    arena: (width, height) metres; source: where it came from (for the summary)."""

    origin: tuple[float, float]
    scale: float
    arena: tuple[float, float]
    source: str
    circle: tuple[float, float, float] | None = None  # (u, v, radius) px of a round tank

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
        out = {
            "origin_px": [float(v) for v in self.origin],
            "px_per_m": float(self.scale),
            "arena_m": [float(v) for v in self.arena],
            "source": self.source,
        }
        if self.circle is not None:
            out["circle_px"] = [round(float(v), 2) for v in self.circle]
        return out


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


def _edges(profile: np.ndarray, faint: bool = True) -> tuple[float, float]:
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
    elif faint:  # in the outer quarter only: a faint line inside is not the wall
        lo = _faint_edge(p, 0, n // 4, +1, lo)
    if abs(s_hi) >= EDGE_STEP:
        hi = _crossing(p, i_hi)
    elif faint:
        hi = _faint_edge(p, n - n // 4, n, -1, hi)
    return lo, hi


def _faint_edge(p: np.ndarray, a: int, b: int, inward: int, default: float) -> float:
    """A low-contrast edge of the arena in p[a:b] (a tank wall seen through water: a dark
    or light line, or a step, of ``FAINT_STEP`` grey levels or more), or ``default``.

    A line at j differs by that much from the profile ``FAINT_REACH`` px on both sides; a
    step changes the mean of the ``FAINT_REACH`` px on one side against the other (a
    lighting ramp changes it by a level or two). The strongest of either is the edge; it
    is placed where the profile crosses the mid-level on the arena's side (``inward``:
    +1 when the arena lies at higher indices), so the arena stays inside the wall."""
    r, n = FAINT_REACH, p.size
    lo, hi = max(a, r), min(b, n - r)
    if hi <= lo:
        return default
    j = np.arange(lo, hi)
    out, inner = p[j - r], p[j + r]
    if inward < 0:
        out, inner = inner, out
    line = np.maximum(np.minimum(out, inner) - p[j], p[j] - np.maximum(out, inner))
    cs = np.concatenate(([0.0], np.cumsum(p)))
    mean_in = (cs[j + 1 + r] - cs[j + 1]) / r if inward > 0 else (cs[j] - cs[j - r]) / r
    mean_out = (cs[j] - cs[j - r]) / r if inward > 0 else (cs[j + 1 + r] - cs[j + 1]) / r
    step = np.abs(mean_in - mean_out)
    k = int(np.argmax(np.maximum(line, step)))
    if max(line[k], step[k]) < FAINT_STEP:
        return default
    centre, level = int(j[k]), p[j[k] + inward * r]
    mid = 0.5 * (p[centre] + level) if line[k] >= step[k] else 0.5 * (mean_in[k] + mean_out[k])
    # walk inwards from the feature to where the profile crosses the mid-level
    for q in range(centre, centre + inward * r, inward):
        if (p[q] - mid) * (p[q + inward] - mid) <= 0 and p[q] != p[q + inward]:
            return q + inward * (mid - p[q]) / (p[q + inward] - p[q])
    return centre + inward * 0.5


def _crossing(p: np.ndarray, i: int) -> float:
    """Where p crosses the mid-level between its values 3 px either side of index i."""
    a, b = p[max(i - 3, 0)], p[min(i + 3, p.size - 1)]
    mid = 0.5 * (a + b)
    for j in range(max(i - 3, 0), min(i + 3, p.size - 1)):
        if (p[j] - mid) * (p[j + 1] - mid) <= 0 and p[j] != p[j + 1]:
            # pixel centres are at whole coordinates: a sharp edge crosses at j + 0.5
            return j + (mid - p[j]) / (p[j + 1] - p[j])
    return float(i)


def find_arena_rect(
    background: np.ndarray, faint: bool = True
) -> tuple[float, float, float, float]:
    """(u0, v0, width, height) pixels of the arena in a (h, w) uint8 background image.

    The median over the other axis makes the profiles blind to agents, obstacles and
    other features covering less than half of a row or column; the row extent is found
    first, then the columns are profiled over those rows only (and once more the rows
    over those columns), so an arena that covers only part of the frame is found too.
    """
    img = np.asarray(background, dtype=np.float32)
    h, w = img.shape
    r0, r1 = -0.5, h - 0.5
    c0, c1 = _edges(np.median(img, axis=0), faint)
    for _ in range(2):
        cols = slice(max(math.ceil(c0), 0), min(math.floor(c1) + 1, w))
        r0, r1 = _edges(np.median(img[:, cols], axis=1), faint)
        rows = slice(max(math.ceil(r0), 0), min(math.floor(r1) + 1, h))
        c0, c1 = _edges(np.median(img[rows, :], axis=0), faint)
    return (c0, r0, c1 - c0, r1 - r0)


def calibrate(
    shape: tuple[int, int],
    background: np.ndarray,
    *,
    roi: tuple[float, float, float, float] | None = None,
    arena: tuple[float, float] | None = None,
    scale: float | None = None,
    sidecar: Calibration | None = None,
    faint: bool = True,
) -> tuple[Calibration, list[str]]:
    """The calibration of a video, and warnings.

    Explicit options win: ``roi`` (x, y, width, height in pixels: the arena's rectangle)
    or else the rectangle found in ``background``; then ``scale`` (pixels per metre) or
    ``arena`` (metres) turn it into metres. With none of them, the render sidecar's
    calibration is used. Raises InputError when metres cannot be recovered.
    """
    warnings: list[str] = []
    circle = None
    if arena is None and scale is None:
        if sidecar is not None and roi is None:
            return sidecar, warnings
        if sidecar is not None:  # the region given, the calibration file's scale
            return calibrate(shape, background, roi=roi, scale=sidecar.scale)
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
        circle = find_arena_circle(background) if faint else None
        if circle is not None:  # a round tank: its bounding square
            rect, source = _square(circle), "round arena found in the video"
        else:
            rect, source = find_arena_rect(background, faint), "arena found in the video"
    u0, v0, rw, rh = rect
    if scale is not None:
        s = float(scale)
        size = (arena[0], arena[1]) if arena is not None else (rw / s, rh / s)
        return Calibration((u0, v0), s, size, f"{source}, scale given", circle), warnings
    sx, sy = rw / arena[0], rh / arena[1]
    if abs(sx - sy) > ASPECT_TOLERANCE * max(sx, sy):
        warnings.append(
            f"the arena in the video is {rw:.0f} x {rh:.0f} px, which does not have the"
            f" aspect of {arena[0]:g} x {arena[1]:g} m ({sx:.1f} vs {sy:.1f} px/m); using"
            " the mean scale (check --arena or give --roi)"
        )
    s = 0.5 * (sx + sy)
    cal = Calibration((u0, v0), s, (arena[0], arena[1]), f"{source}, arena size given", circle)
    return cal, warnings


def _square(circle: tuple[float, float, float]) -> tuple[float, float, float, float]:
    u, v, r = circle
    return (u - r, v - r, 2.0 * r, 2.0 * r)


def find_arena_circle(background: np.ndarray, seed: int = 0) -> tuple[float, float, float] | None:
    """(u, v, radius) pixels of a round tank in a (h, w) uint8 background, or None.

    Edge points are the local maxima of the gradient of the background smoothed by a
    2-pixel Gaussian, at least ``CIRCLE_GRADIENT`` grey levels per pixel (a faint 6-level
    wall passes, the codec's blocks do not). Candidate circles from random pairs of
    them (``_candidates``, seeded) are scored by the share of its arc inside the frame
    that edge points cover (in 5-degree bins, points within 2 px of it whose gradient
    points along the radius); the best is refitted by least squares on the points within
    4, 3, 2 and 2 px of it in turn. It is
    the arena when that share is at least ``CIRCLE_COVER`` and the radius at least a
    fifth of the frame (a rectangle's sides cover a quarter of any circle). A wall drawn
    as a line has two flanks: the inner one is kept, as for a rectangle's rim."""
    h, w = background.shape
    pts = _edge_points(background)
    if pts[0].size < 50:
        return None
    rng = np.random.default_rng(seed)
    if pts[0].size > 6000:
        pts = tuple(a[np.sort(rng.choice(pts[0].size, 6000, replace=False))] for a in pts)
    best, cover = None, 0.0
    rmin, rmax = 0.2 * min(h, w), 0.75 * max(h, w)
    for c in _candidates(pts, rng, rmin, rmax):
        got = _cover(pts, c, (h, w))
        if got > cover:
            best, cover = c, got
    if best is None or cover < 0.5 * CIRCLE_COVER:
        return None
    for tol in (4.0, 3.0, 2.0, 2.0):  # a candidate is a few px off: refit, nearer each time
        best = _fit_circle(pts, best, tol)
    for r in np.arange(best[2] - 10.0, best[2] - 2.5, 0.5):  # a line's inner flank
        if _cover(pts, (best[0], best[1], r), (h, w)) >= CIRCLE_COVER:
            best = _fit_circle(pts, (best[0], best[1], r))
            break
    return tuple(float(v) for v in best) if _cover(pts, best, (h, w)) >= CIRCLE_COVER else None


def _candidates(pts, rng: np.random.Generator, rmin: float, rmax: float) -> list:
    """Up to ``CIRCLE_TRIES`` circles (u, v, r) from random pairs of edge points: the
    gradient of a point on a circle points along its radius, so the gradient lines of
    two such points meet at the centre, equally far from both (within 2 px). Far fewer
    candidates are wasted than with 3 random points (a pair on a small dish among a
    rectangle's edges is 3 times likelier than a triple), and pairs on one straight
    edge have parallel gradients and give none."""
    x, y, ux, uy = pts
    i, j = rng.integers(0, x.size, (2, 40 * CIRCLE_TRIES))
    det = ux[i] * uy[j] - uy[i] * ux[j]
    ok = np.abs(det) > 0.2  # gradients at least 12 degrees apart
    i, j, det = i[ok], j[ok], det[ok]
    # p_i + s u_i = p_j + t u_j, solved for s
    dx, dy = x[j] - x[i], y[j] - y[i]
    s = (dx * uy[j] - dy * ux[j]) / det
    cu, cv = x[i] + s * ux[i], y[i] + s * uy[i]
    ri, rj = np.hypot(x[i] - cu, y[i] - cv), np.hypot(x[j] - cu, y[j] - cv)
    good = (np.abs(ri - rj) <= 2.0) & (ri >= rmin) & (ri <= rmax)
    keep = np.flatnonzero(good)[:CIRCLE_TRIES]
    return [(cu[k], cv[k], 0.5 * (ri[k] + rj[k])) for k in keep]


def _edge_points(background: np.ndarray):
    """(x, y, unit gradient x, unit gradient y) of the edge points (``find_arena_circle``)."""
    sm = cv2.GaussianBlur(background.astype(np.float32), (0, 0), 2.0)
    gx = cv2.Sobel(sm, cv2.CV_32F, 1, 0, ksize=3) / 8.0  # grey levels per pixel
    gy = cv2.Sobel(sm, cv2.CV_32F, 0, 1, ksize=3) / 8.0
    mag = np.hypot(gx, gy)
    peak = mag >= cv2.dilate(mag, np.ones((3, 3), np.uint8))
    ys, xs = np.nonzero(peak & (mag >= CIRCLE_GRADIENT))
    g = mag[ys, xs]
    return xs.astype(np.float64), ys.astype(np.float64), gx[ys, xs] / g, gy[ys, xs] / g


def _on_circle(pts, c, tol: float = 2.0) -> np.ndarray:
    """Which edge points lie within ``tol`` px of circle c, their gradient along its
    radius."""
    x, y, ux, uy = pts
    dx, dy = x - c[0], y - c[1]
    d = np.hypot(dx, dy)
    return (np.abs(d - c[2]) <= tol) & (np.abs(dx * ux + dy * uy) >= 0.9 * np.maximum(d, 1e-9))


def _cover(pts, c, shape: tuple[int, int], bins: int = 72) -> float:
    """The share of circle c's 5-degree arcs inside the frame that hold an edge point."""
    on = _on_circle(pts, c)
    ang = np.arctan2(pts[1][on] - c[1], pts[0][on] - c[0])
    hit = np.zeros(bins, dtype=bool)
    hit[((ang + np.pi) / (2 * np.pi) * bins).astype(np.int64) % bins] = True
    a = -np.pi + (np.arange(bins) + 0.5) * 2 * np.pi / bins
    u, v = c[0] + c[2] * np.cos(a), c[1] + c[2] * np.sin(a)
    inside = (u >= 2) & (u <= shape[1] - 3) & (v >= 2) & (v <= shape[0] - 3)
    if inside.sum() < bins // 3:
        return 0.0  # too little of it in the frame to tell
    return float((hit & inside).sum() / inside.sum())


def _fit_circle(pts, c, tol: float = 2.0) -> tuple[float, float, float]:
    """Least-squares circle (algebraic: u^2 + v^2 = a u + b v + c) through the edge
    points within ``tol`` px of circle c."""
    on = _on_circle(pts, c, tol)
    x, y = pts[0][on], pts[1][on]
    if x.size < 3:
        return c
    sol = np.linalg.lstsq(np.column_stack([x, y, np.ones_like(x)]), x * x + y * y, rcond=None)[0]
    u, v = 0.5 * sol[0], 0.5 * sol[1]
    return u, v, math.sqrt(max(sol[2] + u * u + v * v, 0.0))
