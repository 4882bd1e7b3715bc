"""Tracking a video back to a trajectory (SPEC §6).

Two sequential passes over the video (frames are only ever read in order):

1. **sample**: evenly spaced frames, the frame count and rate. From them: the background
   (per-pixel median), the arena and the calibration, the noise level, the polarity
   (dark agents on a light floor or the reverse), the threshold (half the agents'
   relative contrast), agents that never moved removed from the background, the area of
   one agent and the number of agents;
2. **track**: in each frame, threshold against the background, take the blobs within the
   area range, give each blob its number of agents (area / agent area, nudged towards the
   expected count), split blobs of several agents by k-means started from the predicted
   positions, and link the positions into identities (``link.Linker``).

Then identities are swapped back where agents crossed (``link.resolve_crossings``), short
gaps are bridged, pixels become metres, and the result is a ``Trajectory``
with one frame per video frame (dt = 1 / fps), or resampled onto ``tick``.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from swarmrules.errors import InputError
from swarmrules.observation import Trajectory, resample
from swarmrules.observation.formats import BOUNDARIES, WORLD_NUMBERS
from swarmrules.video import background as bgm
from swarmrules.video.appearance import FEATURES, describe, turn_round
from swarmrules.video.calibration import Calibration, calibrate, roi_slices
from swarmrules.video.detect import (
    COMPACT,
    MIN_BLOB,
    agent_counts,
    blob_pixels,
    estimate_agent_area,
    estimate_count,
    find_blobs,
)
from swarmrules.video.identity import IdentityResult, assign_identities, headings
from swarmrules.video.learn import LEARN_FRAMES, Segmentation, learn_segmentation
from swarmrules.video.link import Linker, bridge_gaps, crossing_events, resolve_crossings
from swarmrules.video.split import shape_of, split_blob
from swarmrules.video.videoio import (
    check_video_file,
    iter_gray_frames,
    luma_works,
    open_capture,
    read_mask,
    read_samples,
    read_sidecar,
)

__all__ = ["TrackOptions", "TrackResult", "DetectionModel", "track_video"]

SAMPLE_BYTES = 64e6  # memory for the sample frames of the first pass
CACHE_BYTES = 1e9  # videos up to this many bytes of grey frames are decoded only once
OVERLAP = 0.8  # split centres nearer than this many agent diameters: agents overlap
MOVING = 25  # grey levels off the background: a pixel where something moved
OUTSIDE_SHARE = 0.5  # of the moving pixels, outside a faint or round arena at most


@dataclass(frozen=True, kw_only=True)
class TrackOptions:
    """Options of the tracker; None means "find it from the video".

    roi: (x, y, width, height) pixels, the arena's rectangle (detection stays inside it);
    mask: path of an image the size of a frame, white where the arena is (the rest is
    ignored; without roi the arena is the white region's bounding box); arena: (width,
    height) metres; scale: pixels per metre; count: number of agents;
    area: (min, max) blob area in pixels (blobs outside are ignored); agent_area: area of
    one agent in pixels (for splitting); polarity: "auto", "dark" (dark agents on a light
    floor) or "light"; threshold: grey levels an agent pixel differs from the floor by
    (at the floor's median brightness); background: "auto" (median, then agents that
    never moved removed) or "median"; max_gap: longest run of missing frames bridged;
    gate: largest distance (pixels) an agent moves between frames; fps: frame rate when
    the file's is missing or wrong; tick: resample onto this many seconds per frame;
    max_frames: track only the first this many frames (None: all).
    """

    roi: tuple[float, float, float, float] | None = None
    mask: str | None = None
    arena: tuple[float, float] | None = None
    scale: float | None = None
    count: int | None = None
    area: tuple[float, float] | None = None
    agent_area: float | None = None
    polarity: str = "auto"
    threshold: float | None = None
    background: str = "auto"
    max_gap: int = 10
    gate: float | None = None
    fps: float | None = None
    tick: float | None = None
    max_samples: int = 48
    max_frames: int | None = None

    def __post_init__(self) -> None:
        if self.polarity not in ("auto", "dark", "light"):
            raise InputError(f"polarity must be auto, dark or light, got {self.polarity!r}")
        if self.background not in ("auto", "median"):
            raise InputError(f"background must be auto or median, got {self.background!r}")
        positive = {
            "scale": self.scale,
            "agent area": self.agent_area,
            "threshold": self.threshold,
            "gate": self.gate,
            "fps": self.fps,
            "tick": self.tick,
        }
        for name, value in positive.items():
            if value is not None and not (math.isfinite(value) and value > 0):
                raise InputError(f"{name} must be a positive number, got {value}")
        if self.count is not None and not 1 <= self.count <= 100_000:
            raise InputError(f"count must be a whole number >= 1, got {self.count}")
        if self.max_gap < 0:
            raise InputError(f"max gap must be >= 0 frames, got {self.max_gap}")
        if self.max_frames is not None and self.max_frames < 2:
            raise InputError(f"frames must be at least 2, got {self.max_frames}")
        if self.max_samples < 3:
            raise InputError("max_samples must be at least 3")
        if self.area is not None and not 0 <= self.area[0] < self.area[1]:
            raise InputError(
                f"area range must be MIN MAX with 0 <= MIN < MAX pixels, got {self.area}"
            )
        if self.arena is not None and min(self.arena) <= 0:
            raise InputError(f"arena must be positive metres, got {self.arena}")
        if self.roi is not None and (self.roi[2] < 2 or self.roi[3] < 2 or min(self.roi[:2]) < 0):
            raise InputError(f"region must be X Y W H pixels with W, H >= 2, got {self.roi}")


@dataclass(frozen=True)
class DetectionModel:
    """What the first pass learnt. trigger: (h, w) uint8 per-pixel level (see
    ``background.trigger_image``); areas in pixels; gate in pixels per frame."""

    polarity: str
    threshold: float
    noise: float
    trigger: np.ndarray
    agent_area: float
    min_area: float
    max_area: float
    count: int
    gate: float
    static_regions: int
    shape: np.ndarray | None  # (2,) covariance eigenvalues of one agent's pixels
    clean: float | None = None  # share of samples showing the N agents apart (count given)
    floor: np.ndarray | None = None  # (h/8, w/8) background sub-grid
    drift: bool = False  # whether exposure drift is followed (count given)

    @property
    def body_length(self) -> float:
        """Pixels: a rod of length L has variance L^2 / 12 along itself."""
        if self.shape is None:
            return 2.0 * math.sqrt(self.agent_area / math.pi)
        return math.sqrt(12.0 * float(self.shape[0]))

    def offset(self, frame: np.ndarray) -> int:
        """The frame's exposure drift, grey levels (``background.frame_offsets``)."""
        if not self.drift:
            return 0
        # every 16th pixel: about 4,000 of a megapixel frame, plenty for a median
        return int(bgm.frame_offsets(frame[None, ::16, ::16], self.floor[::2, ::2], 1)[0])

    def summary(self) -> dict:
        return {
            "polarity": self.polarity,
            "threshold": round(self.threshold, 2),
            "noise_sigma": round(self.noise, 2),
            "agent_area_px": round(self.agent_area, 1),
            "area_range_px": [round(self.min_area, 1), _json_num(self.max_area)],
            "gate_px": round(self.gate, 2),
            "static_regions_removed": self.static_regions,
            "agent_shape_px": None if self.shape is None else [round(v, 2) for v in self.shape],
            "frames_clean": None if self.clean is None else round(self.clean, 3),
        }


@dataclass
class TrackResult:
    """trajectory: metres (dt = 1/fps, or the tick); pixels: (frames, n, 2) raw tracked
    pixel positions (NaN: not detected); detected: (frames, n) bool; summary: the
    figures printed by the CLI; warnings: one string each."""

    trajectory: Trajectory
    pixels: np.ndarray
    detected: np.ndarray
    calibration: Calibration
    model: DetectionModel
    summary: dict
    warnings: list[str] = field(default_factory=list)
    headings: np.ndarray | None = None  # (frames, n) radians in the image (NaN: unknown)
    identities: IdentityResult | None = None  # fragments and the appearance model


def _sidecar_world(record: dict) -> dict | None:
    """The world settings a render sidecar carries (tick, speed, ... of the simulation
    it drew), keeping only well-formed values: the sidecar is untrusted JSON."""
    world = record.get("world")
    if not isinstance(world, dict):
        return None
    out = {
        k: float(v)
        for k, v in world.items()
        if k in WORLD_NUMBERS and isinstance(v, int | float) and not isinstance(v, bool)
        if math.isfinite(v) and v > 0
    }
    if world.get("boundary") in BOUNDARIES:
        out["boundary"] = world["boundary"]
    return out or None


def _json_num(v: float):
    return None if not math.isfinite(v) else round(float(v), 1)


def _no_agents(path: Path, why: str) -> InputError:
    return InputError(f"no agents found in {path}: {why}")


def learn_model(
    samples: np.ndarray, background: np.ndarray, opts: TrackOptions, path: Path
) -> DetectionModel:
    """The detection model from (k, h, w) uint8 samples and their (h, w) median."""
    sigma = bgm.noise_sigma(samples, background)
    surface = bgm.lighting_surface(background)
    if opts.count and opts.count > 0.907 * background.size / MIN_BLOB:
        raise InputError(  # not even agents of the smallest blob fit: refuse before learning
            f"--count {opts.count} agents of at least {MIN_BLOB:g} px do not fit in the"
            f" {background.size} px frame of {path}"
        )
    if opts.count and not (opts.threshold or opts.agent_area or opts.area):
        return _learn_counted(samples, background, surface, sigma, opts, path)
    polarity, t0 = _polarity_and_threshold(samples, background, surface, sigma, opts, path)
    lo, hi = opts.area if opts.area else (MIN_BLOB, math.inf)
    lo = max(lo, MIN_BLOB)

    def blobs_of(trig: np.ndarray) -> list:
        return [find_blobs(bgm.agent_mask(s, trig, polarity), lo, hi) for s in samples]

    trigger = bgm.trigger_image(background, t0, sigma, polarity)
    blobs = blobs_of(trigger)
    area = opts.agent_area or estimate_agent_area([b.compact() for b in blobs], opts.count)
    if area is None:
        raise _no_agents(path, f"no {polarity} blob within the area range in any frame")
    static = 0
    if opts.background == "auto":
        limit = (opts.count * area * 1.5) if opts.count else 0.5 * background.size
        repaired, static, _ = bgm.repair_static(background, surface, polarity, t0, area, limit)
        if static:
            # agents that sat still left slivers in the first estimate: measure again
            trigger = bgm.trigger_image(repaired, t0, sigma, polarity)
            blobs = blobs_of(trigger)
            if not opts.agent_area:
                area = estimate_agent_area([b.compact() for b in blobs], opts.count) or area
    min_area = lo if opts.area else max(lo, 0.3 * area)
    areas = [b.areas[(b.areas >= min_area) & (b.areas <= hi)] for b in blobs]
    count = opts.count or estimate_count(areas, area)
    if count < 1 or not any(a.size for a in areas):
        raise _no_agents(path, "no blob of an agent's size in any frame")
    if opts.count:
        _check_count(path, opts.count, area, background.size, areas)
    return DetectionModel(
        polarity=polarity,
        threshold=float(t0),
        noise=sigma,
        trigger=trigger,
        agent_area=float(area),
        min_area=min_area,
        max_area=hi,
        count=count,
        gate=opts.gate or max(2.0 * math.sqrt(area / math.pi), 3.0),
        static_regions=static,
        shape=_agent_shape(samples, trigger, polarity, blobs, area),
    )


def _check_count(path, count: int, area: float, pixels: int, areas: list) -> None:
    """Refuse a --count the video cannot hold: more agents of one agent's area than fit in
    the arena (discs cover at most 90.7% of a plane), or over twice the agents' area seen
    in the fullest sampled frame (hidden and overlapping agents allowed for)."""
    fit = int(0.907 * pixels / area)
    seen = max(float(a.sum()) for a in areas) / area
    if count > fit:
        raise InputError(
            f"--count {count} agents of {area:.0f} px do not fit in the {pixels} px arena of"
            f" {path} (at most {fit})"
        )
    if count > 2 * seen + 1:
        raise InputError(
            f"--count {count}, but the fullest sampled frame of {path} shows the area of about"
            f" {seen:.0f} agents of {area:.0f} px"
        )


def _learn_counted(samples, background, surface, sigma, opts, path) -> DetectionModel:
    """The detection model when the number of agents is known (``learn.py``): threshold,
    area and shape consistent with the count. Agents that never moved are removed from
    the background only when the samples show fewer agents than the count and the repair
    makes more frames clean (a dark tank wall must not become a permanent agent)."""
    polarity, top = _polarity_and_threshold(samples, background, surface, sigma, opts, path)
    floor = max(5.0 * sigma, bgm.MIN_LEVEL)
    few = samples[:: max(1, samples.shape[0] // LEARN_FRAMES)][:LEARN_FRAMES]

    def learn(bg: np.ndarray) -> Segmentation:
        # the frame's drift, in the relative units of agent_difference
        drift = _signed(bgm.frame_offsets(few, bg), polarity)
        diff = bgm.Differences(few, bg, polarity, drift)
        return learn_segmentation(diff, opts.count, floor, 2.0 * top)

    seg, static, bg = learn(background), 0, background
    if opts.background == "auto" and math.isfinite(seg.area) and seg.clean < 0.5:
        limit = opts.count * seg.area * 1.5
        fixed, regions, _ = bgm.repair_static(
            background, surface, polarity, seg.threshold, seg.area, limit
        )
        if regions:
            again = learn(fixed)
            if again.clean > seg.clean:
                seg, static, bg = again, regions, fixed
    if not math.isfinite(seg.area):
        raise _no_agents(path, f"no frame shows {opts.count} {polarity} blobs")
    return DetectionModel(
        polarity=polarity,
        threshold=seg.threshold,
        noise=sigma,
        trigger=bgm.trigger_image(bg, seg.threshold, sigma, polarity),
        agent_area=seg.area,
        min_area=max(MIN_BLOB, 0.3 * seg.area),
        max_area=math.inf,
        count=opts.count,
        gate=opts.gate or max(seg.length, 3.0),
        static_regions=static,
        shape=seg.shape,
        clean=seg.clean,
        floor=bg[::8, ::8].copy(),
        drift=True,
    )


def _signed(offsets: np.ndarray, polarity: str) -> np.ndarray:
    """Exposure drift as an agent difference: a brighter frame looks less dark."""
    return -offsets if polarity == "dark" else offsets


def _polarity_and_threshold(samples, background, surface, sigma, opts, path):
    """(polarity, t0) from the options or, for "auto"/None, from a dozen samples."""
    few = samples[:: max(1, samples.shape[0] // 12)][:12]  # plenty, and little float work
    polarity = opts.polarity
    if polarity == "auto":
        polarity = bgm.choose_polarity(few, background, surface, sigma)
        if polarity is None:
            raise _no_agents(path, "nothing in the video differs from its background")
    diff = bgm.agent_difference(few, background, polarity)
    t0 = opts.threshold or bgm.contrast_threshold(diff, sigma)
    if t0 is None:
        raise _no_agents(path, f"nothing {polarity} stands out from the background")
    return polarity, t0


def _agent_shape(samples, trigger, polarity, blobs, area) -> np.ndarray | None:
    """(2,) median covariance eigenvalues of up to 60 lone agents (blobs of one agent's
    area, not slivers) in the samples; None if there are none."""
    found = []
    for s, b in zip(samples, blobs, strict=True):
        lone = np.flatnonzero(
            (b.areas >= 0.75 * area) & (b.areas <= 1.25 * area) & (b.roundness >= COMPACT)
        )
        if lone.size:
            mask = bgm.agent_mask(s, trigger, polarity)
            found += [shape_of(blob_pixels(b.contours[j], mask)) for j in lone[:10]]
        if len(found) >= 60:
            break
    return np.median(np.stack(found), axis=0) if found else None


def _priors(contour: np.ndarray, pred: np.ndarray, k: int, reach: float) -> np.ndarray:
    """Up to k predicted positions (p, 2) lying in the contour or within ``reach`` of it,
    the deepest inside first."""
    x, y, w, h = cv2.boundingRect(contour)
    near = (
        (pred[:, 0] >= x - reach)
        & (pred[:, 0] <= x + w + reach)
        & (pred[:, 1] >= y - reach)
        & (pred[:, 1] <= y + h + reach)
    )
    cand = pred[near]
    if cand.shape[0] == 0:
        return cand
    depth = np.array([cv2.pointPolygonTest(contour, (float(u), float(v)), True) for u, v in cand])
    order = np.argsort(-depth)
    order = order[depth[order] >= -reach][:k]
    return cand[order]


def hidden_agents(blobs, counts: np.ndarray, pred: np.ndarray, model: DetectionModel):
    """(k,) counts raised where the tracker expects more agents than the area says.

    When agents overlap (a crowd pressing together) their blob covers fewer agent areas
    than it holds. If the frame is short of the expected count, a blob gets up to as
    many agents as there are predicted positions inside it, while each keeps at least
    half an agent area. pred: (p, 2) predicted positions of the identities seen so far.
    """
    short = model.count - int(counts.sum())
    if short <= 0 or pred.shape[0] == 0:
        return counts
    inside = np.zeros(counts.size, dtype=np.int64)
    for j, contour in enumerate(blobs.contours):
        if blobs.areas[j] < 1.2 * model.agent_area:
            continue  # a lone agent is never split
        x, y, w, h = cv2.boundingRect(contour)
        near = pred[
            (pred[:, 0] >= x) & (pred[:, 0] <= x + w) & (pred[:, 1] >= y) & (pred[:, 1] <= y + h)
        ]
        inside[j] = sum(
            cv2.pointPolygonTest(contour, (float(u), float(v)), False) >= 0 for u, v in near
        )
    room = np.minimum(inside, np.floor(blobs.areas / (0.5 * model.agent_area))) - counts
    out = counts.copy()
    for j in np.argsort(-room):
        if short <= 0 or room[j] <= 0:
            break
        add = int(min(room[j], short))
        out[j] += add
        short -= add
    return out


def frame_positions(
    mask: np.ndarray, model: DetectionModel, pred: np.ndarray
) -> tuple[np.ndarray, np.ndarray, list]:
    """(d, 2) agent positions (ROI pixels) in one frame's (h, w) agent mask, (d,) the
    blob of each position split from agents overlapping one another (-1: a clear one),
    and the contours of the lone agents, which are the first positions.

    pred: (n, 2) positions the linker expects (NaN rows: identities not seen yet)."""
    blobs = find_blobs(mask, model.min_area, model.max_area)
    pred = pred[np.isfinite(pred[:, 0])]
    counts = agent_counts(blobs.areas, model.agent_area, model.count)
    counts = hidden_agents(blobs, counts, pred, model)
    single = counts <= 1
    parts = [blobs.centroids[single]]
    groups = [np.full(len(parts[0]), -1)]
    for j in np.flatnonzero(counts > 1):
        contour, k = blobs.contours[j], int(counts[j])
        priors = _priors(contour, pred, k, 0.5 * model.gate)
        centres = split_blob(blob_pixels(contour, mask), k, priors, model.shape)
        parts.append(centres)
        groups.append(np.where(_overlapping(centres, blobs.areas[j], model), j, -1))
    lone = [c for c, one in zip(blobs.contours, single, strict=True) if one]
    return np.concatenate(parts), np.concatenate(groups), lone


def _overlapping(centres: np.ndarray, area: float, model: DetectionModel) -> np.ndarray:
    """(k,) which of a blob's k split centres belong to agents lying over one another:
    the blob is short of k agents' area by a quarter of one, and the centre is nearer
    another than ``OVERLAP`` agent sizes (touching agents side by side are not). The
    size is the larger of the disc diameter of one agent's area and its body length:
    two fish crossing in an X overlap little, and their split centres stay half a body
    apart, which the diameter of a fish's area (a third of its length) never saw."""
    k = centres.shape[0]
    if area >= (k - 0.25) * model.agent_area:
        return np.zeros(k, dtype=bool)
    gap = np.linalg.norm(centres[:, None] - centres[None], axis=2)
    np.fill_diagonal(gap, np.inf)
    size = max(2.0 * math.sqrt(model.agent_area / math.pi), model.body_length)
    return gap.min(axis=1) < OVERLAP * size


def _first_pass(path: Path, opts: TrackOptions, luma: bool):
    """(samples, frames, fps, warnings, every frame or None) with the frame rate settled."""
    warnings: list[str] = []
    probe, _ = open_capture(path)
    size = (int(probe.get(cv2.CAP_PROP_FRAME_WIDTH)), int(probe.get(cv2.CAP_PROP_FRAME_HEIGHT)))
    probe.release()
    per_frame = max(size[0] * size[1], 1)
    max_samples = int(min(opts.max_samples, max(8, SAMPLE_BYTES // per_frame)))
    samples, frames, file_fps, announced, cache = read_samples(
        path, max_samples, luma, opts.max_frames, CACHE_BYTES
    )
    if frames < 2:
        raise InputError(f"{path} has only {frames} frame; tracking needs at least 2")
    if announced > 0 and frames < 0.9 * min(announced, opts.max_frames or announced):
        warnings.append(
            f"{path.name} ends after {frames} of the {announced} frames its header announces"
            " (a damaged or truncated file?)"
        )
    fps = opts.fps or file_fps
    if not math.isfinite(fps):
        raise InputError(f"{path} does not say its frame rate; pass --fps")
    return samples, frames, fps, warnings, cache


def _frames_again(path: Path, rows: slice, cols: slice, luma: bool, cache: list | None):
    """The second pass: the frames kept by the first (each let go once used), or the file
    decoded again."""
    if cache is None:
        yield from iter_gray_frames(path, rows, cols, luma)
        return
    for f in range(len(cache)):
        frame, cache[f] = cache[f], None
        yield frame[rows, cols]


def track_video(
    path: str | os.PathLike[str],
    opts: TrackOptions | None = None,
    *,
    progress: Callable[[int, int], object] | None = None,
) -> TrackResult:
    """Track the agents of a video; see the module doc. ``progress(done, total)`` is
    called every 50 frames of the second pass. Raises InputError for unusable input."""
    opts = opts or TrackOptions()
    start = time.perf_counter()
    path = check_video_file(path)
    sidecar, record = read_sidecar(path)
    luma = luma_works(path)
    samples, frames, fps, warnings, cache = _first_pass(path, opts, luma)
    full_bg = bgm.median_background(samples)
    mask = None if opts.mask is None else read_mask(opts.mask, full_bg.shape)
    roi = opts.roi if opts.roi is not None or mask is None else _bounding_box(mask)
    cal, cal_warnings = _calibration(samples, full_bg, roi, opts, sidecar)
    warnings += cal_warnings
    rows, cols = roi_slices(cal.rect, full_bg.shape)
    region = arena_region(cal, rows, cols, mask)
    samples = samples[:, rows, cols]
    if region is not None:  # nothing outside a round tank is looked at
        samples = np.where(region > 0, samples, full_bg[rows, cols])
    model = learn_model(samples, full_bg[rows, cols], opts, path)
    del samples
    learnt = time.perf_counter()

    linker = Linker(model.count, model.gate)
    looks = _Looks(model, frames) if model.drift else None
    tracked = []
    for f, frame in enumerate(_frames_again(path, rows, cols, luma, cache)):
        if opts.max_frames is not None and f >= opts.max_frames:
            break
        mask = bgm.agent_mask(frame, model.trigger, model.polarity, model.offset(frame))
        if region is not None:
            cv2.bitwise_and(mask, region, dst=mask)
        det, groups, lone = frame_positions(mask, model, linker.predict())
        tracked.append(linker.update(det, groups))
        if looks is not None:
            looks.add(f, frame, lone, linker)
        if progress and f % 50 == 49:
            progress(f + 1, frames)
    if len(tracked) < 2:
        raise InputError(f"cannot read {path}: the frames could not be decoded a second time")
    pixels = np.stack(tracked)
    ids = None
    if looks is not None:
        lone, jumped, feats, axis = looks.arrays(len(tracked))
        # the head settled by motion along each linker track, so that every crop is seen
        # head first (the heavier end was the tail in 7% of test_B's crops)
        ahead = headings(axis, pixels, 0.02 * model.gate)
        feats = turn_round(feats, np.cos(ahead - axis) < 0)
        ids = assign_identities(pixels, lone, jumped, feats, 1.5 * model.gate)
    if ids is not None and ids.used:
        # crossings seen, none swapped by motion: the appearance model settled them
        pixels, crossings = ids.positions, (len(crossing_events(linker.tangles)), 0)
        axis = _reorder(axis, ids.order)
    else:
        pixels, crossings = resolve_crossings(pixels, linker.tangles)
        axis = None if ids is None else axis  # the tracks keep the linker's order
    heading = None
    if axis is not None:
        heading = headings(axis, pixels, 0.02 * model.gate)
    pixels = pixels + np.array([cols.start, rows.start], dtype=np.float64)
    elapsed = time.perf_counter() - start
    timing = (elapsed, learnt - start)
    extra = (ids, heading)
    return _result(path, pixels, fps, cal, model, record, opts, warnings, timing, crossings, extra)


def _calibration(samples, background, roi, opts: TrackOptions, sidecar):
    """``calibrate``, with the round tank and faint walls it may find checked against the
    samples: when more than ``OUTSIDE_SHARE`` of the pixels that move (``MOVING`` grey
    levels off the background in some sample) lie outside such an arena, it is not the
    tank (a round dish inside a larger arena, a faint shadow line with the animals
    beyond it) and only sharp edges are used. Half, not less: a hand or a reflection
    moving outside a tank of a few small animals moves a third of the pixels."""
    args = dict(roi=roi, arena=opts.arena, scale=opts.scale, sidecar=sidecar)
    cal, warnings = calibrate(background.shape, background, **args)
    if roi is not None or not cal.source.startswith(("arena found", "round arena found")):
        return cal, warnings
    sharp, sharp_warnings = calibrate(background.shape, background, faint=False, **args)
    if sharp.rect == cal.rect and cal.circle is None:
        return cal, warnings
    sub = (slice(None), slice(None, None, 4), slice(None, None, 4))
    diff = np.abs(samples[sub].astype(np.int16) - background[sub[1:]].astype(np.int16))
    moving = (diff > MOVING).any(axis=0)
    if not moving.any():
        return cal, warnings
    rows, cols = roi_slices(cal.rect, background.shape)
    inside = np.zeros(background.shape, dtype=bool)
    inside[rows, cols] = arena_region(cal, rows, cols, None) > 0 if cal.circle else True
    outside = float((moving & ~inside[sub[1:]]).sum() / moving.sum())
    if outside <= OUTSIDE_SHARE:
        return cal, warnings
    note = (
        f"the arena found ({cal.source}) would leave {100 * outside:.0f}% of what moves"
        " outside it; only its sharp edges are used"
    )
    return sharp, [*sharp_warnings, note]


def arena_region(
    cal: Calibration, rows: slice, cols: slice, mask: np.ndarray | None = None
) -> np.ndarray | None:
    """(h, w) uint8 0/255 mask of the ROI's pixels inside a round tank (a pixel is inside
    when its centre is) and inside the (H, W) bool ``mask`` given; None when neither."""
    if cal.circle is None and mask is None:
        return None
    inside = np.ones((rows.stop - rows.start, cols.stop - cols.start), dtype=bool)
    if cal.circle is not None:
        u, v, r = cal.circle
        vv, uu = np.ogrid[rows.start : rows.stop, cols.start : cols.stop]
        inside &= (uu - u) ** 2 + (vv - v) ** 2 <= r * r
    if mask is not None:
        inside &= mask[rows, cols]
    return np.where(inside, 255, 0).astype(np.uint8)


def _bounding_box(mask: np.ndarray) -> tuple[int, int, int, int]:
    """(x, y, w, h) whole pixels (``--roi``'s convention) of a bool mask's True pixels."""
    ys, xs = np.nonzero(mask)
    x0, y0 = int(xs.min()), int(ys.min())
    return (x0, y0, int(xs.max()) - x0 + 1, int(ys.max()) - y0 + 1)


def _reorder(values: np.ndarray, order: np.ndarray) -> np.ndarray:
    """(frames, n) values of linker tracks -> of final identities (NaN: none)."""
    rows = np.arange(order.shape[0])[:, None]
    out = values[rows, np.maximum(order, 0)]
    return np.where(order >= 0, out, np.nan)


class _Looks:
    """Per frame and linker track: lone or not, re-acquired or not, the appearance
    features and the body axis of lone agents (``appearance.describe``)."""

    def __init__(self, model: DetectionModel, frames: int) -> None:
        self.model, n = model, model.count
        size = frames + 8  # the header's count may be a little short
        self.lone = np.zeros((size, n), dtype=bool)
        self.jumped = np.zeros((size, n), dtype=bool)
        self.feats = np.full((size, n, FEATURES), np.nan, dtype=np.float32)
        self.axis = np.full((size, n), np.nan)
        self.length = model.body_length

    def add(self, f: int, frame: np.ndarray, lone: list, linker: Linker) -> None:
        if f >= self.lone.shape[0]:
            self._grow()
        self.jumped[f] = linker.jumped
        floor = self.model.floor
        for d, contour in enumerate(lone):
            ident = linker.owner[d]
            if ident < 0:
                continue
            x, y = contour[0, 0]
            level = float(floor[min(y // 8, floor.shape[0] - 1), min(x // 8, floor.shape[1] - 1)])
            feat, theta = describe(frame, contour, self.length, level, self.model.polarity)
            self.feats[f, ident], self.axis[f, ident] = feat, theta
            self.lone[f, ident] = True

    def _grow(self) -> None:
        grow = self.lone.shape[0]
        self.lone = np.concatenate([self.lone, np.zeros_like(self.lone[:grow])])
        self.jumped = np.concatenate([self.jumped, np.zeros_like(self.jumped[:grow])])
        self.feats = np.concatenate([self.feats, np.full_like(self.feats[:grow], np.nan)])
        self.axis = np.concatenate([self.axis, np.full_like(self.axis[:grow], np.nan)])

    def arrays(self, frames: int):
        return (
            self.lone[:frames],
            self.jumped[:frames],
            self.feats[:frames],
            self.axis[:frames],
        )


def _result(path, pixels, fps, cal, model, record, opts, warnings, timing, crossings, extra):
    """Bridge the gaps, convert to metres, summarise: the TrackResult."""
    elapsed, first_s = timing
    ids, heading = extra
    detected = np.isfinite(pixels[..., 0])
    bridged, runs, filled = bridge_gaps(pixels, opts.max_gap)
    never = int((~detected.any(axis=0)).sum())
    if never:
        warnings.append(f"{never} of {model.count} agents were never found")
    summary = {
        "video": str(path),
        "frames": int(pixels.shape[0]),
        "fps": fps,
        "agents": int(model.count),
        "frames_all_detected": int(detected.all(axis=1).sum()),
        "detection_rate": round(float(detected.mean()), 4),
        "gaps_filled": runs,
        "positions_filled": filled,
        "positions_missing": int(np.isnan(bridged[..., 0]).sum()),
        "agents_never_found": never,
        "crossings": crossings[0],
        "crossings_swapped": crossings[1],
        **model.summary(),
        "calibration": cal.to_dict(),
        "seconds": round(elapsed, 3),
        "first_pass_seconds": round(first_s, 3),
        "frames_per_second": round(pixels.shape[0] / max(elapsed, 1e-9), 1),
        "warnings": list(warnings),
    }
    if ids is not None:
        summary |= ids.summary() | {"fragment_identities": ids.fragment_table()}
    tree, seed = record.get("tree"), record.get("seed")
    traj = Trajectory(
        positions=cal.to_metres(bridged),
        dt=1.0 / fps,
        arena=cal.arena,
        tree=tree if isinstance(tree, str) else None,
        seed=seed if isinstance(seed, int) and not isinstance(seed, bool) else None,
        scale=cal.scale,
        meta={"source": "video", "path": str(path), "tracking": summary},
        world=_sidecar_world(record),
        # the image's y axis points down, the model's up: angles change sign
        headings=None if heading is None else -heading,
    )
    if opts.tick:
        traj = resample(traj, opts.tick)
    summary["output_frames"] = traj.frames
    summary["output_dt"] = traj.dt
    return TrackResult(traj, pixels, detected, cal, model, summary, warnings, heading, ids)
