"""Blobs of agent pixels in one frame, and how many agents each blob holds.

Blobs are the contours of the agent mask (``cv2.findContours``, which on this kind of
sparse mask is several times faster than ``connectedComponentsWithStats``, whose
statistics pass visits every pixel). A blob's area is its pixel count, recovered from
its outer contour polygon by Pick's theorem (polygon area + boundary points / 2 + 1)
minus the pixels of its holes (polygon area - boundary points / 2 + 1 each: the gaps
inside a pile of agents are not agent); its position is the centroid of the polygon
with its holes taken out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

__all__ = [
    "Blobs",
    "find_blobs",
    "blob_pixels",
    "estimate_agent_area",
    "agent_counts",
    "estimate_count",
]

MIN_BLOB = 4.0  # pixels: smaller specks are never agents
COMPACT = 0.3  # roundness below which a blob is a sliver (e.g. the edge of a moved agent)


@dataclass(frozen=True)
class Blobs:
    """centroids: (k, 2) pixel coordinates (u, v); areas: (k,) pixels; roundness: (k,)
    4 pi area / perimeter^2 of the contour (1 for a disc, about 0.6 for an animal three
    times as long as wide, near 0 for slivers); contours: k arrays (points, 1, 2) int32,
    as cv2 returns them."""

    centroids: np.ndarray
    areas: np.ndarray
    roundness: np.ndarray
    contours: list

    def compact(self, limit: float = COMPACT) -> np.ndarray:
        """(j,) areas of the blobs at least ``limit`` round: no slivers, no fragments."""
        return self.areas[self.roundness >= limit]


def find_blobs(mask: np.ndarray, min_area: float = MIN_BLOB, max_area: float = math.inf) -> Blobs:
    """The blobs of a (h, w) uint8 0/255 mask whose area is within [min_area, max_area]."""
    contours, hierarchy = cv2.findContours(mask, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    holes = _holes(contours, hierarchy)
    cents, areas, round_, kept = [], [], [], []
    for i, c in enumerate(contours):
        if hierarchy[0, i, 3] >= 0:
            continue  # a hole: accounted for with its blob
        m = cv2.moments(c)
        m00, m10, m01 = m["m00"], m["m10"], m["m01"]
        area = m00 + 0.5 * len(c) + 1.0  # Pick: interior + boundary pixels
        for h in holes.get(i, ()):
            mh = cv2.moments(h)
            m00, m10, m01 = m00 - mh["m00"], m10 - mh["m10"], m01 - mh["m01"]
            area -= mh["m00"] - 0.5 * len(h) + 1.0
        if area < min_area or area > max_area:
            continue
        perimeter = cv2.arcLength(c, True)
        round_.append(4.0 * math.pi * m["m00"] / perimeter**2 if perimeter > 0 else 0.0)
        if m00 > 1e-9:
            cents.append((m10 / m00, m01 / m00))
        else:  # a line or a single pixel: the polygon has no area
            p = c.reshape(-1, 2)
            cents.append((float(p[:, 0].mean()), float(p[:, 1].mean())))
        areas.append(area)
        kept.append(c)
    return Blobs(
        np.asarray(cents, dtype=np.float64).reshape(-1, 2),
        np.asarray(areas, dtype=np.float64),
        np.asarray(round_, dtype=np.float64),
        kept,
    )


def _holes(contours, hierarchy) -> dict[int, list]:
    """{index of an outer contour: its hole contours} from a RETR_CCOMP hierarchy."""
    out: dict[int, list] = {}
    if hierarchy is None:
        return out
    for i, parent in enumerate(hierarchy[0, :, 3]):
        if parent >= 0:
            out.setdefault(int(parent), []).append(contours[i])
    return out


def blob_pixels(contour: np.ndarray, mask: np.ndarray, max_points: int = 4000) -> np.ndarray:
    """(m, 2) float64 pixel coordinates (u, v) of the mask's pixels inside a contour (so
    not its holes), thinned to a regular sub-grid (every 2nd, 3rd ... pixel) when the
    blob has more than ``max_points``."""
    x, y, w, h = cv2.boundingRect(contour)
    local = np.zeros((h, w), dtype=np.uint8)
    cv2.drawContours(local, [contour - np.array([x, y], dtype=contour.dtype)], -1, 255, -1)
    cv2.bitwise_and(local, mask[y : y + h, x : x + w], dst=local)
    step = max(1, math.ceil(math.sqrt(cv2.countNonZero(local) / max_points)))
    if step > 1:
        local = local[step // 2 :: step, step // 2 :: step]
    rows, cols = np.nonzero(local)
    off = step // 2
    return np.stack([cols * step + off + x, rows * step + off + y], axis=1).astype(np.float64)


def estimate_agent_area(areas_per_frame: list[np.ndarray], expected: int | None) -> float | None:
    """The area (pixels) of one agent, from the areas of the compact blobs of sample frames.

    Touching agents make bigger blobs, so only the frames least affected are used: those
    with exactly the expected number of blobs when it is known and such frames exist,
    else those with the most blobs (at least 90% of the largest number; a pair that
    stays together all video long must not pass for one agent). The estimate is the
    median blob area there, refined once as the median of the blobs within [0.6, 1.6]
    times it.
    """
    counts = np.array([a.size for a in areas_per_frame])
    if counts.size == 0 or counts.max() == 0:
        return None
    if expected is not None and (counts == expected).any():
        chosen = counts == expected
    else:
        chosen = counts >= 0.9 * counts.max()
    areas = np.concatenate([a for a, c in zip(areas_per_frame, chosen, strict=True) if c])
    first = float(np.median(areas))
    near = areas[(areas >= 0.6 * first) & (areas <= 1.6 * first)]
    return float(np.median(near)) if near.size else first


def agent_counts(areas: np.ndarray, agent_area: float, expected: int | None = None) -> np.ndarray:
    """(k,) agents in each blob: its area in agent areas, rounded, at least 1.

    With an expected count the total is nudged towards it, one agent at a time, only
    where the area is ambiguous: a blob whose area exceeds its count by a quarter of an
    agent or more gets one more (heavily overlapping agents cover less than two areas),
    the largest excess first; a blob of several agents short of its count by a quarter
    or more gets one fewer. A lone agent is never split because another one is missing.
    """
    ratio = np.asarray(areas, dtype=np.float64) / agent_area
    counts = np.maximum(1, np.rint(ratio)).astype(np.int64)
    if expected is None or counts.size == 0:
        return counts
    while counts.sum() < expected:
        excess = ratio - counts
        j = int(np.argmax(excess))
        if excess[j] < 0.25:
            break
        counts[j] += 1
    while counts.sum() > expected:
        short = np.where(counts > 1, ratio - counts, np.inf)
        j = int(np.argmin(short))
        if short[j] > -0.25:
            break
        counts[j] -= 1
    return counts


def estimate_count(areas_per_frame: list[np.ndarray], agent_area: float) -> int:
    """The number of agents: the most common per-frame total of ``agent_counts`` (the
    larger on a tie, as agents are more often hidden than invented).

    Frames where every blob is one agent are the most reliable (a pile of k overlapping
    agents covers less than k agent areas), so only they are used when there are any.
    """
    counts = [agent_counts(a, agent_area) for a in areas_per_frame]
    single = [c for c in counts if c.size and (c == 1).all()]
    totals = np.array([int(c.sum()) for c in (single or counts)])
    values, freq = np.unique(totals, return_counts=True)
    return int(values[freq == freq.max()].max())
