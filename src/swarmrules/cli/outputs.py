"""Output places checked before any work starts (exit 2 instead of a late failure).

Every command calls ``check_output_file`` or ``check_output_dir`` on each place it will
write, first thing, with the files it reads as ``inputs``: an output that cannot be
written (a missing folder, a path below a regular file, ``/proc/x``, a folder where a
file goes) or that would replace one of the inputs is refused before anything is read
or computed.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterable
from pathlib import Path

from swarmrules.errors import InputError

__all__ = ["check_output_file", "check_output_dir", "check_distinct"]

Paths = Iterable[str | os.PathLike[str] | None]


def _same(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:  # one of them does not exist: compare the names they resolve to
        return a.resolve() == b.resolve()


def _refuse_inputs(path: Path, inputs: Paths) -> None:
    for given in inputs:
        if given is not None and Path(given).is_file() and _same(path, Path(given)):
            raise InputError(
                f"cannot write {path}: it is the input {given}; choose another output name"
            )


def _probe(folder: Path, target: Path) -> None:
    """Create and delete a file in ``folder``: the only test that also holds for root, for
    read-only mounts and for /proc (permission bits alone do not say)."""
    try:
        fd, name = tempfile.mkstemp(dir=folder, prefix=".swarmrules-probe.", suffix=".tmp")
    except PermissionError:
        raise InputError(f"cannot write {target}: permission denied in {folder}") from None
    except OSError as exc:
        raise InputError(f"cannot write {target}: {exc.strerror or exc}") from None
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(name)


def _existing_ancestor(path: Path) -> Path:
    """The nearest existing folder at or above ``path``; refuses a file on the way."""
    for parent in (path, *path.parents):
        if parent.exists() or parent.is_symlink():
            if not parent.is_dir():
                raise InputError(f"cannot write {path}: {parent} is a file, not a folder")
            return parent
    return Path(".")


def check_output_file(
    path: str | os.PathLike[str], *, inputs: Paths = (), what: str = "output"
) -> Path:
    """``path`` as a Path, once it is known that a file can be written there."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"cannot write {path}: it is a folder")
    if path.exists() and not path.is_file():
        raise InputError(f"cannot write {path}: it is not a regular file")
    folder = path.parent
    if not folder.is_dir():
        if folder.exists() or any(p.is_file() for p in folder.parents):
            _existing_ancestor(folder)
        raise InputError(f"cannot write {path}: folder {folder} does not exist")
    _refuse_inputs(path, inputs)
    _probe(folder, path)
    return path


def check_output_dir(
    path: str | os.PathLike[str], *, inputs: Paths = (), files: Iterable[str] = ()
) -> Path:
    """``path`` as a Path, once it is known that the folder (created if missing, with its
    parents) can hold ``files``, none of them an input or an existing folder."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise InputError(f"output {path} exists and is not a folder")
    base = _existing_ancestor(path)
    inputs = list(inputs)
    for name in files:
        target = path / name
        if target.is_dir():
            raise InputError(f"cannot write {target}: it is a folder")
        _refuse_inputs(target, inputs)
    _probe(base, path)
    return path


def check_distinct(*paths: str | os.PathLike[str] | None) -> None:
    """Refuse two outputs of one command that name the same file."""
    seen: list[Path] = []
    for given in paths:
        if given is None:
            continue
        path = Path(given)
        for other in seen:
            if _same(path, other):
                raise InputError(
                    f"{other} and {path} name the same file; give each output its own name"
                )
        seen.append(path)
