"""What a worker runs: observe each target, extract its tree, score it.

Imported by worker processes (the local pool preloads it in its fork server, with
``NUMBA_NUM_THREADS=1`` in the environment) and by Dask workers. Each task limits numba
to one thread as well (``numba.set_num_threads``): one process per core is the
parallelism, and numba's thread pool only costs time on the small batches of one search.
"""

from __future__ import annotations

import os
import select
import signal
import tempfile
import threading
import time
from pathlib import Path

import numba

from swarmrules.config import SearchConfig
from swarmrules.errors import InputError
from swarmrules.experiments.records import make_record
from swarmrules.experiments.targets import BenchmarkConfig, TargetSpec
from swarmrules.observation import Trajectory
from swarmrules.search import extract
from swarmrules.synthetic import observe

__all__ = [
    "init_worker",
    "limit_threads",
    "observation",
    "run_batch",
    "run_target",
    "video_available",
]


def video_available() -> str | None:
    """None when ``--from video`` can run, else why not."""
    try:
        from swarmrules.video import TrackOptions, render_video, track_video  # noqa: F401
    except ImportError as exc:
        return f"the video package is not available ({exc})"
    return None


def _through_video(traj: Trajectory, tick: float, folder: Path) -> Trajectory:
    """Render ``traj`` to a video and track it back to a trajectory on the model tick."""
    from swarmrules.video import RenderOptions, TrackOptions, render_video, track_video

    path = folder / "observation.mp4"
    render_video(traj, path, RenderOptions())
    tracked = track_video(path, TrackOptions(tick=tick)).trajectory
    return tracked


def observation(config: BenchmarkConfig, spec: TargetSpec) -> Trajectory:
    """The observed trajectory of a target: simulated, and through a video if asked."""
    traj = observe(spec.tree, config.sim, spec.observation_seed)
    if config.source == "video":
        why = video_available()
        if why:
            raise InputError(f"--from video: {why}")
        with tempfile.TemporaryDirectory(prefix="swarmrules-bench-") as tmp:
            traj = _through_video(traj, config.sim.tick, Path(tmp))
    return traj


def run_target(config: BenchmarkConfig, spec: TargetSpec) -> dict:
    """Observe, extract and score one target: its record (seconds: all of it)."""
    start = time.perf_counter()
    obs = observation(config, spec)
    search = SearchConfig(**{**_search_fields(config.search), "seed": spec.search_seed})
    result = extract(obs, search, config.sim)
    summary = {
        "fitness": result.fitness,
        "evaluations": result.evaluations,
        "runs": result.runs,
        "seconds": time.perf_counter() - start,
        "history": result.history,
        "warnings": result.warnings,
    }
    return make_record(spec, result.tree, summary)


def _search_fields(search: SearchConfig) -> dict:
    return {f: getattr(search, f) for f in search.__dataclass_fields__}


def init_worker(main_pid: int) -> None:
    """Pool initializer.

    Ctrl-C is the main process's to handle (it cancels what is queued), so a worker
    ignores SIGINT and finishes its batch instead of printing a traceback. And a worker
    exits when the main process dies: killed with SIGKILL, it cannot tell its pool, and a
    worker blocked on its task queue (whose write end it holds itself) would wait forever.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_exit_with, args=(main_pid,), daemon=True).start()


def _exit_with(pid: int) -> None:
    try:
        fd = os.pidfd_open(pid)  # readable once the process has exited (Linux >= 5.3)
    except (AttributeError, OSError):
        fd = None
    if fd is not None:
        select.select([fd], [], [])
    else:
        while _alive(pid):
            time.sleep(1.0)
    os._exit(1)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def limit_threads() -> int:
    """Limit numba to one thread in this thread; returns the previous limit."""
    previous = numba.get_num_threads()
    numba.set_num_threads(1)
    return previous


def run_batch(config: dict, specs: list[dict]) -> list[dict]:
    """Records of a batch of targets (plain dicts in and out, for any executor)."""
    cfg = BenchmarkConfig.from_dict(config)
    previous = limit_threads()
    try:
        return [run_target(cfg, TargetSpec.from_dict(s)) for s in specs]
    finally:
        numba.set_num_threads(previous)
