"""Learning the segmentation of a video from the number of agents it shows (``--count``).

With the count N known, the video says which threshold is right: the one at which the
sample frames most often read as exactly N agents. For each candidate threshold (from
the noise floor up to twice the agents' contrast) the blobs of a few samples are
measured; the agent area is first the median of the N largest blobs of frames where they
are alike, then the median of the lone agents of the *clean* frames: those whose blobs
of at least 0.4 agents each hold a whole number of agents (within 0.35), N in all, with
nothing else over a quarter of an agent (no piece cut off, no speck passing for an
animal, touching pairs allowed). Low thresholds merge neighbours and shadows, high ones
cut bodies into pieces; the threshold kept is the geometric middle of the run of
thresholds with the most clean frames. Body area and shape are then measured on the
clean frames only, so neither specks nor touching pairs enter them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from swarmrules.video.background import Differences
from swarmrules.video.detect import MIN_BLOB, blob_pixels, find_blobs
from swarmrules.video.split import shape_of

__all__ = ["Segmentation", "clean_frames", "learn_segmentation"]

CANDIDATES = 10  # thresholds tried
LEARN_FRAMES = 16  # samples measured per threshold


@dataclass(frozen=True)
class Segmentation:
    """threshold: grey levels (relative contrast, see ``background``); area: pixels of
    one agent; shape: (2,) covariance eigenvalues of one agent's pixels (major, minor);
    clean: share of the samples that show exactly the N agents apart."""

    threshold: float
    area: float
    shape: np.ndarray | None
    clean: float

    @property
    def length(self) -> float:
        """Body length, pixels: a rod of length L has variance L^2 / 12 along itself."""
        if self.shape is None:
            return 2.0 * math.sqrt(self.area / math.pi)
        return math.sqrt(12.0 * float(self.shape[0]))


def clean_frames(areas: list[np.ndarray], count: int) -> tuple[np.ndarray, float]:
    """((k,) bool clean frames, agent area) from each frame's blob areas (see module doc);
    the area is NaN when no frame has ``count`` blobs."""
    tops = [np.sort(a)[::-1] for a in areas]
    apart = [t[:count] for t in tops if t.size >= count and t[0] <= 1.6 * t[count - 1]]
    if apart:
        area = float(np.median(np.concatenate(apart)))
    else:  # agents always touch (rows of robots): the blobs' total over the count
        totals = [t[t >= 0.05 * t[0]].sum() / count for t in tops if t.size]
        if not totals:
            return np.zeros(len(areas), dtype=bool), math.nan
        area = float(np.median(totals))
        if _no_lone_agent(tops, area):  # a count far above what the video shows
            return np.zeros(len(areas), dtype=bool), math.nan
    for _ in range(2):  # the area of the clean frames' lone agents only
        clean = np.array([_consistent(t, area, count) for t in tops])
        lone = [t[np.abs(t / area - 1.0) < 0.35] for t, c in zip(tops, clean, strict=True) if c]
        lone = np.concatenate(lone) if lone else np.zeros(0)
        if lone.size == 0:
            break
        area = float(np.median(lone))
    return clean, area


def _no_lone_agent(tops: list[np.ndarray], area: float) -> bool:
    """Whether no blob of any frame would hold a single agent: then the count is a
    multiple of what the video shows (touching animals or robots leave some apart)."""
    wholes = [np.rint(t[t >= 0.4 * area] / area) for t in tops]
    return bool(np.concatenate(wholes).min(initial=2) >= 2)


def _consistent(areas: np.ndarray, area: float, count: int) -> bool:
    """Whether blob areas (descending) read as exactly ``count`` agents of ``area``: the
    blobs of at least 0.4 agents hold a whole number of agents each (within 0.35), add
    up to ``count``, and every other blob is under a quarter of an agent."""
    ratio = areas / area
    big = ratio[ratio >= 0.4]
    if big.size == 0 or (ratio < 0.4).any() and ratio[ratio < 0.4].max() >= 0.25:
        return False
    whole = np.maximum(np.rint(big), 1)
    return int(whole.sum()) == count and bool((np.abs(big - whole) < 0.35).all())


def _plateau(scores: list[float], slack: float) -> tuple[int, int]:
    """(first, last) index of the run of thresholds scoring within ``slack`` of the best
    (the first such run; one sample more or less is chance): between cutting bodies into
    pieces on one side and merging neighbours on the other."""
    best = max(scores)
    lo = hi = scores.index(best)
    while lo > 0 and scores[lo - 1] >= best - slack:
        lo -= 1
    while hi + 1 < len(scores) and scores[hi + 1] >= best - slack:
        hi += 1
    return lo, hi


def _measure(diff: Differences, t: float, count: int):
    """(share of clean frames, agent area, clean flags, blobs, masks) at threshold t."""
    masks = diff.masks(t)
    blobs = [find_blobs(m, MIN_BLOB) for m in masks]
    clean, area = clean_frames([b.areas for b in blobs], count)
    return float(clean.mean()), area, clean, blobs, masks


def learn_segmentation(diff: Differences, count: int, floor: float, top: float) -> Segmentation:
    """The segmentation of the agent differences (drift removed, positive where a pixel
    looks like an agent) of at most ``LEARN_FRAMES`` sample frames showing ``count``
    agents; thresholds from ``floor`` (noise) to ``top`` (the agents' contrast) are
    tried."""
    thresholds = np.geomspace(floor, max(top, 1.01 * floor), CANDIDATES)
    scores = [_measure(diff, t, count)[0] for t in thresholds]
    lo, hi = _plateau(scores, 1.5 / len(diff))
    # the plateau's geometric middle as a value, not one of the candidates: the choice
    # then does not hang on where the grid of candidates happens to fall
    t0 = float(math.sqrt(thresholds[lo] * thresholds[hi]))
    score, area, clean, blobs, masks = _measure(diff, t0, count)
    if not math.isfinite(area):
        return Segmentation(t0, math.nan, None, 0.0)
    found = []
    for keep, b, m in zip(clean, blobs, masks, strict=True):
        if keep:
            for j in np.flatnonzero(np.abs(b.areas / area - 1.0) < 0.35):
                found.append(shape_of(blob_pixels(b.contours[j], m)))
    shape = np.median(np.stack(found), axis=0) if found else None
    return Segmentation(t0, area, shape, score)
