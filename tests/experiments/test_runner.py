"""The benchmark end to end: resumable, identical on 1 or 2 workers and on Dask."""

import json
import os

import pytest

from swarmrules.experiments.records import RECORD_FIELDS
from swarmrules.experiments.runner import run_benchmark
from swarmrules.experiments.store import OUTPUTS

# worker pools and a Dask cluster: on one xdist worker with tests/hostile/test_processes.py
pytestmark = pytest.mark.xdist_group("processes")

BEFORE = os.environ.get("NUMBA_NUM_THREADS")
CONTRACT = ("targets", "exact", "high", "low", "zero", "mean_jaccard", "multiset_exact", "seconds")


@pytest.fixture(scope="module")
def reference(tmp_path_factory, small_config):
    """An uninterrupted in-process run of the small benchmark."""
    out = tmp_path_factory.mktemp("reference")
    report = run_benchmark(small_config(), out, workers=1)
    assert report.computed == 5 and report.store.complete
    return out


def test_small_benchmark_end_to_end(cli, tmp_path, small_cli):
    out = tmp_path / "bench"
    code, stdout, err = cli(
        "benchmark", "--targets", 3, *small_cli, "--workers", 1, "-o", out, "--json"
    )
    assert code == 0, err
    summary = json.loads(stdout)
    assert all(k in summary for k in CONTRACT)
    assert summary["targets"] == 3 and summary["computed"] == 3
    assert sum(summary[g] for g in ("exact", "high", "low", "zero")) == 3
    for name in OUTPUTS:
        assert (out / name).is_file(), name
    records = sorted((out / "records").iterdir())
    assert len(records) == 3
    record = json.loads(records[0].read_text())
    assert set(RECORD_FIELDS) <= set(record)
    assert len(record["history"]) == 3  # one entry per generation
    # a finished folder is summarised again without computing anything
    before = {p.name: p.read_bytes() for p in records}
    code, stdout, err = cli("benchmark", "--targets", 3, *small_cli, "-o", out)
    assert code == 0, err
    assert "0 computed now, 3 kept" in stdout and "0.868" in stdout
    assert before == {p.name: p.read_bytes() for p in sorted((out / "records").iterdir())}


def test_resume_after_interruption_gives_the_same_records(
    reference, tmp_path, small_config, read_records
):
    out = tmp_path / "resumed"
    first = run_benchmark(small_config(), out, workers=1, only=[0, 3])
    assert first.computed == 2 and not first.store.complete
    (out / "records" / ".target-00001.abcd.tmp.json").write_text("{half")  # killed mid-write
    second = run_benchmark(small_config(), out, workers=2)
    assert second.computed == 3
    assert read_records(out) == read_records(reference)
    # deleting a record recomputes exactly that target
    (out / "records" / "target-00002.json").unlink()
    assert run_benchmark(small_config(), out, workers=1).computed == 1
    assert read_records(out) == read_records(reference)


def test_one_and_two_workers_give_identical_records(
    reference, tmp_path, small_config, read_records
):
    run_benchmark(small_config(), tmp_path, workers=2, batch=1)
    assert read_records(tmp_path) == read_records(reference)


def test_dask_cluster_gives_the_local_records(reference, tmp_path, small_config, read_records):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
    ) as cluster:
        report = run_benchmark(small_config(), tmp_path, scheduler=cluster.scheduler_address)
    assert report.computed == 5
    assert read_records(tmp_path) == read_records(reference)


def test_unreachable_scheduler_is_a_clear_error(cli, tmp_path, small_cli, monkeypatch):
    monkeypatch.setattr("swarmrules.experiments.runner.CONNECT_TIMEOUT", 1.0)
    code, _, err = cli(
        "benchmark",
        "--targets",
        1,
        *small_cli,
        "--scheduler",
        "tcp://127.0.0.1:9",
        "-o",
        tmp_path / "x",
    )
    assert code == 2 and err.startswith("error: cannot reach the Dask scheduler")


def test_untouched_folder_state_helper(tmp_path, folder_state):
    (tmp_path / "a").write_text("x")
    assert folder_state(tmp_path) == {"a": b"x"}


def test_pool_workers_run_numba_on_one_thread():
    from swarmrules.experiments.runner import _local_pool

    pool = _local_pool(1)
    try:
        assert pool.submit(os.getenv, "NUMBA_NUM_THREADS").result() == "1"
    finally:
        pool.shutdown()
    assert os.environ.get("NUMBA_NUM_THREADS") == BEFORE  # the parent's is left alone


def test_from_video_tracks_a_rendered_observation(tmp_path, small_config, read_records):
    pytest.importorskip("cv2")
    cfg = small_config(targets=1)
    video = type(cfg)(**{**cfg.__dict__, "source": "video"})
    report = run_benchmark(video, tmp_path, workers=1)
    assert report.computed == 1
    (record,) = read_records(tmp_path).values()
    from swarmrules.experiments.targets import target_spec

    assert record["target"] == target_spec(cfg.seed, 0, 3).tree.text  # the same target
    assert record["evaluations"] > 0 and record["group"] in ("exact", "high", "low", "zero")


def test_missing_video_package_is_a_clear_error(tmp_path, small_config, monkeypatch):
    from swarmrules.errors import InputError
    from swarmrules.experiments import worker

    monkeypatch.setattr(worker, "video_available", lambda: "the video package is missing")
    cfg = small_config(targets=1)
    with pytest.raises(InputError, match="--from video: the video package is missing"):
        run_benchmark(type(cfg)(**{**cfg.__dict__, "source": "video"}), tmp_path / "v")
    assert not (tmp_path / "v").exists()


@pytest.mark.parametrize("command", ["benchmark", "discriminate", "snapshots"])
def test_commands_have_help(cli, command):
    code, out, _ = cli(command, "--help")
    assert code == 0 and "usage: swarmrules" in out


def test_workers_and_scheduler_exclude_each_other(cli, tmp_path):
    code, _, err = cli("benchmark", "--workers", 2, "--scheduler", "tcp://x:1", "-o", tmp_path)
    assert code == 2 and err.startswith("error: ") and "not allowed with" in err
