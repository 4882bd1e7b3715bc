"""Video files: checking, sequential reading, writing, and the calibration sidecar.

Frames are read in order with ``cv2.VideoCapture.read`` until it fails; the container's
frame count is never trusted (it is often wrong or missing). A video whose frames are
all kept (``read_samples`` with a cache) is decoded in two halves at once, the second by
a capture that seeks to the announced middle, joined only where the frames on both
sides of the join are checked to be the same, bit for bit; else it is read in order. All the other
modules of this package work on arrays; this one is the only one that touches files.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import queue
import sys
import tempfile
import threading
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np

from swarmrules.errors import InputError
from swarmrules.observation import atomic_write, detect_format
from swarmrules.video.calibration import Calibration

__all__ = [
    "FOURCC_BY_SUFFIX",
    "check_video_file",
    "open_capture",
    "luma_works",
    "read_mask",
    "read_samples",
    "iter_gray_frames",
    "open_writer",
    "probe_writer",
    "quiet_stderr",
    "sidecar_path",
    "read_sidecar",
    "write_sidecar",
]

# Codecs every OpenCV wheel can write and ordinary players read.
FOURCC_BY_SUFFIX = {".mp4": "mp4v", ".m4v": "mp4v", ".mov": "mp4v", ".avi": "MJPG", ".mkv": "mp4v"}
SIDECAR_FORMAT = "swarmrules-video-calibration"
SPLIT_MIN_FRAMES = 64  # shorter videos are decoded in one piece
_BACKEND = cv2.CAP_FFMPEG if cv2.videoio_registry.hasBackend(cv2.CAP_FFMPEG) else cv2.CAP_ANY
_KIND_TEXT = {
    "image": "an image, not a video",
    "npz": "a NumPy archive (a trajectory file?), not a video",
    "npy": "a NumPy array file, not a video",
    "pickle": "a Python pickle, not a video",
    "csv": "a text file, not a video",
}


def check_video_file(path: str | os.PathLike[str]) -> Path:
    """Raise InputError unless ``path`` is a readable file that may be a video."""
    path = Path(path)
    kind = detect_format(path)  # raises for a missing file, a folder, no permission
    if kind == "empty":
        raise InputError(f"{path} is empty")
    if kind in _KIND_TEXT:
        raise InputError(f"{path} is {_KIND_TEXT[kind]}")
    return path


def open_capture(path: Path, luma: bool = False) -> tuple[cv2.VideoCapture, float]:
    """An opened capture and its frame rate (NaN when the file does not say).

    luma: return the decoder's luma plane as the grey frame, skipping the conversion to
    BGR and back (about 40% of the decoding time); only where ``luma_works`` says so."""
    # FFmpeg reads every common container; OpenCV's fallback AVI reader prints parse
    # errors of damaged files on stderr, so it is used only without FFmpeg.
    params = [cv2.CAP_PROP_CONVERT_RGB, 0] if luma else []
    cap = cv2.VideoCapture(str(path), _BACKEND, params)
    if not cap.isOpened():
        cap.release()
        raise InputError(f"cannot read {path}: not a video OpenCV can decode (corrupt?)")
    fps = float(cap.get(cv2.CAP_PROP_FPS) or "nan")
    if not (math.isfinite(fps) and 0.0 < fps < 1e5):
        fps = math.nan
    return cap, fps


def luma_works(path: Path) -> bool:
    """Whether the raw decoded frames of ``path`` are its luma plane: a (h, w) uint8 image
    that is a linear function of the BGR frame's grey (correlation > 0.995 on the first
    frame). Planar YUV codecs (MPEG-4, H.264, MJPEG) pass; packed RGB ones do not."""
    if _BACKEND != cv2.CAP_FFMPEG:
        return False
    caps = []
    try:
        frames = []
        for luma in (False, True):
            cap, _ = open_capture(path, luma)
            caps.append(cap)
            ok, frame = cap.read()
            if not ok or frame is None:
                return False
            frames.append(frame)
        grey, raw = _gray(frames[0]), frames[1]
        if raw.ndim != 2 or raw.shape != grey.shape or raw.dtype != np.uint8:
            return False
        a, b = grey.astype(np.float64).ravel(), raw.astype(np.float64).ravel()
        if a.std() < 1.0 or b.std() < 1.0:
            return False
        return float(np.corrcoef(a, b)[0, 1]) > 0.995
    finally:
        for cap in caps:
            cap.release()


def _gray(frame: np.ndarray) -> np.ndarray:
    if frame.ndim == 2:
        return frame
    if frame.shape[2] == 1:
        return frame[:, :, 0]
    return cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)


def read_samples(
    path: Path,
    max_samples: int,
    luma: bool = False,
    limit: int | None = None,
    cache_bytes: float = 0.0,
) -> tuple[np.ndarray, int, float, int, list | None]:
    """First pass over a video: evenly spaced grey frames, without knowing its length.

    Keeps every ``stride``-th frame and doubles the stride (dropping every other kept
    frame) whenever more than ``max_samples`` are held, so at the end between
    max_samples/2 and max_samples frames spread over the whole video remain.
    Reads at most ``limit`` frames (None: all). While the frames read fit in
    ``cache_bytes`` all of them are kept too, so that a short video is decoded once
    (decoding is most of the tracker's time); the samples are the same either way.
    Returns (samples (k, h, w) uint8, frames read, fps or NaN, announced frame count,
    every frame or None when they did not fit).
    """
    cap, fps = open_capture(path, luma)
    announced = int(cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0)
    if limit is None and cache_bytes > 0 and announced >= SPLIT_MIN_FRAMES:
        halves = _decode_in_halves(cap, path, luma, announced, cache_bytes)
        if halves is not None:
            kept = [halves[i] for i in sample_indices(len(halves), max_samples)]
            return np.stack(kept), len(halves), fps, announced, halves
        cap.release()
        cap, fps = open_capture(path, luma)
    kept: list[np.ndarray] = []
    cache: list[np.ndarray] | None = [] if cache_bytes > 0 else None
    stride, n, held = 1, 0, 0
    try:
        while limit is None or n < limit:
            if n % stride == 0 or cache is not None:
                ok, frame = cap.read()
                if not ok or frame is None:
                    break
                grey = _gray(frame).copy()
                if n % stride == 0:
                    kept.append(grey)
                    if len(kept) > max_samples:
                        kept, stride = kept[::2], stride * 2
                if cache is not None:
                    cache.append(grey)
                    held += grey.nbytes
                    if held > cache_bytes:
                        cache = None
            elif not cap.grab():  # decodes without the colour conversion
                break
            n += 1
    finally:
        cap.release()
    if n == 0:
        raise InputError(f"cannot read {path}: no frame could be decoded (corrupt file?)")
    return np.stack(kept), n, fps, announced, cache


def read_mask(path: str | os.PathLike[str], shape: tuple[int, int]) -> np.ndarray:
    """(h, w) bool: the white (> 127) pixels of a mask image that must be a frame's size."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"cannot read the mask {path}: no such file")
    img = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if img is None:
        raise InputError(f"cannot read the mask {path}: not an image OpenCV can decode")
    if img.shape != tuple(shape):
        raise InputError(
            f"the mask {path} is {img.shape[1]} x {img.shape[0]} px, the video's frames"
            f" {shape[1]} x {shape[0]}"
        )
    inside = img > 127
    if not inside.any():
        raise InputError(f"the mask {path} has no white pixel: no arena to track in")
    return inside


def sample_indices(frames: int, max_samples: int) -> list[int]:
    """The indices of the frames ``read_samples`` keeps from a video of ``frames`` frames
    (every ``stride``-th, the stride doubling whenever more than max_samples are held)."""
    kept, stride = [], 1
    for n in range(frames):
        if n % stride == 0:
            kept.append(n)
            if len(kept) > max_samples:
                kept, stride = kept[::2], stride * 2
    return kept


def _decode_in_halves(cap, path: Path, luma: bool, announced: int, cache_bytes: float):
    """Every frame of the video, the second half decoded by a second capture in a thread
    (decoding, most of the first pass, then uses both cores), or None when that cannot
    be trusted; ``cap`` is released.

    The second capture seeks to the middle frame m (by the announced count, which may
    be wrong) and decodes to the end; the first decodes from the start. The halves are
    joined only where the first capture's frames m, m + 1 and m + 2 are bit for bit the
    second's first three frames and are not all alike (a still scene would join at any
    offset): the joined frames are then exactly those of a sequential read."""
    middle = announced // 2
    second: list[np.ndarray] = []
    failed = threading.Event()

    def read_second() -> None:
        other = None
        try:
            other, _ = open_capture(path, luma)
            if not other.set(cv2.CAP_PROP_POS_FRAMES, middle):
                failed.set()
                return
            held = 0
            while True:
                ok, frame = other.read()
                if not ok or frame is None:
                    return
                second.append(_gray(frame).copy())
                held += second[-1].nbytes
                if held > cache_bytes:
                    failed.set()
                    return
        except Exception:  # noqa: BLE001 - any trouble: the sequential read decides
            failed.set()
        finally:
            if other is not None:
                other.release()

    thread = threading.Thread(target=read_second, daemon=True)
    thread.start()
    first: list[np.ndarray] = []
    try:
        while len(first) < middle + 3:
            ok, frame = cap.read()
            if not ok or frame is None:
                break
            first.append(_gray(frame).copy())
    finally:
        cap.release()
        thread.join()
    if failed.is_set() or len(first) < middle + 3 or len(second) < 3:
        return None
    join = [np.array_equal(first[middle + i], second[i]) for i in range(3)]
    alike = all(np.array_equal(first[middle], first[middle + i]) for i in (1, 2))
    if not all(join) or alike:
        return None
    frames = first[:middle] + second
    if sum(f.nbytes for f in frames) > cache_bytes:
        return None
    return frames


def _reader(path, rows, cols, out: queue.Queue, stop: threading.Event, luma: bool):
    cap = None
    try:
        cap, _ = open_capture(path, luma)
        while not stop.is_set():
            ok, frame = cap.read()
            if not ok or frame is None:
                break
            out.put(np.ascontiguousarray(_gray(frame)[rows, cols]))
    except Exception as exc:  # handed to the consumer, which re-raises it
        out.put(exc)
    finally:
        if cap is not None:
            cap.release()
        out.put(None)


def iter_gray_frames(
    path: Path, rows: slice, cols: slice, luma: bool = False
) -> Iterator[np.ndarray]:
    """Second pass: every frame, grey, cropped to (rows, cols), in order.

    Decoding runs in a thread (OpenCV releases the GIL), so it overlaps the detection
    done by the consumer.
    """
    frames: queue.Queue = queue.Queue(maxsize=64)
    stop = threading.Event()
    args = (path, rows, cols, frames, stop, luma)
    thread = threading.Thread(target=_reader, args=args, daemon=True)
    thread.start()
    try:
        while True:
            item = frames.get()
            if item is None:
                return
            if isinstance(item, Exception):
                raise item
            yield item
    finally:
        stop.set()
        while thread.is_alive():  # unblock a reader waiting on a full queue
            with contextlib.suppress(queue.Empty):
                frames.get(timeout=0.05)
        thread.join()


@contextlib.contextmanager
def quiet_stderr() -> Iterator[None]:
    """Send file descriptor 2 to /dev/null for the block. OpenCV's FFmpeg backend prints
    some diagnostics (an unknown FOURCC tag) with fprintf, past OPENCV_LOG_LEVEL and
    OPENCV_FFMPEG_LOGLEVEL; the CLI's contract is one `error:` line."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def open_writer(path: Path, final: Path, fourcc: str, fps: float, size: tuple[int, int]):
    """A cv2.VideoWriter for ``path`` (a temporary file), checked to be open.

    ``final`` is the name the user asked for, used in messages. size: (width, height).
    """
    with quiet_stderr():
        writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*fourcc), fps, size, True)
    if not writer.isOpened():
        writer.release()
        raise InputError(
            f"cannot write {final}: this OpenCV has no {fourcc!r} encoder for"
            f" {final.suffix or 'files without an extension'} (try .mp4 or .avi)"
        )
    return writer


def probe_writer(final: Path, fourcc: str) -> None:
    """Raise InputError now if OpenCV cannot write ``fourcc`` into ``final``'s folder: a
    16 x 16 writer is opened on a temporary file and removed again."""
    fd, name = tempfile.mkstemp(
        dir=final.parent, prefix=".swarmrules-probe.", suffix=f".tmp{final.suffix}"
    )
    os.close(fd)
    try:
        open_writer(Path(name), final, fourcc, 10.0, (16, 16)).release()
    finally:
        with contextlib.suppress(OSError):
            os.unlink(name)


def sidecar_path(video: str | os.PathLike[str]) -> Path:
    """The calibration file that goes with a video: ``<video>.json`` (``a.mp4.json``)."""
    video = Path(video)
    return video.with_name(video.name + ".json")


def write_sidecar(video: Path, calibration: Calibration, extra: dict) -> Path:
    """Write the calibration (and provenance ``extra``) next to ``video``, atomically."""
    record = {"format": SIDECAR_FORMAT, "version": 1, **calibration.to_dict(), **extra}
    text = json.dumps(record, indent=2) + "\n"
    return atomic_write(sidecar_path(video), lambda f: f.write(text.encode()))


def read_sidecar(video: Path) -> tuple[Calibration | None, dict]:
    """The calibration stored next to ``video`` by ``render``, or (None, {}) if none."""
    path = sidecar_path(video)
    if not path.is_file():
        return None, {}
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
        if record.get("format") != SIDECAR_FORMAT:
            return None, {}
        origin = tuple(float(v) for v in record["origin_px"])
        arena = tuple(float(v) for v in record["arena_m"])
        scale = float(record["px_per_m"])
        if len(origin) != 2 or len(arena) != 2 or not scale > 0 or min(arena) <= 0:
            raise ValueError("bad values")
    except (OSError, ValueError, KeyError, TypeError, RecursionError) as exc:
        raise InputError(f"{path}: not a valid calibration file ({exc})") from None
    return Calibration(origin, scale, arena, f"calibration file {path.name}"), record
