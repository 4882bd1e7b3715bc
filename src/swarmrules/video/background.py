"""The background of a video and the per-pixel trigger levels that separate agents from it.

All functions are pure, on arrays: ``samples`` is (k, h, w) uint8 grey frames spread over
the video, ``background`` (h, w) uint8.

- The background is the per-pixel **median** of the samples: anything that moves is gone.
- Agents that hardly move (piled in a corner, resting animals) survive the median.
  ``repair_static`` finds them: it fits a smooth lighting surface (a quadratic in x and y,
  robust to outliers such as obstacles and agents) and replaces compact, agent-sized
  regions that are darker (lighter, for light agents) than that surface by the surface.
- Contrast is measured **relative to the local background brightness** (agent and floor
  are lit by the same light), so one threshold works across uneven lighting:
  an agent pixel is one with  sign * (frame - background) > t0 * background / reference.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
from scipy import ndimage

__all__ = [
    "median_background",
    "agent_difference",
    "Differences",
    "frame_offsets",
    "noise_sigma",
    "choose_polarity",
    "contrast_threshold",
    "trigger_image",
    "agent_mask",
    "lighting_surface",
    "repair_static",
]

MIN_LEVEL = 8.0  # grey levels: the smallest threshold ever used (quantisation, codecs)
MEDIAN_FRAMES = 25


def median_background(samples: np.ndarray) -> np.ndarray:
    """(k, h, w) uint8 -> (h, w) uint8 per-pixel median (the lower one for even k) of at
    most ``MEDIAN_FRAMES`` evenly spaced samples (more cost time, not accuracy)."""
    samples = samples[:: max(1, -(-samples.shape[0] // MEDIAN_FRAMES))]
    k = samples.shape[0]
    flat = samples.reshape(k, -1).T  # (pixels, k): partition along the fast axis
    return np.partition(flat, (k - 1) // 2, axis=1)[:, (k - 1) // 2].reshape(samples.shape[1:])


def agent_difference(frames: np.ndarray, background: np.ndarray, polarity: str) -> np.ndarray:
    """(..., h, w) float32 difference, positive where a pixel looks like an agent, scaled
    to the background's reference brightness (see module doc)."""
    bg = background.astype(np.float32)
    ref = reference_level(background)
    diff = frames.astype(np.float32) - bg
    if polarity == "dark":
        diff = -diff
    return diff * (ref / np.maximum(bg, 1.0))


class Differences:
    """The agent differences of a few (k, h, w) uint8 frames less each frame's exposure
    drift: ``agent_difference(frames, background, polarity) - drift * ref / background``
    (float64, drift: (k,) in the relative units of agent_difference), thresholded by
    ``masks(t)`` exactly as ``cv2.compare(d, t, CMP_GT)`` on it, without computing it.

    The difference of a pixel depends only on its grey level f, its background level b
    and its frame, so it is computed once on a 256 x 256 table of (f, b) per frame, with
    the same float32 and float64 operations; the pixels of level b that pass a threshold
    are then those below (dark agents) or above (light) one level c(b), and the mask is a
    per-pixel comparison with c(background) (``cv2.LUT``): about 40 times less work for
    a megapixel frame than the float arrays.
    """

    def __init__(self, frames, background: np.ndarray, polarity: str, drift) -> None:
        self.frames, self.background, self.polarity = frames, background, polarity
        levels = np.arange(256, dtype=np.float32)
        # the operations of agent_difference, on every (f, b) pair
        self._scale = reference_level(background) / np.maximum(levels, 1.0)  # float32
        table = levels[:, None] - levels[None, :]
        if polarity == "dark":
            table = -table
        self._table = table * self._scale[None, :]  # float32 [f, b]
        self._drift = np.asarray(drift, dtype=np.float64).reshape(-1)

    def __len__(self) -> int:
        return len(self.frames)

    def masks(self, t: float) -> list[np.ndarray]:
        """(h, w) uint8 0/255 masks of the pixels whose difference exceeds t."""
        return [self._mask(k, float(t)) for k in range(len(self.frames))]

    def _mask(self, k: int, t: float) -> np.ndarray:
        passes = (self._table - self._drift[k] * self._scale[None, :]) > t  # [f, b]
        frame, n_pass = self.frames[k], passes.sum(axis=0)
        dark = self.polarity == "dark"
        # dark: level b passes for f < c(b); light: for f >= c(b) (rounding is monotone)
        cut = n_pass if dark else 256 - n_pass
        levels = np.arange(256)
        if not (passes == ((levels[:, None] < cut) if dark else (levels[:, None] >= cut))).all():
            return np.where(passes[frame, self.background], 255, 0).astype(np.uint8)
        if dark:
            trigger = cv2.LUT(self.background, np.minimum(cut, 255).astype(np.uint8))
            mask = cv2.compare(frame, trigger, cv2.CMP_LT)
            edge, level = cut == 256, 255  # every level passes: f = 255 too
        else:
            trigger = cv2.LUT(self.background, np.clip(cut - 1, 0, 255).astype(np.uint8))
            mask = cv2.compare(frame, trigger, cv2.CMP_GT)
            edge, level = cut == 0, 0  # every level passes: f = 0 too
        if edge.any():
            extra = (frame == level) & edge[self.background]
            mask[extra] = 255
        return mask


def reference_level(background: np.ndarray) -> float:
    """The typical background brightness (its median), at least 1."""
    return max(float(np.median(background)), 1.0)


def frame_offsets(frames: np.ndarray, background: np.ndarray, step: int = 8) -> np.ndarray:
    """(k,) exposure drift of (k, h, w) frames: the median of frame - background over a
    sub-grid of every ``step``-th pixel (agents are a small minority of pixels), whole
    grey levels. Cameras change their exposure or gain during a video; this is the shift."""
    sub = frames[:, ::step, ::step].astype(np.int16) - background[::step, ::step].astype(np.int16)
    return np.rint(np.median(sub.reshape(sub.shape[0], -1), axis=1))


def noise_sigma(samples: np.ndarray, background: np.ndarray) -> float:
    """Robust per-pixel noise (grey levels): 1.4826 x the median absolute deviation of
    frame - background - the frame's exposure drift (``frame_offsets``), over at most 8
    samples (agents are a small minority of pixels). Without removing the drift a camera
    whose exposure wanders by a few levels reads as three times noisier than it is."""
    sub = samples[:: max(1, samples.shape[0] // 8)][:8]
    diff = sub.astype(np.int16) - background.astype(np.int16)
    diff -= frame_offsets(sub, background).astype(np.int16)[:, None, None]
    return 1.4826 * float(np.median(np.abs(diff)))


def _candidate_floor(sigma: float) -> float:
    """A difference this large is certainly not noise."""
    return max(6.0 * sigma, 2.0 * MIN_LEVEL)


def choose_polarity(
    samples: np.ndarray, background: np.ndarray, surface: np.ndarray, sigma: float
) -> str | None:
    """ "dark" or "light": the side with more pixels far from the background; None when no
    pixel of any sample is.

    A pixel counts only when it is far, on the same side, from both the median background
    and the smooth lighting surface: where an agent sat still for most of the video the
    median holds the agent, and the floor shown there before it arrived would otherwise
    look like an agent of the opposite polarity.
    """
    floor = _candidate_floor(sigma)
    frames = samples.astype(np.float32)
    bg = background.astype(np.float32)
    dark = ((frames < bg - floor) & (frames < surface - floor)).sum()
    light = ((frames > bg + floor) & (frames > surface + floor)).sum()
    if max(dark, light) == 0:
        return None
    return "dark" if dark >= light else "light"


def contrast_threshold(diff: np.ndarray, sigma: float) -> float | None:
    """t0: half the agents' contrast, from (..., h, w) agent differences; None when no
    pixel stands out. Half the contrast keeps the thresholded area of a sharp agent equal
    to its true area and leaves room for blur on both sides."""
    floor = _candidate_floor(sigma)
    strong = diff[diff > floor]
    if strong.size < 4:
        return None
    contrast = float(np.percentile(strong, 90))
    return max(0.5 * contrast, 5.0 * sigma, MIN_LEVEL)


def trigger_image(background: np.ndarray, t0: float, sigma: float, polarity: str) -> np.ndarray:
    """(h, w) uint8 level that a frame pixel must pass to be an agent pixel.

    dark: frame < trigger; light: frame > trigger. The margin t0 scales with the local
    brightness (relative contrast) and never drops below the noise floor.
    """
    bg = background.astype(np.float32)
    margin = np.maximum(t0 * bg / reference_level(background), max(5.0 * sigma, MIN_LEVEL))
    if polarity == "dark":
        # frame < bg - margin  <=>  frame < ceil(bg - margin) for whole grey levels
        return np.clip(np.ceil(bg - margin), 0, 255).astype(np.uint8)
    return np.clip(np.floor(bg + margin), 0, 255).astype(np.uint8)


def agent_mask(frame: np.ndarray, trigger: np.ndarray, polarity: str, offset: int = 0):
    """(h, w) uint8 0/255 mask of agent pixels of one frame; ``offset``: the frame's
    exposure drift in grey levels (``frame_offsets``), added to the trigger."""
    op = cv2.CMP_LT if polarity == "dark" else cv2.CMP_GT
    if offset:
        trigger = cv2.add(trigger, offset) if offset > 0 else cv2.subtract(trigger, -offset)
    return cv2.compare(frame, trigger, op)


def lighting_surface(background: np.ndarray, iterations: int = 6) -> np.ndarray:
    """(h, w) float32: a quadratic surface a + bx + cy + dx^2 + exy + fy^2 fitted to the
    background by least squares, iteratively ignoring pixels more than 2.5 robust sigmas
    away (agents, obstacles, edges). Fitted on a <= 48 x 48 reduced image for speed."""
    h, w = background.shape
    f = max(1, math.ceil(max(h, w) / 48))
    small = cv2.resize(background, (max(1, w // f), max(1, h // f)), interpolation=cv2.INTER_AREA)
    sh, sw = small.shape
    # coordinates of the reduced pixels' centres, in full-image pixel units, normalised
    ys, xs = np.mgrid[0:sh, 0:sw]
    x = ((xs + 0.5) * (w / sw) - 0.5) / max(w - 1, 1)
    y = ((ys + 0.5) * (h / sh) - 0.5) / max(h - 1, 1)
    design = np.stack([np.ones_like(x), x, y, x * x, x * y, y * y], axis=-1).reshape(-1, 6)
    z = small.reshape(-1).astype(np.float64)
    keep = np.ones(z.size, dtype=bool)
    coef = np.zeros(6)
    for _ in range(iterations):
        if keep.sum() < 12:
            break
        a = design[keep]
        # normal equations: a 6 x 6 solve, far cheaper than lstsq on thousands of rows
        coef = np.linalg.solve(a.T @ a + 1e-9 * np.eye(6), a.T @ z[keep])
        resid = z - design @ coef
        spread = 1.4826 * float(np.median(np.abs(resid[keep]))) + 0.5
        keep = np.abs(resid) <= 2.5 * spread
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    xx /= max(w - 1, 1)
    yy /= max(h - 1, 1)
    c = coef.astype(np.float32)
    return c[0] + c[1] * xx + c[2] * yy + c[3] * xx * xx + c[4] * xx * yy + c[5] * yy * yy


def repair_static(
    background: np.ndarray,
    surface: np.ndarray,
    polarity: str,
    t0: float,
    agent_area: float,
    max_area: float,
) -> tuple[np.ndarray, int, np.ndarray]:
    """Remove agents that stayed put (so survived the median) from the background.

    A region is taken for static agents when it is darker (lighter) than the lighting
    ``surface`` (see ``lighting_surface``) by at least t0/2 (relative), covers between
    half an agent and ``max_area`` pixels, is at least 0.4 agent-radii thick (thin lines
    such as the arena's rim stay) and its core reaches the full threshold t0. It is
    replaced by the surface, grown by a few pixels to cover blurred edges. Returns
    (background, regions replaced, areas of the regions in pixels).
    """
    bg = background.astype(np.float32)
    ref = reference_level(background)
    resid = (surface - bg) if polarity == "dark" else (bg - surface)
    resid *= ref / np.maximum(surface, 1.0)
    mask = (resid > 0.5 * t0).astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    if n <= 1:
        return background, 0, np.zeros(0)
    thick = cv2.distanceTransform(mask, cv2.DIST_L2, 3)
    r_eq = math.sqrt(agent_area / math.pi)
    areas = stats[1:, cv2.CC_STAT_AREA].astype(np.float64)
    ids = np.arange(1, n)
    in_range = (areas >= 0.5 * agent_area) & (areas <= max_area)
    thickness = ndimage.maximum(thick, labels, ids)
    peak = ndimage.maximum(resid, labels, ids)
    chosen = ids[in_range & (thickness >= 0.4 * r_eq) & (peak >= t0)]
    if chosen.size == 0:
        return background, 0, np.zeros(0)
    region = np.isin(labels, chosen).astype(np.uint8)
    grow = max(2, round(0.15 * r_eq))
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * grow + 1, 2 * grow + 1))
    region = cv2.dilate(region, kernel).astype(bool)
    fixed = background.copy()
    fixed[region] = np.clip(surface[region] + 0.5, 0, 255).astype(np.uint8)
    return fixed, int(chosen.size), areas[chosen - 1]
