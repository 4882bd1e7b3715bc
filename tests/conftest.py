"""Fixtures shared by every test folder, and what makes the suite safe to run in two
processes at once (pytest-xdist, `make test`)."""

import fcntl
import os

import pytest
from numba.core import caching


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


_lock_numba_cache_saves()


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
