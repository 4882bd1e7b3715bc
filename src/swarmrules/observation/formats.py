"""Reading and writing trajectory files (SPEC §6).

Formats read by ``read_trajectory`` (chosen from the file's content; an extension that
contradicts the content, such as a PNG image named ``.npz``, is an error):

``.npz`` (the project's own, written by ``write_trajectory``)
    Keys ``positions`` (frames, agents, 2) in metres, ``dt`` (s), ``arena`` (width, height
    in metres), and optionally ``tree`` (text), ``seed`` (int), ``scale`` (pixels per metre,
    provenance only: positions are already metres), ``meta`` (a JSON string), the world
    settings of a simulation (``tick``, ``speed``, ``radius``, ``sensing`` numbers and
    ``boundary`` text, read into ``Trajectory.world``) and ``format_version`` (1).
    ``scale`` must not be passed for an ``.npz``.

CSV long format
    A header naming the columns ``frame``, ``id`` (or trackpy's ``particle``), ``x``, ``y``
    in any order and case; other columns are ignored. Comma, tab or semicolon separated;
    lines starting with ``#`` before the header are skipped. One row per detection: a
    (frame, id) without a row, or with an empty x/y, is missing (NaN). Frame numbers are
    whole numbers that need not start at 0: time is (frame - first frame) * dt, and every
    frame number between the first and the last is a frame. Agents are ordered by id
    (numerically when every id is a number); ``meta["ids"]`` lists them.

idtracker.ai ``trajectories.npy``
    A pickled dict with ``trajectories`` (frames, individuals, 2) in pixels and
    ``frames_per_second``, or a bare numeric (frames, individuals, 2) array in pixels
    (NaN where an animal was not identified). A raw pickle file of the same content is
    accepted too.

Pickles can run code when loaded, so a pickled file (an idtracker.ai dict, a ``.pkl``, an
object array inside an ``.npz``) is loaded only with ``allow_pickle=True``
(``--allow-pickle``), whoever owns it.

Time step: from the file (``.npz`` ``dt``, idtracker.ai ``frames_per_second``), else the
``dt`` or ``fps`` argument, else unknown: ``dt`` is then 1 and ``meta["dt_source"]`` is
``"unknown"``, which ``swarmrules.world`` reports as times in frames (never a silent 1 s).
Giving both ``dt`` and ``fps`` requires 1/fps == dt; an argument that contradicts the file
is an error.

Units and axes. A file is read in its own length unit (``meta["length_unit"]``: "m" for
an ``.npz`` or when ``scale`` converts, "px" for idtracker.ai, "file unit" for a CSV).
``scale`` (file units per metre, e.g. pixels per metre) converts to metres and says
nothing about the axes. The y axis points up (north) for metric files and down for image
pixels (idtracker.ai); ``y_down`` overrides. A y-down file is flipped: y = -y / scale,
followed by the arena placement below; with a known arena height H this is
y = H - y / scale, i.e. the top row of the image is the arena's north wall. When an
idtracker.ai file comes with an arena but no scale, the scale is fitted: the data's
bounding box is scaled (the same factor on both axes, the largest that fits), flipped and
centred in the arena; ``meta["scale_source"]`` is then ``"fitted to arena"``.

Arena: from the file, else the ``arena`` argument (an argument that contradicts the file
is an error), else the bounding box of the data: the smallest rectangle with its
south-west corner at the origin that holds every position, after shifting an axis whose
smallest coordinate is negative so that it starts at 0 (``meta["shift"]`` records the
shift in metres). ``meta["arena_source"]`` says which. A known arena must hold the data: a
position more than 10% of the arena's size outside it is an error (usually a wrong scale
or units).

Provenance (``source``, ``path``, ``units``, ...) is added to ``meta`` for CSV and
idtracker.ai files; an ``.npz`` keeps exactly the meta it stored, so a round trip through
``write_trajectory``/``read_trajectory`` gives an equal trajectory.

Every problem with the input raises ``InputError`` with one sentence that names the file.
"""

from __future__ import annotations

import codecs
import csv
import io
import json
import math
import numbers
import os
import pickle
import stat
import zipfile
from collections.abc import Sequence
from pathlib import Path
from typing import IO, Any

import numpy as np

from swarmrules.errors import InputError, excerpt, excerpts
from swarmrules.observation.atomic import atomic_write
from swarmrules.observation.trackers import HDF5_MAGIC, is_trex_npz, read_sleap, read_trex
from swarmrules.observation.trajectory import Trajectory, check_arena, check_scale
from swarmrules.resources import budget_bytes, gigabytes

__all__ = [
    "check_regular_file",
    "detect_format",
    "npz_shape",
    "read_trajectory",
    "write_trajectory",
    "write_csv_long",
]

FORMAT_VERSION = 1
WORLD_NUMBERS = ("tick", "speed", "radius", "sensing")  # world settings an .npz may hold
BOUNDARIES = ("walls", "periodic")
ARENA_TOLERANCE = 0.10  # fraction of the arena size a position may lie outside it
MAX_CELLS = 200_000_000  # frames x agents a CSV may expand to
_HEAD = 65536
_PICKLE_HINT = (
    "file contains pickled Python objects (idtracker.ai saves its dict files this way),"
    " and loading them can run code; pass --allow-pickle if you trust it"
)

# content kind -> description used in messages
_EXPECTED = {
    ".npz": ({"npz", "trex"}, "a NumPy .npz archive"),
    ".slp": ({"hdf5"}, "a SLEAP .slp file (HDF5)"),
    ".h5": ({"hdf5"}, "an HDF5 file"),
    ".npy": ({"npy", "pickle"}, "a NumPy .npy file"),
    ".pkl": ({"pickle", "npy"}, "a pickle file"),
    ".pickle": ({"pickle", "npy"}, "a pickle file"),
    ".csv": ({"csv"}, "a CSV text file"),
    ".tsv": ({"csv"}, "a CSV text file"),
    ".txt": ({"csv"}, "a CSV text file"),
}


# ----------------------------------------------------------------------------- sniffing


def _sniff_bytes(head: bytes) -> tuple[str, str]:
    """(kind, description) of a file from its first bytes."""
    if not head:
        return "empty", "empty"
    if head[:4] in (b"PK\x03\x04", b"PK\x05\x06"):
        return "npz", "a zip archive"
    if head[:6] == b"\x93NUMPY":
        return "npy", "a NumPy .npy file"
    if head[:1] == b"\x80" and len(head) > 1 and 2 <= head[1] <= 5:
        return "pickle", "a Python pickle"
    images = {
        b"\x89PNG": "a PNG image",
        b"\xff\xd8\xff": "a JPEG image",
        b"GIF8": "a GIF image",
        b"II*\x00": "a TIFF image",
        b"MM\x00*": "a TIFF image",
    }
    for magic, desc in images.items():
        if head.startswith(magic):
            return "image", desc
    if head[4:8] == b"ftyp":
        return "video", "a video (MP4/QuickTime)"
    if head[:4] == b"RIFF" and head[8:12] == b"AVI ":
        return "video", "a video (AVI)"
    if head[:4] == b"\x1a\x45\xdf\xa3":
        return "video", "a video (Matroska/WebM)"
    if head[:8] == HDF5_MAGIC:
        return "hdf5", "an HDF5 file"
    if head[:4] == b"%PDF":
        return "other", "a PDF document"
    if head[:2] == b"\x1f\x8b":
        return "other", "a gzip-compressed file"
    if b"\x00" in head:
        return "other", "a binary file of unknown type"
    try:
        codecs.getincrementaldecoder("utf-8")().decode(head, final=False)
    except UnicodeDecodeError:
        return "other", "not UTF-8 text (a binary file, or text in another encoding)"
    return "csv", "text"


def _open_checked(path: Path) -> bytes:
    if not path.exists():
        raise InputError(f"no such file: {path}")
    if path.is_dir():
        raise InputError(f"{path} is a folder, not a trajectory file")
    check_regular_file(path)
    try:
        with open(path, "rb") as fh:
            return fh.read(_HEAD)
    except PermissionError:
        raise InputError(f"cannot read {path}: permission denied") from None
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror or exc}") from None


def check_regular_file(path: Path) -> None:
    """Refuse a FIFO, a device or a socket: reading one can block forever or never end."""
    try:
        mode = os.stat(path).st_mode
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror or exc}") from None
    if not stat.S_ISREG(mode):
        raise InputError(f"{path} is not a regular file (a pipe, device or socket)")


def detect_format(path: str | os.PathLike[str]) -> str:
    """What a file holds, from its content.

    One of "npz", "trex" (a TRex export: a folder, or one of its per-individual .npz),
    "hdf5" (SLEAP .slp or analysis .h5), "npy", "pickle", "csv" (any text), "video",
    "image", "empty", "other". Raises InputError when the file is missing or unreadable.
    """
    return _sniff(Path(path))[0]


def _sniff(path: Path) -> tuple[str, str]:
    """(kind, description), trackers' exports included (``trackers.py``)."""
    if path.is_dir():
        return "trex", "a folder (read as a TRex export)"
    kind, desc = _sniff_bytes(_open_checked(path))
    if kind == "npz" and is_trex_npz(path):
        return "trex", "a TRex per-individual export"
    return kind, desc


# ----------------------------------------------------------------------------- helpers


def _positive(name: str, value: Any, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputError(f"{name} must be a number, got {excerpt(value)}")
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{name} must be a positive finite number{unit}, got {v:g}")
    return v


def _close(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-9 * max(abs(a), abs(b))


def _arg_dt(dt: Any, fps: Any) -> float | None:
    out = None if dt is None else _positive("dt", dt, " of seconds")
    if fps is not None:
        f = _positive("fps", fps, " of frames per second")
        if out is not None and not _close(out, 1.0 / f):
            raise InputError(
                f"dt = {out:g} s and fps = {f:g} disagree (1/fps = {1.0 / f:g} s); give only one"
            )
        out = 1.0 / f
    return out


def _trusted_pickle(path: Path, allow_pickle: bool) -> None:
    """Raise unless the user allowed unpickling. A pickle runs code when it is loaded, and
    who owns the file says nothing about where it came from (a download is "your own"),
    so only the explicit flag counts."""
    if not allow_pickle:
        raise InputError(f"{path}: {_PICKLE_HINT}")


def _numeric_array(path: Path, value: Any, what: str) -> np.ndarray:
    arr = np.asarray(value) if not isinstance(value, np.ndarray) else value
    if arr.dtype.kind == "O":
        try:
            arr = arr.astype(np.float64)
        except (TypeError, ValueError):
            raise InputError(f"{path}: {what} must hold numbers") from None
    if arr.dtype.kind not in "iuf":
        raise InputError(f"{path}: {what} must hold numbers, found {arr.dtype} values")
    return arr.astype(np.float64, copy=False)


def _check_xy(path: Path, value: Any, what: str) -> np.ndarray:
    arr = _numeric_array(path, value, what)
    if arr.ndim != 3 or arr.shape[2] != 2:
        raise InputError(
            f"{path}: {what} must have shape (frames, agents, 2), got {tuple(arr.shape)}"
        )
    if arr.shape[1] == 0:
        raise InputError(f"{path}: the file holds no agents")
    if arr.shape[0] < 2:
        raise InputError(
            f"{path}: a trajectory needs at least 2 frames, the file has {arr.shape[0]}"
        )
    if np.isinf(arr).any():
        raise InputError(f"{path}: {what} contain infinite values")
    return arr


def _scalar(path: Path, value: Any, what: str) -> float:
    arr = np.asarray(value)
    if arr.size != 1 or arr.dtype.kind not in "iuf":
        raise InputError(f"{path}: {what} must be a single number")
    return float(arr.reshape(()))


# ----------------------------------------------------------------------------- readers


def _header(fh: IO[bytes]) -> tuple[tuple[int, ...], np.dtype] | None:
    """(shape, dtype) an open .npy stream declares; None when it cannot be read."""
    try:
        version = np.lib.format.read_magic(fh)
        if version == (1, 0):
            shape, _, dtype = np.lib.format.read_array_header_1_0(fh)
        else:  # 2.0; 3.0 differs only in the header's text encoding
            shape, _, dtype = np.lib.format.read_array_header_2_0(fh)
    except Exception:  # a damaged header: np.load reports it
        return None
    return shape, dtype


def _header_bytes(fh: IO[bytes]) -> int:
    """Bytes the array of an open .npy stream declares (0 for object arrays or when
    the header cannot be read: the loader then gives its own error)."""
    header = _header(fh)
    if header is None or header[1].hasobject:
        return 0
    return math.prod(header[0]) * header[1].itemsize


def npz_shape(path: str | os.PathLike[str]) -> tuple[int, int, float | None] | None:
    """(frames, agents, dt) of a swarmrules .npz from its headers alone, without reading
    the positions (seconds for 10^6 frames); None when the file is not one."""
    try:
        with zipfile.ZipFile(path) as z:
            with z.open("positions.npy") as fh:
                header = _header(fh)
            dt = None
            if "dt.npy" in z.namelist():
                with z.open("dt.npy") as fh:
                    value = np.lib.format.read_array(fh, allow_pickle=False)
                dt = float(value.reshape(-1)[0]) if value.size == 1 else None
    except (zipfile.BadZipFile, OSError, KeyError, ValueError, TypeError, EOFError):
        return None
    if header is None or len(header[0]) != 3:
        return None
    return int(header[0][0]), int(header[0][1]), dt


def _check_declared_size(path: Path, declared: int) -> None:
    """Refuse, before decompressing anything, arrays that exceed the memory budget (a zip
    bomb declares gigabytes of zeros in a few kilobytes)."""
    budget = budget_bytes()
    if declared > budget:
        raise InputError(
            f"{path}: its arrays declare {gigabytes(declared)}, more than the"
            f" {gigabytes(budget)} memory budget (SWARMRULES_MEMORY_GB)"
        )


def _npz_declared_bytes(path: Path) -> int:
    total = 0
    try:
        with zipfile.ZipFile(path) as z:
            for info in z.infolist():
                if info.filename.endswith(".npy"):
                    with z.open(info) as fh:
                        total += _header_bytes(fh)
    except (zipfile.BadZipFile, OSError, ValueError, EOFError, NotImplementedError):
        return 0  # np.load gives the error
    return total


def _load_npz_arrays(path: Path, allow_pickle: bool) -> dict[str, np.ndarray]:
    _check_declared_size(path, _npz_declared_bytes(path))

    def load(pickles: bool) -> dict[str, np.ndarray]:
        with np.load(path, allow_pickle=pickles) as z:
            return {k: z[k] for k in z.files}

    try:
        try:
            return load(False)
        except ValueError as exc:
            if "pickle" not in str(exc):
                raise
        _trusted_pickle(path, allow_pickle)
        return load(True)
    except InputError:
        raise
    except (zipfile.BadZipFile, OSError, ValueError, EOFError, KeyError) as exc:
        raise InputError(f"{path}: not a readable .npz archive ({exc})") from None
    except Exception as exc:  # unpickling can raise anything
        raise InputError(f"{path}: could not load the archive ({exc})") from None


def _read_npz(path: Path, allow_pickle: bool) -> dict[str, Any]:
    z = _load_npz_arrays(path, allow_pickle)
    if "positions" not in z:
        found = excerpts(sorted(z))
        raise InputError(
            f"{path}: missing key 'positions' (found: {found}); a swarmrules .npz holds"
            " positions, dt and arena"
        )
    out: dict[str, Any] = {"pixels": False, "meta": {}}
    if "format_version" in z:
        version = _scalar(path, z["format_version"], "format_version")
        if version > FORMAT_VERSION:
            raise InputError(
                f"{path}: written by a newer swarmrules (format {version:g}); please upgrade"
            )
    out["xy"] = _check_xy(path, z["positions"], "positions")
    if "dt" in z:
        out["dt"] = _scalar(path, z["dt"], "dt")
        if not (math.isfinite(out["dt"]) and out["dt"] > 0):
            raise InputError(f"{path}: dt must be a positive finite number, got {out['dt']:g}")
    if "arena" in z:
        arena = _numeric_array(path, z["arena"], "arena")
        if arena.size != 2:
            raise InputError(f"{path}: arena must be two numbers (width, height)")
        try:
            out["arena"] = check_arena(tuple(float(v) for v in arena.ravel()))
        except InputError as exc:
            raise InputError(f"{path}: {exc}") from None
    if "tree" in z:
        tree = z["tree"]
        if tree.dtype.kind != "U" or tree.size != 1:
            raise InputError(f"{path}: tree must be a text string")
        out["tree"] = str(tree.reshape(()))
    if "seed" in z:
        seed = np.asarray(z["seed"])
        if seed.size != 1 or seed.dtype.kind not in "iu":
            raise InputError(f"{path}: seed must be a single whole number")
        out["seed"] = int(seed.reshape(()))
    if "scale" in z:
        out["file_scale"] = _scalar(path, z["scale"], "scale")
    world = _npz_world(path, z)
    if world:
        out["world"] = world
    if "headings" in z:
        out["headings"] = _numeric_array(path, z["headings"], "headings")
    if "meta" in z:
        meta = z["meta"]
        if meta.dtype.kind != "U" or meta.size != 1:
            raise InputError(f"{path}: meta must be a JSON text string")
        try:
            parsed = json.loads(str(meta.reshape(())))
        except json.JSONDecodeError as exc:
            raise InputError(f"{path}: meta is not valid JSON ({exc.msg})") from None
        except RecursionError:  # json recurses once per level of nesting
            raise InputError(f"{path}: meta is nested too deeply") from None
        if not isinstance(parsed, dict):
            raise InputError(f"{path}: meta must be a JSON object")
        out["meta"] = parsed
    return out


def _npz_world(path: Path, z: dict[str, np.ndarray]) -> dict[str, Any]:
    """The world settings a swarmrules .npz stores (``WORLD_NUMBERS``, ``boundary``)."""
    world: dict[str, Any] = {}
    for key in WORLD_NUMBERS:
        if key in z:
            v = _scalar(path, z[key], key)
            if not (math.isfinite(v) and v >= 0):
                raise InputError(f"{path}: {key} must be a finite number >= 0, got {v:g}")
            world[key] = v
    if "boundary" in z:
        b = z["boundary"]
        if b.dtype.kind != "U" or b.size != 1 or str(b.reshape(())) not in BOUNDARIES:
            raise InputError(f"{path}: boundary must be 'walls' or 'periodic'")
        world["boundary"] = str(b.reshape(()))
    return world


def _read_npy_object(path: Path, allow_pickle: bool) -> Any:
    try:
        with open(path, "rb") as fh:
            version = np.lib.format.read_magic(fh)
            if version == (1, 0):
                _, _, dtype = np.lib.format.read_array_header_1_0(fh)
            elif version == (2, 0):
                _, _, dtype = np.lib.format.read_array_header_2_0(fh)
            else:
                dtype = None  # format 3.0: find out by trying
    except (ValueError, OSError, EOFError, SyntaxError) as exc:
        raise InputError(f"{path}: not a readable .npy file ({exc})") from None
    with open(path, "rb") as fh:
        _check_declared_size(path, _header_bytes(fh))
    pickled = dtype is not None and dtype.hasobject
    if not pickled:
        try:
            arr = np.load(path, allow_pickle=False)
        except ValueError as exc:
            if dtype is not None or "pickle" not in str(exc):
                raise InputError(f"{path}: not a readable .npy file ({exc})") from None
            pickled = True  # a format 3.0 file holding objects
        except (OSError, EOFError) as exc:
            raise InputError(f"{path}: not a readable .npy file ({exc})") from None
    if pickled:
        _trusted_pickle(path, allow_pickle)
        try:
            arr = np.load(path, allow_pickle=True)
        except Exception as exc:  # unpickling can raise anything
            raise InputError(f"{path}: could not load the pickled contents ({exc})") from None
    if isinstance(arr, np.ndarray) and arr.dtype.hasobject and arr.shape == ():
        return arr.item()
    return arr


def _read_pickle_object(path: Path, allow_pickle: bool) -> Any:
    _trusted_pickle(path, allow_pickle)
    try:
        with open(path, "rb") as fh:
            return pickle.load(fh)
    except Exception as exc:  # unpickling can raise anything
        raise InputError(f"{path}: could not load the pickled contents ({exc})") from None


def _idtracker(path: Path, obj: Any) -> dict[str, Any]:
    out: dict[str, Any] = {"pixels": True, "meta": {"source": "idtracker.ai"}}
    if isinstance(obj, dict):
        if "trajectories" not in obj:
            found = excerpts(sorted(map(str, obj)))
            raise InputError(
                f"{path}: an idtracker.ai file needs a 'trajectories' entry (found: {found})"
            )
        out["xy"] = _check_xy(path, obj["trajectories"], "trajectories")
        fps = obj.get("frames_per_second")
        if fps is not None:
            f = _scalar(path, fps, "frames_per_second")
            if not (math.isfinite(f) and f > 0):
                raise InputError(f"{path}: frames_per_second must be positive, got {f:g}")
            out["dt"] = 1.0 / f
        body = obj.get("body_length")
        if isinstance(body, numbers.Real) and math.isfinite(float(body)):
            out["meta"]["body_length_px"] = float(body)
    elif isinstance(obj, np.ndarray):
        out["xy"] = _check_xy(path, obj, "trajectories")
    else:
        raise InputError(
            f"{path}: expected idtracker.ai trajectories (a dict with 'trajectories', or an"
            f" array of shape (frames, individuals, 2)), found a {type(obj).__name__}"
        )
    return out


def _csv_text(path: Path) -> str:
    try:
        with open(path, encoding="utf-8-sig", newline="") as fh:
            return fh.read()
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text file (it is not valid UTF-8)") from None


def _parse_numbers(path: Path, values: list[str], lines: list[int], column: str) -> np.ndarray:
    try:
        return np.array(values, dtype=np.float64)
    except ValueError:
        pass  # find the offending value for the message
    out = np.empty(len(values), dtype=np.float64)
    for k, v in enumerate(values):
        try:
            out[k] = float(v)
        except ValueError:
            raise InputError(
                f"{path}: line {lines[k]}: {column} must be a number, got {excerpt(v)}"
            ) from None
    return out


def _read_csv(path: Path) -> dict[str, Any]:
    text = _csv_text(path)
    raw_lines = text.splitlines()
    start = 0
    while start < len(raw_lines) and (
        not raw_lines[start].strip() or raw_lines[start].lstrip().startswith("#")
    ):
        start += 1
    if start == len(raw_lines):
        raise InputError(f"{path}: the file has no header line (expected frame,id,x,y)")
    header_line = raw_lines[start]
    delim = next((d for d in (",", "\t", ";") if d in header_line), ",")
    reader = csv.reader(raw_lines[start:], delimiter=delim)
    header = [h.strip().lower() for h in next(reader)]
    expected = "expected a header frame,id,x,y or frame,particle,x,y"
    if any(_is_number(h) for h in header if h):
        raise InputError(f"{path}: the first line must be a header ({expected})")
    id_name = "id" if "id" in header else "particle" if "particle" in header else None
    found = excerpts(header)
    for name in ("frame", id_name or "id", "x", "y"):
        if name not in header:
            raise InputError(f"{path}: no column '{name}' (found: {found}); {expected}")
    for name in ("frame", id_name, "x", "y"):
        if header.count(name) > 1:
            raise InputError(f"{path}: column '{name}' appears more than once")
    cols = [header.index(n) for n in ("frame", id_name, "x", "y")]
    need = max(cols) + 1
    frames_s: list[str] = []
    ids_s: list[str] = []
    xs: list[str] = []
    ys: list[str] = []
    lines: list[int] = []
    for row in reader:
        if not row or not any(c.strip() for c in row):
            continue
        line = start + reader.line_num
        if len(row) < need:
            raise InputError(f"{path}: line {line} has {len(row)} fields, expected at least {need}")
        f, i, x, y = (row[c].strip() for c in cols)
        if not f:
            raise InputError(f"{path}: line {line}: frame is empty")
        if not i:
            raise InputError(f"{path}: line {line}: {id_name} is empty")
        frames_s.append(f)
        ids_s.append(i)
        xs.append(x or "nan")
        ys.append(y or "nan")
        lines.append(line)
    if not lines:
        raise InputError(f"{path}: the file has a header but no data rows, so no agents")

    frame_f = _parse_numbers(path, frames_s, lines, "frame")
    bad = ~np.isfinite(frame_f) | (frame_f != np.round(frame_f))
    if bad.any():
        k = int(np.argmax(bad))
        raise InputError(
            f"{path}: line {lines[k]}: frame must be a whole number, got {excerpt(frames_s[k])}"
        )
    x = _parse_numbers(path, xs, lines, "x")
    y = _parse_numbers(path, ys, lines, "y")
    for arr, name in ((x, "x"), (y, "y")):
        if np.isinf(arr).any():
            k = int(np.argmax(np.isinf(arr)))
            raise InputError(f"{path}: line {lines[k]}: {name} is infinite")

    frame_i = frame_f.astype(np.int64)
    first = int(frame_i.min())
    n_frames = int(frame_i.max()) - first + 1
    ids: list[Any]
    if all(_is_number(i) for i in ids_s):
        id_f = np.array([float(i) for i in ids_s])
        if np.all(np.isfinite(id_f)) and np.all(id_f == np.round(id_f)):
            id_keys: np.ndarray = id_f.astype(np.int64)
        else:
            id_keys = id_f
    else:
        id_keys = np.array(ids_s, dtype=object)
    uniq, agent = np.unique(id_keys, return_inverse=True)
    ids = [v.item() if isinstance(v, np.generic) else v for v in uniq]
    n_agents = len(ids)
    if n_frames < 2:
        raise InputError(
            f"{path}: a trajectory needs at least 2 frames, the file has only frame {first}"
        )
    if n_frames * n_agents > MAX_CELLS:
        raise InputError(
            f"{path}: frames {first} to {first + n_frames - 1} for {n_agents} ids would need"
            f" {n_frames * n_agents:,} positions, too many; check the frame column"
        )
    fidx = frame_i - first
    cell = fidx * n_agents + agent
    order = np.argsort(cell, kind="stable")
    dup = np.flatnonzero(np.diff(cell[order]) == 0)
    if dup.size:
        k = int(order[dup[0] + 1])
        frame, agent = (excerpt(v, quote=False) for v in (frames_s[k], ids_s[k]))
        raise InputError(
            f"{path}: line {lines[k]}: frame {frame} has more than one row for {id_name} {agent}"
        )
    xy = np.full((n_frames, n_agents, 2), np.nan)
    xy[fidx, agent, 0] = x
    xy[fidx, agent, 1] = y
    return {
        "xy": xy,
        "pixels": None,  # decided by the scale argument
        "meta": {"source": "csv", "id_column": id_name, "first_frame": first, "ids": ids},
    }


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


# ----------------------------------------------------------------------------- placement


def _finite_bounds(path: Path, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    ok = np.isfinite(xy).all(axis=2)
    if not ok.any():
        raise InputError(f"{path}: no position in the file is a number (all are missing)")
    pts = xy[ok]
    return pts.min(axis=0), pts.max(axis=0)


def _axis_source(image: bool, y_down: bool | None) -> str:
    if y_down is not None:
        return "--y-down" if y_down else "--y-up"
    if image:
        return "image pixels: y down"
    return "metric file: y up"


def _fit_to_arena(
    path: Path, xy: np.ndarray, arena: tuple[float, float], flip: bool = True
) -> tuple[np.ndarray, float]:
    lo, hi = _finite_bounds(path, xy)
    extent = hi - lo
    if not (extent > 0).any():
        raise InputError(f"{path}: cannot fit a scale, every position is the same; pass --scale")
    scale = float(max(extent[0] / arena[0], extent[1] / arena[1]))
    w, h = extent / scale
    out = np.empty_like(xy)
    out[..., 0] = (xy[..., 0] - lo[0]) / scale + (arena[0] - w) / 2
    y = (hi[1] - xy[..., 1]) if flip else (xy[..., 1] - lo[1])
    out[..., 1] = y / scale + (arena[1] - h) / 2
    return out, scale


def _check_inside(path: Path, xy: np.ndarray, arena: tuple[float, float]) -> None:
    lo, hi = _finite_bounds(path, xy)
    for axis, name in ((0, "x"), (1, "y")):
        size = arena[axis]
        tol = ARENA_TOLERANCE * size
        for v in (lo[axis], hi[axis]):
            if v < -tol or v > size + tol:
                raise InputError(
                    f"{path}: positions reach {name} = {v:g} m, outside the"
                    f" {arena[0]:g} x {arena[1]:g} m arena; check the arena size, the scale"
                    " and the units (pass --scale if the file is in pixels)"
                )


# ----------------------------------------------------------------------------- public


def read_trajectory(
    path: str | os.PathLike[str],
    *,
    dt: float | None = None,
    fps: float | None = None,
    scale: float | None = None,
    arena: float | Sequence[float] | None = None,
    allow_pickle: bool = False,
    y_down: bool | None = None,
) -> Trajectory:
    """Read a trajectory file (.npz, CSV long format, idtracker.ai .npy); see the module doc.

    dt/fps: seconds per frame or frames per second, when the file has none. scale: pixels
    dt/fps: seconds per frame or frames per second, when the file has none. scale: pixels
    per metre (converts pixels, or any file unit, to metres). arena: (width, height) in
    metres (in the file's units without a scale), or one number for a square.
    allow_pickle: load pickled files (they can run code; never without the user's explicit
    consent). y_down: the file's y axis points down (image rows); default: True for
    idtracker.ai, else False.
    """
    path = Path(path)
    arg_dt = _arg_dt(dt, fps)
    arg_scale = None if scale is None else check_scale(scale)
    arg_arena = None if arena is None else check_arena(arena)

    kind, desc = _sniff(path)
    ext = path.suffix.lower()
    if kind == "empty":
        raise InputError(f"{path} is empty")
    if ext in _EXPECTED and kind not in _EXPECTED[ext][0]:
        what = "text" if kind == "csv" else desc
        raise InputError(f"{path} is not {_EXPECTED[ext][1]}: the file is {what}")
    if kind in ("image", "video", "other"):
        raise InputError(
            f"{path} is {desc}, not a trajectory file (expected a .npz, an idtracker.ai"
            " .npy or a CSV with columns frame,id,x,y)"
        )

    if kind == "npz":
        raw = _read_npz(path, allow_pickle)
        if "arena" not in raw:
            raw["meta"]["arena_source"] = "bounding box"  # the world infers it
        if arg_scale is not None:
            raise InputError(
                f"{path}: scale applies to pixel data (CSV or idtracker.ai files); a .npz"
                " trajectory is already in metres"
            )
    elif kind == "trex":
        raw = read_trex(path)
    elif kind == "hdf5":
        raw = read_sleap(path)
    elif kind == "npy":
        raw = _idtracker(path, _read_npy_object(path, allow_pickle))
    elif kind == "pickle":
        raw = _idtracker(path, _read_pickle_object(path, allow_pickle))
    else:
        raw = _read_csv(path)
        raw["pixels"] = arg_scale is not None
    image = raw["meta"].get("source") in ("idtracker.ai", "SLEAP")  # image coordinates
    flip = raw["pixels"] and image if y_down is None else y_down
    if kind == "npz" and y_down:
        raise InputError(f"{path}: a swarmrules .npz has y up (north); leave --y-down out")

    provenance = kind != "npz"
    meta: dict[str, Any] = raw["meta"]
    if provenance:
        meta = {"source": meta.pop("source"), "path": str(path), **meta}

    # time step
    file_dt = raw.get("dt")
    if file_dt is not None:
        if arg_dt is not None and not _close(file_dt, arg_dt):
            raise InputError(
                f"{path}: the file says dt = {file_dt:g} s but dt = {arg_dt:g} s was given;"
                " leave dt/fps out to use the file's"
            )
        step, dt_source = file_dt, "file"
    elif arg_dt is not None:
        step, dt_source = arg_dt, "argument"
    else:
        step, dt_source = 1.0, "unknown"  # times in frames: see swarmrules.world

    # arena
    file_arena = raw.get("arena")
    if file_arena is not None:
        if arg_arena is not None and not all(map(_close, file_arena, arg_arena)):
            raise InputError(
                f"{path}: the file says the arena is {file_arena[0]:g} x {file_arena[1]:g} m"
                f" but {arg_arena[0]:g} x {arg_arena[1]:g} m was given; leave arena out"
                " to use the file's"
            )
        known, arena_source = file_arena, "file"
    elif arg_arena is not None:
        known, arena_source = arg_arena, "argument"
    else:
        known, arena_source = None, "bounding box"

    # units and axes
    xy = raw["xy"]
    used_scale = raw.get("file_scale")
    sign = -1.0 if flip else 1.0
    unit = "m"
    if arg_scale is not None:
        used_scale = arg_scale
        xy = np.stack([xy[..., 0] / arg_scale, sign * xy[..., 1] / arg_scale], axis=-1)
        if known is not None and flip:
            xy[..., 1] += known[1]
        meta["scale_source"] = "argument"
    elif raw["pixels"] and known is not None:
        xy, used_scale = _fit_to_arena(path, xy, known, flip)
        meta["scale_source"] = "fitted to arena"
    elif raw["pixels"] or flip:
        unit = "px" if raw["pixels"] else "file unit"
        xy = np.stack([xy[..., 0], sign * xy[..., 1]], axis=-1)
    elif kind == "csv":
        unit = "file unit"  # a CSV does not say; y up unless --y-down
    if raw.get("y_down") and known is not None:  # TRex: metres, y down, top = north wall
        xy[..., 1] += known[1]
    if provenance:
        meta["units"] = "pixels" if raw["pixels"] else "metres"
        meta["length_unit"] = unit
        meta["y_axis"] = "down" if flip else "up"
        meta["y_axis_source"] = _axis_source(image, y_down)
        meta["dt_source"] = dt_source
        meta["arena_source"] = arena_source

    if known is None:
        lo, _ = _finite_bounds(path, xy)
        shift = np.where(lo < 0, -lo, 0.0)
        if (shift != 0).any():
            xy = xy + shift
            meta["shift"] = [float(s) for s in shift]
        _, hi = _finite_bounds(path, xy)
        for value, name in zip(hi, ("x", "y"), strict=True):
            if not value > 0:
                raise InputError(
                    f"{path}: cannot infer the arena from the data, every {name} position is"
                    " at the origin; pass --arena"
                )
        try:
            known = check_arena((float(hi[0]), float(hi[1])))
        except InputError as exc:
            raise InputError(
                f"{path}: the positions span {hi[0]:g} x {hi[1]:g}, too large for an arena"
                " (is the file in pixels? pass --scale)"
            ) from exc
    else:
        _check_inside(path, xy, known)

    try:
        return Trajectory(
            positions=xy,
            dt=step,
            arena=known,
            tree=raw.get("tree"),
            seed=raw.get("seed"),
            scale=used_scale,
            meta=meta,
            world=raw.get("world"),
            headings=raw.get("headings"),
        )
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None


def _npz_payload(traj: Trajectory) -> dict[str, np.ndarray]:
    payload = {
        "format_version": np.asarray(FORMAT_VERSION, dtype=np.int64),
        "positions": np.asarray(traj.positions, dtype=np.float64),
        "dt": np.asarray(traj.dt, dtype=np.float64),
        "arena": np.asarray(traj.arena, dtype=np.float64),
    }
    if traj.tree is not None:
        payload["tree"] = np.asarray(traj.tree, dtype=np.str_)
    if traj.seed is not None:
        payload["seed"] = np.asarray(traj.seed, dtype=np.int64)
    if traj.scale is not None:
        payload["scale"] = np.asarray(traj.scale, dtype=np.float64)
    for key, value in (traj.world or {}).items():
        if key in WORLD_NUMBERS:
            payload[key] = np.asarray(value, dtype=np.float64)
        elif key == "boundary" and value in BOUNDARIES:
            payload[key] = np.asarray(value, dtype=np.str_)
        else:
            raise InputError(f"world setting {key}={value!r} cannot be saved")
    if traj.headings is not None:
        payload["headings"] = np.asarray(traj.headings, dtype=np.float64)
    if traj.meta:
        try:
            text = json.dumps(traj.meta)
        except (TypeError, ValueError) as exc:
            raise InputError(f"trajectory meta cannot be saved as JSON ({exc})") from None
        payload["meta"] = np.asarray(text, dtype=np.str_)
    return payload


def write_trajectory(traj: Trajectory, path: str | os.PathLike[str]) -> Path:
    """Write ``traj`` as the project's .npz, atomically (whole file or nothing)."""
    if not isinstance(traj, Trajectory):
        raise InputError(f"expected a Trajectory, got {type(traj).__name__}")
    payload = _npz_payload(traj)  # fails before anything touches the disk

    def write(fh: IO[bytes]) -> None:
        np.savez_compressed(fh, **payload)

    return atomic_write(path, write)


def write_csv_long(traj: Trajectory, path: str | os.PathLike[str]) -> Path:
    """Write ``traj`` as CSV long format ``frame,id,x,y`` in metres, atomically.

    Frames are numbered from 0; ids are ``meta["ids"]`` when it lists one distinct id per
    agent, else 0 .. agents-1. Missing (NaN) positions get no row. dt and arena are not
    stored: pass them back to ``read_trajectory``.
    """
    if not isinstance(traj, Trajectory):
        raise InputError(f"expected a Trajectory, got {type(traj).__name__}")
    ids = traj.meta.get("ids")
    if not (
        isinstance(ids, list)
        and len(ids) == traj.agents
        and len({str(i) for i in ids}) == traj.agents
        and all(isinstance(i, int | str) and "," not in str(i) for i in ids)
    ):
        ids = list(range(traj.agents))
    pos = traj.positions.tolist()

    def write(fh: IO[str]) -> None:
        buf = io.StringIO()
        buf.write("frame,id,x,y\n")
        for f, frame in enumerate(pos):
            for a, (x, y) in enumerate(frame):
                if math.isnan(x) or math.isnan(y):
                    continue
                buf.write(f"{f},{ids[a]},{x!r},{y!r}\n")
            if buf.tell() > 1 << 20:
                fh.write(buf.getvalue())
                buf = io.StringIO()
        fh.write(buf.getvalue())

    return atomic_write(path, write, text=True)
