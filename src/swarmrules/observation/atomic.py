"""All-or-nothing file writes (SPEC §8: an output file either appears whole or not at all).

Two tools, for every package that writes files:

- ``atomic_path(path)``: a context manager that yields a temporary path in the same folder
  as ``path`` (same suffix, so libraries that choose a format from the extension, such as
  video writers, still work). When the block ends without an exception the temporary file
  replaces ``path`` in one ``os.replace``; on any exception it is deleted and ``path`` is
  left exactly as it was (absent, or its old content).
- ``atomic_write(path, write_fn, *, text=False)``: opens the temporary file (binary, or
  UTF-8 text with ``newline=""``), calls ``write_fn(fileobj)``, flushes and fsyncs it, and
  then replaces ``path`` the same way.

The final file gets the permissions a plain ``open(path, "w")`` would give (0o666 minus the
umask), or keeps the mode of the file it replaces. Problems with the destination itself
(missing folder, ``path`` is a folder, permission denied) raise ``InputError``; exceptions
from ``write_fn`` or from the ``with`` block propagate unchanged after the clean-up.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any

from swarmrules.errors import InputError

__all__ = ["atomic_path", "atomic_write"]

# Read once at import (os.umask can only be read by setting it).
_UMASK = os.umask(0o022)
os.umask(_UMASK)


def _check_destination(path: Path) -> None:
    folder = path.parent
    if path.is_dir():
        raise InputError(f"cannot write {path}: it is a folder")
    if not folder.exists():
        raise InputError(f"cannot write {path}: folder {folder} does not exist")
    if not folder.is_dir():
        raise InputError(f"cannot write {path}: {folder} is not a folder")


def _final_mode(path: Path) -> int:
    try:
        return stat.S_IMODE(os.stat(path).st_mode)
    except OSError:
        return 0o666 & ~_UMASK


def _fsync_folder(folder: Path) -> None:
    # Best effort: makes the rename durable on POSIX; not possible everywhere.
    with contextlib.suppress(OSError, AttributeError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; move it onto ``path`` only on success."""
    path = Path(path)
    _check_destination(path)
    try:
        fd, tmp_name = tempfile.mkstemp(
            dir=path.parent, prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}"
        )
    except PermissionError as exc:
        raise InputError(f"cannot write {path}: permission denied") from exc
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror or exc}") from exc
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        if not tmp.exists():
            raise InputError(f"cannot write {path}: nothing was written")
        os.chmod(tmp, _final_mode(path))
        try:
            os.replace(tmp, path)
        except IsADirectoryError as exc:
            raise InputError(f"cannot write {path}: it is a folder") from exc
        except PermissionError as exc:
            raise InputError(f"cannot write {path}: permission denied") from exc
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    _fsync_folder(path.parent)


def atomic_write(
    path: str | os.PathLike[str],
    write_fn: Callable[[IO[Any]], object],
    *,
    text: bool = False,
) -> Path:
    """Write ``path`` all at once: ``write_fn`` gets an open temporary file to fill.

    ``text=False`` gives a binary file object, ``text=True`` a UTF-8 text one (``newline=""``
    so that the csv module controls line endings). Returns ``path`` as a ``Path``.
    """
    path = Path(path)
    with atomic_path(path) as tmp:
        if text:
            fh: IO[Any] = open(tmp, "w", encoding="utf-8", newline="")  # noqa: SIM115
        else:
            fh = open(tmp, "wb")  # noqa: SIM115
        with fh:
            write_fn(fh)
            fh.flush()
            os.fsync(fh.fileno())
    return path
