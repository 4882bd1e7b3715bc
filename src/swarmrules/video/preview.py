"""A tracking check a person can look at: the video with the tracked identities drawn on.

Each identity has its own colour; its position is a ring with its number, its last
``TRAIL`` frames a line, its heading (elongated animals) a short tick from the centre.
Positions that are uncertain are drawn in red with a question mark: inside crossings
(outside any fragment, where the identity rests on motion) and in fragments whose
identity confidence is under ``UNSURE`` (see ``identity.py``). Frames are read once more
(in colour) and written as a video (``.mp4``/``.avi``/...) or as numbered PNGs in a folder.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import cv2
import numpy as np

from swarmrules.errors import InputError
from swarmrules.observation import atomic_path
from swarmrules.video.videoio import FOURCC_BY_SUFFIX, open_capture, open_writer

__all__ = ["check_preview_path", "uncertain", "write_preview"]

TRAIL = 20  # frames of trail behind each identity
UNSURE = 0.9  # fragments less sure than this are marked
RED = (0, 0, 255)


def check_preview_path(path: str | os.PathLike[str]) -> Path:
    """Raise InputError unless ``path`` can take a preview: a video file name with a
    known suffix in an existing folder, or a folder (existing or to be made) for PNGs."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in FOURCC_BY_SUFFIX:
        if path.is_dir():
            raise InputError(f"cannot write the preview {path}: it is a folder")
        if not path.parent.is_dir():
            raise InputError(f"cannot write the preview {path}: {path.parent} does not exist")
        return path
    if suffix:
        known = ", ".join(sorted(FOURCC_BY_SUFFIX))
        raise InputError(
            f"cannot write the preview {path}: give a video ({known}) or a folder for PNGs"
        )
    if path.exists() and not path.is_dir():
        raise InputError(f"cannot write the preview {path}: it is a file, not a folder")
    if not path.parent.is_dir():
        raise InputError(f"cannot write the preview {path}: {path.parent} does not exist")
    return path


def uncertain(frames: int, n: int, fragments, unsure: float = UNSURE) -> np.ndarray:
    """(frames, n) bool: identities outside fragments or in fragments less sure than
    ``unsure``. fragments: ``identity.Fragment`` list (None: nothing is marked)."""
    if fragments is None:
        return np.zeros((frames, n), dtype=bool)
    out = np.ones((frames, n), dtype=bool)
    for f in fragments:
        if f.identity >= 0:
            out[f.start : f.stop, f.identity] = not f.confidence >= unsure
    return out


def _colours(n: int) -> list[tuple[int, int, int]]:
    # hues 15..165 of OpenCV's 0..180: no identity is drawn red, the colour of doubt
    hues = [15 + int(150 * k / max(n - 1, 1)) for k in range(n)]
    hsv = np.array([[[h, 220, 230] for h in hues]], dtype=np.uint8)
    return [tuple(int(v) for v in c) for c in cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)[0]]


def draw_frame(
    img: np.ndarray,
    f: int,
    pixels: np.ndarray,
    headings: np.ndarray | None,
    unsure: np.ndarray,
    radius: float,
) -> np.ndarray:
    """Draw frame f's identities on a (h, w, 3) BGR image, in place; returns it.
    pixels: (frames, n, 2); headings: (frames, n) image radians or None; unsure:
    (frames, n) bool."""
    n = pixels.shape[1]
    colours = _colours(n)
    r = max(3, round(radius))
    for k in range(n):
        trail = pixels[max(0, f - TRAIL) : f + 1, k]
        trail = trail[np.isfinite(trail[:, 0])]
        if len(trail) > 1:
            cv2.polylines(img, [np.rint(trail).astype(np.int32)], False, colours[k], 1, cv2.LINE_AA)
        p = pixels[f, k]
        if not np.isfinite(p[0]):
            continue
        u, v = round(p[0]), round(p[1])
        colour = RED if unsure[f, k] else colours[k]
        cv2.circle(img, (u, v), r, colour, 2, cv2.LINE_AA)
        if headings is not None and math.isfinite(headings[f, k]):
            tip = (
                round(u + r * 2.5 * math.cos(headings[f, k])),
                round(v + r * 2.5 * math.sin(headings[f, k])),
            )
            cv2.line(img, (u, v), tip, colour, 2, cv2.LINE_AA)
        label = f"{k}?" if unsure[f, k] else str(k)
        cv2.putText(
            img, label, (u + r + 2, v - r), cv2.FONT_HERSHEY_SIMPLEX, 0.5, colour, 1, cv2.LINE_AA
        )
    return img


def write_preview(
    video: Path,
    out: Path,
    pixels: np.ndarray,
    headings: np.ndarray | None,
    unsure: np.ndarray,
    radius: float,
    fps: float,
) -> Path:
    """Write the preview of a tracked video (see module doc) to ``out`` (checked by
    ``check_preview_path``); pixels: (frames, n, 2) image pixels."""
    cap, _ = open_capture(video)
    try:
        ok, first = cap.read()
        if not ok:
            raise InputError(f"cannot read {video} for the preview")
        size = (first.shape[1], first.shape[0])
        if out.suffix.lower() in FOURCC_BY_SUFFIX:
            with atomic_path(out) as tmp:
                writer = open_writer(tmp, out, FOURCC_BY_SUFFIX[out.suffix.lower()], fps, size)
                try:
                    _frames(cap, first, pixels, headings, unsure, radius, writer.write)
                finally:
                    writer.release()
            return out
        out.mkdir(exist_ok=True)
        write = _png_writer(out)
        _frames(cap, first, pixels, headings, unsure, radius, write)
        return out
    finally:
        cap.release()


def _png_writer(folder: Path):
    count = [0]

    def write(img: np.ndarray) -> None:
        cv2.imwrite(str(folder / f"frame_{count[0]:05d}.png"), img)
        count[0] += 1

    return write


def _frames(cap, first, pixels, headings, unsure, radius, write) -> None:
    img, f = first, 0
    while img is not None and f < pixels.shape[0]:
        if img.ndim == 2:
            img = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
        write(draw_frame(img, f, pixels, headings, unsure, radius))
        f += 1
        ok, img = cap.read()
        if not ok:
            break
