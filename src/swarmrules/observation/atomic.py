"""All-or-nothing file writes (SPEC §8: an output file either appears whole or not at all).

Three tools, for every package that writes files:

- ``atomic_path(path)``: a context manager that yields a temporary path in the same folder
  as ``path`` (same suffix, so libraries that choose a format from the extension, such as
  video writers, still work). When the block ends without an exception the temporary file
  replaces ``path`` in one ``os.replace``; on any exception it is deleted and ``path`` is
  left exactly as it was (absent, or its old content).
- ``atomic_write(path, write_fn, *, text=False)``: opens the temporary file (binary, or
  UTF-8 text with ``newline=""``), calls ``write_fn(fileobj)``, flushes and fsyncs it, and
  then replaces ``path`` the same way.

- ``locked_folder(path)``: a context manager that holds an exclusive lock on an output
  folder (created if missing) for a whole run, so a second run writing there at the same
  time stops at once with an ``InputError`` instead of mixing its files with the first's.
  The lock is ``flock`` on the folder itself: no lock file to leave behind, and the kernel
  releases it when the process dies, even by ``kill -9``. On an exception, folders it
  created are removed again if they are still empty.

The final file gets the permissions a plain ``open(path, "w")`` would give (0o666 minus the
umask), or keeps the mode of the file it replaces. Problems with the destination itself
(missing folder, ``path`` is a folder, permission denied) raise ``InputError``; exceptions
from ``write_fn`` or from the ``with`` block propagate unchanged after the clean-up.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import stat
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any

from swarmrules.errors import InputError

__all__ = ["atomic_path", "atomic_write", "locked_folder"]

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


_HELD: dict[str, int] = {}  # folders this process holds locked -> nesting depth


def _make_folders(path: Path) -> list[Path]:
    """mkdir -p; returns the folders created, deepest first."""
    created = []
    for folder in (path, *path.parents):
        if folder.exists():
            break
        created.append(folder)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except FileExistsError as exc:
        raise InputError(f"output {path} exists and is not a folder") from exc
    except PermissionError as exc:
        raise InputError(f"cannot create {path}: permission denied") from exc
    except OSError as exc:
        raise InputError(f"cannot create {path}: {exc.strerror or exc}") from exc
    return created


@contextlib.contextmanager
def locked_folder(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Hold ``path`` (created if missing) locked against other processes for the block."""
    path = Path(path)
    key = os.path.realpath(path)
    if key in _HELD:  # re-entered by the same run: it already holds the lock
        _HELD[key] += 1
        try:
            yield path
        finally:
            _HELD[key] -= 1
        return
    created = _make_folders(path)
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise InputError(
                f"{path} is being written by another swarmrules run; wait for it to finish"
                " or choose another folder"
            ) from None
        _HELD[key] = 1
        try:
            yield path
        except BaseException:
            for folder in created:  # deepest first; stops at the first one not empty
                try:
                    folder.rmdir()
                except OSError:
                    break
            raise
        finally:
            del _HELD[key]
    finally:
        os.close(fd)
