"""What one agent looks like in one frame: its orientation and an aligned body crop.

For every lone agent (a blob holding one agent) the tracker keeps a small feature vector,
the raw material of the identity model (``identity.py``), and the body's axis, the raw
material of the heading:

- the **orientation** is the major axis of the blob (second moments of its contour), an
  angle in (-pi, pi]; its sign is chosen so that the end carrying more of the agent's
  contrast comes first (a fish's head is broader and darker than its tail). Motion
  settles it later (``identity.headings``);
- the **crop** is the frame resampled (``cv2.warpAffine``, bilinear) on a ``CROP_L`` x
  ``CROP_W`` grid laid along that axis and scaled to the body length, so every crop of
  one animal shows the same body parts in the same cells whatever way it swims; it is
  divided by the floor brightness under it (lighting and exposure drop out).

Features (``FEATURES`` floats): the crop's cells, then the log body area and the log
length and width from the moments. idtracker.ai trains a convolutional network on such
aligned crops; a linear model over these few cells is what a CPU affords at hundreds of
frames per second (see docs/model.md, "Video").
"""

from __future__ import annotations

import math

import cv2
import numpy as np

__all__ = ["CROP_L", "CROP_W", "FEATURES", "describe", "turn_round"]

CROP_L, CROP_W = 24, 8  # cells along and across the body
SPAN_L, SPAN_W = 1.0, 0.3  # body lengths the crop covers along and across the body
FEATURES = CROP_L * CROP_W + 3


def describe(
    frame: np.ndarray, contour: np.ndarray, length: float, floor: float, polarity: str
) -> tuple[np.ndarray, float]:
    """((FEATURES,) float32 features, orientation in radians) of the lone agent whose
    blob is ``contour`` in a (h, w) uint8 ``frame``; length: one agent's body length,
    pixels; floor: the background brightness there."""
    m = cv2.moments(contour)
    m00 = max(m["m00"], 1e-9)
    cx, cy = m["m10"] / m00, m["m01"] / m00
    mu20, mu02, mu11 = m["mu20"] / m00, m["mu02"] / m00, m["mu11"] / m00
    theta = 0.5 * math.atan2(2.0 * mu11, mu20 - mu02)
    half_tr = 0.5 * (mu20 + mu02)
    root = math.sqrt(max(0.25 * (mu20 - mu02) ** 2 + mu11 * mu11, 0.0))
    major, minor = max(half_tr + root, 1e-3), max(half_tr - root, 1e-3)
    crop = _crop(frame, cx, cy, theta, length, floor, polarity)
    half = CROP_L // 2
    if crop[:, :half].sum() > crop[:, half:].sum():  # the heavier end first along theta
        crop, theta = crop[::-1, ::-1], _wrap(theta + math.pi)
    extra = np.array([math.log(m00), 0.5 * math.log(major), 0.5 * math.log(minor)])
    return np.concatenate([crop.ravel(), extra]).astype(np.float32), theta


def _crop(frame, cx, cy, theta, length, floor, polarity) -> np.ndarray:
    """(CROP_W, CROP_L) contrast of the frame on a grid along the body axis, ``SPAN_L``
    lengths long and ``SPAN_W`` wide, centred on the blob; column j runs along ``theta``."""
    span_l, span_w = SPAN_L * length, SPAN_W * length
    c, s = math.cos(theta), math.sin(theta)
    # cell (j, i) -> source pixel: centre + (j - (L-1)/2) sl axis + (i - (W-1)/2) sw normal
    sl, sw = span_l / CROP_L, span_w / CROP_W
    ox = cx - c * sl * (CROP_L - 1) / 2 + s * sw * (CROP_W - 1) / 2
    oy = cy - s * sl * (CROP_L - 1) / 2 - c * sw * (CROP_W - 1) / 2
    inverse = np.array([[c * sl, -s * sw, ox], [s * sl, c * sw, oy]], dtype=np.float64)
    crop = cv2.warpAffine(
        frame,
        inverse,
        (CROP_L, CROP_W),
        flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
        borderMode=cv2.BORDER_REPLICATE,
    ).astype(np.float32)
    contrast = (floor - crop) if polarity == "dark" else (crop - floor)
    return np.maximum(contrast, 0.0) / max(floor, 1.0)


def turn_round(feats: np.ndarray, flip: np.ndarray) -> np.ndarray:
    """(..., FEATURES) features with the crops of the agents where ``flip`` (...,) bool
    seen from the other end: rotating the grid by pi about its centre maps cell (i, j)
    onto (W-1-i, L-1-j), so the cells are reversed exactly."""
    out = feats.copy()
    cells = out[flip, : CROP_L * CROP_W].reshape(-1, CROP_W, CROP_L)
    out[flip, : CROP_L * CROP_W] = cells[:, ::-1, ::-1].reshape(cells.shape[0], -1)
    return out


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi
