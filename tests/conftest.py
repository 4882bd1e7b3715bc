"""Fixtures shared by every test folder, and what makes the suite safe to run in two
processes at once (pytest-xdist, `make test`)."""

import fcntl
import os
import zlib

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
    A lock per cached function and signature makes the second wait and then load the
    first one's cache entry (``Dispatcher.compile`` reads the disk cache before
    compiling). Locks are taken caller before callee and the kernels do not recurse into
    each other, so there is no cycle; a lock this process holds re-enters."""
    compile_ = dispatcher.Dispatcher.compile
    if getattr(compile_, "locked", False):
        return

    def locked_compile(self, sig):
        path = getattr(getattr(self, "_cache", None), "_cache_path", None)
        args, _ = sigutils.normalize_signature(sig)
        if path is None or self.overloads.get(tuple(args)) is not None:
            return compile_(self, sig)
        # one lock per signature: two signatures of one function compile side by side
        # (their index saves are locked above), the same one only once
        key = zlib.crc32(str(tuple(args)).encode())
        lock = os.path.join(path, f".{self._cache._cache_file._index_name}.{key:08x}.lock")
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


# --- warming numba's cache, one chain of kernels per worker --------------------------
# With an empty cache (CI's fresh clone) compiling the kernels is most of the suite, and
# a worker that needs a kernel the other is compiling waits for it (the lock above): the
# two workers then compile one after the other. Each worker therefore first compiles
# its share of the independent chains (each the product's own call, so the signatures
# the tests use), the dearest first, so that both compile from the start.


def _paper(boundary: str, agents: int = 5) -> None:
    import numpy as np

    from swarmrules.config import SimConfig
    from swarmrules.simulation import random_initial_positions, simulate
    from swarmrules.trees import encode_batch, parse_tree

    side = 8.0 * max(1.0, agents / 20) ** 0.5  # room for a big swarm
    cfg = SimConfig(agents=agents, boundary=boundary, arena=(side, side))
    rng = np.random.default_rng(0)
    init = random_initial_positions(rng, agents, cfg)[None]
    simulate(encode_batch([parse_tree("A R")]), init, rng.random((1, 2, agents)) * 6.28, cfg)


def _extended(boundary: str) -> None:
    import numpy as np

    from swarmrules.config import SimConfig
    from swarmrules.simulation import random_initial_positions
    from swarmrules.simulation.extended import simulate_nodes, unit_headings
    from swarmrules.trees.extended import parse_node

    cfg = SimConfig(agents=5, boundary=boundary)
    rng = np.random.default_rng(0)
    init = random_initial_positions(rng, 5, cfg)[None]
    heads = unit_headings(rng.random((1, 5)) * 6.28)
    tree = parse_node("fallback(misaligned[45,2], sequence(alignment[2], random))")
    simulate_nodes([tree], init, heads, rng.random((1, 2, 5)) * 6.28, cfg)


def _metrics(boundary: str, agents: int = 5) -> None:
    import numpy as np

    from swarmrules.config import SimConfig
    from swarmrules.metrics.motion import ALL_CHANNELS, measure

    cfg = SimConfig(boundary=boundary)  # only its sensing distance and period
    pos = np.random.default_rng(0).random((1, 3, agents, 2)) * 5
    measure(pos, ALL_CHANNELS, sensing_distance=cfg.sensing_distance, period=cfg.period)


def _big(boundary: str) -> None:
    """The cell-list simulator and the metrics' pass frame by frame (big swarms)."""
    from swarmrules.metrics.kernels import PAIRS_MIN
    from swarmrules.simulation.kernels import GRID_MIN, GRID_MIN_PERIODIC

    _paper(boundary, GRID_MIN_PERIODIC if boundary == "periodic" else GRID_MIN)
    _metrics(boundary, PAIRS_MIN)


# (worker share, warm-up): with an empty cache the simulators take 50-75 s each, the
# big-swarm chains 110-150 s, the metrics about 20 s, so each share is about 250-300 s
_CHAINS = (
    (0, lambda: _paper("periodic")),
    (0, lambda: _big("periodic")),
    (0, lambda: _extended("periodic")),
    (0, lambda: _metrics("walls")),
    (1, lambda: _extended("walls")),
    (1, lambda: _big("walls")),
    (1, lambda: _paper("walls")),
    (1, lambda: _metrics("periodic")),
)


def pytest_sessionstart(session) -> None:
    """In xdist workers gw0 and gw1, compile their shares of ``_CHAINS`` (a warm cache
    loads them in about a second); one process, or further workers, warm nothing."""
    worker = os.environ.get("PYTEST_XDIST_WORKER", "")
    count = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    if not worker.startswith("gw") or count < 2:
        return
    index = int(worker[2:])
    for share, warm in _CHAINS:
        if share % count == index:
            warm()
