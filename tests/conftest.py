"""Fixtures shared by every test folder, and what makes the suite safe to run in two
processes at once (pytest-xdist, `make test`)."""

import fcntl
import os

import pytest
from numba.core import caching, dispatcher, sigutils


def _lock_numba_cache_saves() -> None:
    """numba writes each cache file atomically but extends a function's index without a
    lock: two processes saving new signatures of one function at once can both take data
    file number 1, and the index then names the other signature's code. xdist workers
    compile side by side, so saves here hold a lock on the cache folder."""
    save = caching.IndexDataCacheFile.save
    if getattr(save, "locked", False):
        return

    def locked_save(self, key, data):
        with open(os.path.join(self._cache_path, ".save.lock"), "a") as handle:
            fcntl.flock(handle, fcntl.LOCK_EX)
            try:
                save(self, key, data)
            finally:
                fcntl.flock(handle, fcntl.LOCK_UN)

    locked_save.locked = True
    caching.IndexDataCacheFile.save = locked_save


_COMPILING: set[str] = set()  # the compile locks this process holds


def _compile_each_function_once() -> None:
    """Two xdist workers that need a kernel at the same moment would both compile it.
    A lock per cached function makes the second wait and then load the first one's
    cache entry (``Dispatcher.compile`` reads the disk cache before compiling). Locks are
    taken caller before callee and the kernels do not recurse into each other, so there
    is no cycle; a function's own nested compiles (another signature) re-enter."""
    compile_ = dispatcher.Dispatcher.compile
    if getattr(compile_, "locked", False):
        return

    def locked_compile(self, sig):
        path = getattr(getattr(self, "_cache", None), "_cache_path", None)
        args, _ = sigutils.normalize_signature(sig)
        if path is None or self.overloads.get(tuple(args)) is not None:
            return compile_(self, sig)
        lock = os.path.join(path, f".{self._cache._cache_file._index_name}.lock")
        if lock in _COMPILING:
            return compile_(self, sig)
        os.makedirs(path, exist_ok=True)
        with open(lock, "a") as handle:
            fcntl.flock(handle, fcntl.LOCK_EX)
            _COMPILING.add(lock)
            try:
                return compile_(self, sig)
            finally:
                _COMPILING.discard(lock)
                fcntl.flock(handle, fcntl.LOCK_UN)

    locked_compile.locked = True
    dispatcher.Dispatcher.compile = locked_compile


_lock_numba_cache_saves()
_compile_each_function_once()


@pytest.fixture
def cli(capsys):
    """Run the CLI in-process: (exit status, stdout, stderr)."""
    from swarmrules.cli.main import main  # imported after numba's cache is locked

    def run(*argv: str):
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exc:  # argparse exits for usage errors and --help
            code = exc.code
        out, err = capsys.readouterr()
        return code, out, err

    return run


@pytest.fixture
def small_obs(tmp_path, cli):
    """A small simulated observation file (10 agents, 30 ticks)."""
    path = tmp_path / "obs.npz"
    code, _, err = cli("simulate", "A NE R", "--agents", 10, "--ticks", 30, "-o", path)
    assert code == 0, err
    return path
