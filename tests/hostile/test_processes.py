"""Hostile cases that need real processes: a FIFO, kill -9, and a real Dask cluster on
127.0.0.1 (scheduler and worker started and stopped by the tests, timeouts of seconds)."""

import json
import os
import socket
import subprocess
import sys
import threading
import time

import pytest

from swarmrules.cli.main import main

# one xdist worker runs these one after the other, with the cluster tests of
# tests/experiments/test_runner.py: ports, kills and seconds-long timeouts
pytestmark = pytest.mark.xdist_group("processes")

SMALL = ["--targets", "4", "--population", "6", "--generations", "2", "--leaves", "2"]
SMALL += ["--agents", "5", "--ticks", "15", "--batch", "1", "--workers", "1"]
DASK_TIMEOUT = "3"
# enough work (12 targets of about 0.3 s each) that a run cannot finish between its first
# record and the kill; the SMALL targets took milliseconds once numba was warm
KILLED = ["--targets", "12", "--population", "30", "--generations", "4", "--leaves", "3"]
KILLED += ["--agents", "20", "--ticks", "400", "--batch", "1", "--workers", "1"]


def one_error_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:"), err
    assert "Traceback" not in err
    return lines[0]


def test_fifo_input_to_metrics_is_refused_not_read(tmp_path, cli_subprocess):
    fifo = tmp_path / "in.npz"
    os.mkfifo(fifo)
    run = subprocess.run(
        [*cli_subprocess, "metrics", str(fifo)], capture_output=True, text=True, timeout=60
    )
    assert run.returncode == 2
    assert "not a regular file" in one_error_line(run.stderr)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.npz"]


def test_stale_temporary_record_is_removed_by_the_next_run(tmp_path):
    # what kill -9 during an atomic write leaves (the kill itself: tests/experiments)
    out = tmp_path / "b"
    assert main(["benchmark", *SMALL, "-o", str(out)]) == 0
    stale = out / "records" / ".target-00003.abcd1234.tmp.json"
    stale.write_text('{"half": ')
    (out / "records" / "target-00001.json").unlink()
    assert main(["benchmark", *SMALL, "-o", str(out)]) == 0
    assert not stale.exists()
    names = sorted(p.name for p in (out / "records").iterdir())
    assert names == [f"target-0000{i}.json" for i in range(4)]


# ------------------------------------------------------------------------ a real cluster
def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start(args: list[str]) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", *args], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )


def stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.kill()
    proc.wait(timeout=30)


@pytest.fixture
def scheduler():
    port = free_port()
    proc = start(["distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", str(port)])
    proc.args_address = f"tcp://127.0.0.1:{port}"
    deadline = time.monotonic() + 60
    while True:  # until it listens
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                break
        assert time.monotonic() < deadline and proc.poll() is None
        time.sleep(0.1)
    yield proc
    stop(proc)


def worker(address: str) -> subprocess.Popen:
    """A worker process, returned once the scheduler knows it."""
    from distributed import Client

    args = ["distributed.cli.dask_worker", address, "--nthreads", "1", "--no-nanny"]
    proc = start([*args, "--no-dashboard"])
    with Client(address, timeout=30) as client:
        client.wait_for_workers(1, timeout=60)
    return proc


def run_cli(capfd, *argv) -> tuple[int, str]:
    capfd.readouterr()
    code = main([str(a) for a in argv])
    return code, capfd.readouterr().err


def kill_after_first_record(out, proc) -> threading.Thread:
    def watch():
        deadline = time.monotonic() + 120
        while not (out / "records").is_dir() or not any((out / "records").iterdir()):
            if time.monotonic() > deadline:
                return
            time.sleep(0.05)
        proc.kill()

    thread = threading.Thread(target=watch, daemon=True)
    thread.start()
    return thread


def test_cluster_without_workers_times_out(scheduler, tmp_path, capfd, monkeypatch):
    monkeypatch.setenv("SWARMRULES_DASK_TIMEOUT", DASK_TIMEOUT)
    out = tmp_path / "b"
    start_time = time.monotonic()
    code, err = run_cli(
        capfd, "benchmark", *SMALL[:-2], "--scheduler", scheduler.args_address, "-o", out
    )
    assert time.monotonic() - start_time < 20
    assert code == 2 and "no Dask workers are connected" in one_error_line(err)
    assert not out.exists()


def run_and_kill(capfd, scheduler, out, victim: str) -> tuple[int, str]:
    """A benchmark on the cluster with one worker; the worker or the scheduler is killed
    once the first record is saved."""
    w = worker(scheduler.args_address)
    try:
        kill_after_first_record(out, w if victim == "worker" else scheduler)
        address = scheduler.args_address
        return run_cli(capfd, "benchmark", *KILLED[:-2], "--scheduler", address, "-o", out)
    finally:
        stop(w)


def test_every_worker_killed_is_an_error_and_resumable(scheduler, tmp_path, capfd, monkeypatch):
    monkeypatch.setenv("SWARMRULES_DASK_TIMEOUT", DASK_TIMEOUT)
    code, err = run_and_kill(capfd, scheduler, tmp_path / "b", "worker")
    assert code == 2 and "every Dask worker" in one_error_line(err)
    assert "distributed" not in err  # no Dask logging on stderr


def test_scheduler_killed_one_line_then_resume_equals_local(
    scheduler, tmp_path, capfd, monkeypatch
):
    monkeypatch.setenv("SWARMRULES_DASK_TIMEOUT", DASK_TIMEOUT)
    out, reference = tmp_path / "b", tmp_path / "ref"
    code, err = run_and_kill(capfd, scheduler, out, "scheduler")
    assert code == 2 and "lost the Dask scheduler" in one_error_line(err)
    saved = len(list((out / "records").iterdir()))
    assert 1 <= saved < 12
    assert main(["benchmark", *KILLED, "-o", str(out)]) == 0  # resumed, here locally
    assert main(["benchmark", *KILLED, "-o", str(reference)]) == 0
    for name in sorted(os.listdir(reference / "records")):
        mine = json.loads((out / "records" / name).read_text())
        theirs = json.loads((reference / "records" / name).read_text())
        for record in (mine, theirs):
            record.pop("seconds", None)
        assert mine == theirs


# ------------------------------------------------------------ one extraction on a cluster
EXTRACT = ["--population", "6", "--generations", "2", "--alternatives", "2"]
EXTRACT += ["--confidence-seeds", "2", "--no-report", "--no-sensing-fit", "--grammar", "paper"]


def extraction_record(folder) -> dict:
    record = json.loads((folder / "result.json").read_text())
    return {k: v for k, v in record.items() if k not in ("seconds", "timings", "input")}


def test_extraction_on_a_cluster_equals_a_local_one(scheduler, tmp_path, capfd, monkeypatch):
    monkeypatch.setenv("SWARMRULES_DASK_TIMEOUT", DASK_TIMEOUT)
    assert (
        main(
            ["simulate", "A NE R", "--agents", "10", "--ticks", "30", "-o", str(tmp_path / "o.npz")]
        )
        == 0
    )
    w = worker(scheduler.args_address)
    try:
        local, remote = tmp_path / "local", tmp_path / "remote"
        code, err = run_cli(capfd, "extract", tmp_path / "o.npz", *EXTRACT, "-o", local)
        assert code == 0, err
        code, err = run_cli(
            capfd, "extract", tmp_path / "o.npz", *EXTRACT, "-o", remote,
            "--scheduler", scheduler.args_address,
        )  # fmt: skip
        assert code == 0, err
    finally:
        stop(w)
    a, b = extraction_record(local), extraction_record(remote)
    assert a["runs"] > 10 and a["tree"]
    assert a == b  # every score, ranking, verdict and fidelity, bit for bit


def test_extraction_with_an_unreachable_scheduler_is_refused(tmp_path, capfd, monkeypatch):
    monkeypatch.setenv("SWARMRULES_DASK_TIMEOUT", DASK_TIMEOUT)
    assert (
        main(
            ["simulate", "A NE R", "--agents", "10", "--ticks", "30", "-o", str(tmp_path / "o.npz")]
        )
        == 0
    )
    out = tmp_path / "r"
    address = f"tcp://127.0.0.1:{free_port()}"
    code, err = run_cli(
        capfd, "extract", tmp_path / "o.npz", *EXTRACT, "-o", out, "--scheduler", address
    )
    assert code == 2 and "cannot reach the Dask scheduler" in one_error_line(err)
    assert not (out / "result.json").exists()


def test_extraction_on_a_cluster_without_workers_is_refused(
    scheduler, tmp_path, capfd, monkeypatch
):
    monkeypatch.setenv("SWARMRULES_DASK_TIMEOUT", DASK_TIMEOUT)
    assert (
        main(
            ["simulate", "A NE R", "--agents", "10", "--ticks", "30", "-o", str(tmp_path / "o.npz")]
        )
        == 0
    )
    code, err = run_cli(
        capfd, "extract", tmp_path / "o.npz", *EXTRACT, "--scheduler", scheduler.args_address
    )
    assert code == 2 and "no Dask workers are connected" in one_error_line(err)


def test_extraction_whose_workers_all_vanish_is_one_error_line(
    scheduler, tmp_path, capfd, monkeypatch
):
    """The only worker is killed after the first batch is sent (the second batch then
    waits for workers that never come): one `error:` line within the Dask timeout, no
    result written, and the same command then runs (here without --scheduler)."""
    from swarmrules.search import cluster

    monkeypatch.setenv("SWARMRULES_DASK_TIMEOUT", DASK_TIMEOUT)
    obs, out = tmp_path / "o.npz", tmp_path / "r"
    assert main(["simulate", "A NE R", "--agents", "10", "--ticks", "30", "-o", str(obs)]) == 0
    w = worker(scheduler.args_address)
    pieces, calls = cluster._pieces, []

    def kill_on_second_batch(runs, threads):
        calls.append(runs)
        if len(calls) == 2:
            w.kill()
            w.wait()
        return pieces(runs, threads)

    monkeypatch.setattr(cluster, "_pieces", kill_on_second_batch)
    try:
        start_time = time.monotonic()
        address = scheduler.args_address
        code, err = run_cli(capfd, "extract", obs, *EXTRACT, "-o", out, "--scheduler", address)
        assert time.monotonic() - start_time < 60
    finally:
        stop(w)
    assert code == 2 and "every Dask worker" in one_error_line(err)
    assert len(calls) == 2 and not (out / "result.json").exists()
    assert main(["extract", str(obs), *EXTRACT, "-o", str(out)]) == 0
