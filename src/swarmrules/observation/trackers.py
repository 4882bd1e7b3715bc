"""Readers of other trackers' files: TRex per-individual ``.npz`` exports and SLEAP files.

Each reader returns the raw dict that ``formats.read_trajectory`` places in the arena:
``xy`` (frames, agents, 2) with NaN for a missing detection, optionally ``dt`` (s) from
the file, ``pixels`` (image coordinates, converted with ``--scale`` or the arena),
``y_down`` (metres with y pointing down, flipped here: the arena's height is added once
it is known) and ``meta``.

TRex (https://trex.run, docs/formats.rst of mooch443/trex)
    One ``.npz`` per individual, ``[VIDEO]_id0.npz``, ``[VIDEO]_id1.npz``, ... (older
    versions: ``_fish0.npz``). Arrays of one value per exported frame: ``X``, ``Y`` in cm
    (Y from the top of the image, so y down; TRex converts pixels with its
    ``cm_per_pixel``), ``frame`` (whole numbers, consistent across individuals, need not
    start at 0 nor be contiguous), ``time`` (s, consistent across individuals), and
    usually ``missing`` (1 where the individual was not found; its X, Y are then
    infinite or interpolated). The body centre ``X#wcentroid``/``Y#wcentroid`` is used
    when exported (plain X, Y is the head when postures were computed). Reading one file
    gathers its siblings (same name up to the number); a folder is read whole. The frame
    interval is the median of diff(time) / diff(frame).

SLEAP (https://sleap.ai), read with ``sleap-io``
    ``.slp`` project/prediction files and analysis ``.h5`` exports: positions in pixels,
    image coordinates, one agent per track, its position the mean of its detected body
    parts. The frame rate is taken from the file when it holds one (the video's ``fps``
    in the analysis file or the video metadata of a ``.slp``); otherwise ``--fps``.
"""

from __future__ import annotations

import math
import re
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from swarmrules.errors import InputError

__all__ = ["is_trex_npz", "read_sleap", "read_trex", "trex_files"]

_TREX_NUMBER = re.compile(r"^(?P<stem>.*?)(?P<number>\d+)$")
HDF5_MAGIC = b"\x89HDF\r\n\x1a\n"


def _npz_keys(path: Path) -> set[str]:
    try:
        with np.load(path, allow_pickle=False) as z:
            return set(z.files)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile):
        return set()  # not readable as an .npz: formats.py reports it


def is_trex_npz(path: Path) -> bool:
    """An ``.npz`` that is a TRex per-individual export (X, Y and frame, no positions)."""
    keys = _npz_keys(path)
    return {"X", "Y", "frame"} <= keys and "positions" not in keys


def trex_files(path: Path) -> list[Path]:
    """The per-individual files of the TRex export ``path`` (a folder or one file),
    ordered by individual number."""
    if path.is_dir():
        candidates = sorted(p for p in path.glob("*.npz") if is_trex_npz(p))
        stems = {_TREX_NUMBER.match(p.stem)["stem"] for p in candidates if _number(p)}
        if len(stems) > 1:
            raise InputError(
                f"{path} holds TRex exports of {len(stems)} videos ({', '.join(sorted(stems))}"
                "); pass one of the files"
            )
    else:
        match = _TREX_NUMBER.match(path.stem)
        if match is None:
            return [path]
        candidates = [
            p
            for p in path.parent.glob(f"{glob_escape(match['stem'])}*.npz")
            if _same_stem(p, match["stem"]) and is_trex_npz(p)
        ]
    files = [p for p in candidates if _number(p) is not None]
    if not files and path.is_dir():
        raise InputError(
            f"{path} is a folder, not a trajectory file (nor a TRex export: it holds no "
            "per-individual .npz files such as video_id0.npz)"
        )
    if not files:
        raise InputError(f"{path}: no TRex per-individual .npz files (..._id0.npz) found")
    return sorted(files, key=_number)


def glob_escape(text: str) -> str:
    return re.sub(r"([*?\[])", r"[\1]", text)


def _number(path: Path) -> int | None:
    match = _TREX_NUMBER.match(path.stem)
    return None if match is None else int(match["number"])


def _same_stem(path: Path, stem: str) -> bool:
    match = _TREX_NUMBER.match(path.stem)
    return match is not None and match["stem"] == stem


def _trex_columns(path: Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as z:
        x = "X#wcentroid" if "X#wcentroid" in z.files else "X"
        y = "Y#wcentroid" if "Y#wcentroid" in z.files else "Y"
        out = {"x": z[x], "y": z[y], "frame": z["frame"], "source": x}
        if "missing" in z.files:
            out["missing"] = z["missing"]
        if "time" in z.files:
            out["time"] = z["time"]
    lengths = {k: np.shape(v)[0] for k, v in out.items() if k != "source"}
    if len(set(lengths.values())) != 1 or np.ndim(out["frame"]) != 1:
        raise InputError(f"{path}: TRex arrays of different lengths: {lengths}")
    frame = np.asarray(out["frame"], dtype=np.float64)
    if not (np.isfinite(frame).all() and (frame == np.round(frame)).all()):
        raise InputError(f"{path}: TRex 'frame' must hold whole numbers")
    return out


def _trex_dt(columns: list[dict], path: Path) -> float | None:
    """The frame interval: median over individuals of diff(time) / diff(frame)."""
    steps = []
    for c in columns:
        if "time" not in c or len(c["frame"]) < 2:
            continue
        t = np.asarray(c["time"], dtype=np.float64)
        f = np.asarray(c["frame"], dtype=np.float64)
        ok = np.isfinite(t)
        df, dt = np.diff(f[ok]), np.diff(t[ok])
        steps.append(dt[df > 0] / df[df > 0])
    steps = np.concatenate(steps) if steps else np.empty(0)
    if steps.size == 0:
        return None
    dt = float(np.median(steps))
    if not (math.isfinite(dt) and dt > 0):
        raise InputError(f"{path}: TRex 'time' does not increase with 'frame'")
    return dt


def read_trex(path: Path) -> dict[str, Any]:
    """The raw trajectory of a TRex export (a folder, or one of its per-individual
    files): metres, y down, NaN where ``missing`` is 1 or a value is not finite."""
    files = trex_files(path)
    columns = [_trex_columns(p) for p in files]
    first = min(int(np.min(c["frame"])) for c in columns if len(c["frame"]))
    last = max(int(np.max(c["frame"])) for c in columns if len(c["frame"]))
    xy = np.full((last - first + 1, len(files), 2), np.nan)
    for agent, c in enumerate(columns):
        rows = np.asarray(c["frame"], dtype=np.int64) - first
        pos = np.column_stack([c["x"], c["y"]]).astype(np.float64) / 100.0  # cm -> m
        lost = ~np.isfinite(pos).all(axis=1)
        if "missing" in c:
            lost |= np.asarray(c["missing"]).astype(bool)
        pos[lost] = np.nan
        xy[rows, agent] = pos
    xy[..., 1] *= -1.0  # y down in the file: north is up here
    meta = {
        "source": "TRex",
        "files": [p.name for p in files],
        "ids": [_number(p) for p in files],
        "position_source": columns[0]["source"],
        "first_frame": first,
    }
    out = {"xy": xy, "pixels": False, "y_down": True, "meta": meta}
    dt = _trex_dt(columns, path)
    if dt is not None:
        out["dt"] = dt
    return out


def read_sleap(path: Path) -> dict[str, Any]:
    """The raw trajectory of a SLEAP ``.slp`` or analysis ``.h5`` file (pixels, y down):
    one agent per track, at the mean of its detected nodes; NaN where none is."""
    import sleap_io  # imported here: only SLEAP files need it (and h5py)

    try:
        labels = sleap_io.load_file(str(path))
    except Exception as exc:  # sleap-io raises many kinds for a broken file
        raise InputError(f"{path}: not a readable SLEAP file ({exc})") from None
    if not labels.videos:
        raise InputError(f"{path}: the SLEAP file holds no video")
    if len(labels.videos) > 1:
        raise InputError(f"{path}: the SLEAP file holds {len(labels.videos)} videos; one only")
    if not labels.tracks:
        raise InputError(f"{path}: the SLEAP file has no tracks (identities); track it first")
    points = labels.numpy(video=labels.videos[0], untracked=False)  # (frames, tracks, nodes, 2)
    points = np.asarray(points, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        seen = np.isfinite(points).all(axis=-1)
        count = seen.sum(axis=2)
        total = np.where(seen[..., None], points, 0.0).sum(axis=2)
        xy = np.where(count[..., None] > 0, total / np.maximum(count, 1)[..., None], np.nan)
    meta = {
        "source": "SLEAP",
        "ids": [t.name for t in labels.tracks],
        "nodes": [n.name for n in labels.skeletons[0].nodes] if labels.skeletons else [],
    }
    out = {"xy": xy, "pixels": True, "meta": meta}
    fps = _sleap_fps(labels.videos[0])
    if fps is not None:
        out["dt"] = 1.0 / fps
    return out


def _sleap_fps(video) -> float | None:
    """The video's frame rate as the SLEAP file stores it, if it does."""
    stored = getattr(video, "backend_metadata", None) or {}
    for value in (getattr(video, "fps", None), stored.get("fps")):
        try:
            f = float(value)
        except (TypeError, ValueError):
            continue
        if math.isfinite(f) and f > 0:
            return f
    return None
