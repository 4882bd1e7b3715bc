"""A folder that is not this benchmark's is refused with one clear line, untouched."""

import json

import pytest

from swarmrules.errors import InputError
from swarmrules.experiments.runner import run_benchmark


@pytest.fixture
def finished(tmp_path, small_config):
    out = tmp_path / "bench"
    run_benchmark(small_config(targets=3), out, workers=1)
    return out


@pytest.fixture
def refused(cli, small_cli, folder_state):
    """refused(out, *options): run the CLI on out, assert one error line, nothing changed."""

    def check(out, *extra):
        return _refused(cli, small_cli, folder_state, out, *extra)

    return check


def _refused(cli, small_cli, folder_state, out, *extra):
    before = folder_state(out)
    code, stdout, err = cli("benchmark", "--targets", 3, *small_cli, *extra, "-o", out)
    assert code == 2, (stdout, err)
    assert err.startswith("error: ") and err.count("\n") == 1, err
    assert folder_state(out) == before
    return err


def test_another_configuration_is_refused(refused, finished):
    err = refused(finished, "--protocol", "paper")
    assert "another configuration" in err and "protocol" in err


def test_corrupted_record_is_refused(refused, finished):
    path = finished / "records" / "target-00001.json"
    path.write_text(path.read_text()[:50])
    assert "target-00001.json is not a readable benchmark record" in refused(finished)


def test_tampered_record_is_refused(refused, finished):
    path = finished / "records" / "target-00002.json"
    data = json.loads(path.read_text())
    data["set_jaccard"] = 0.123
    path.write_text(json.dumps(data))
    assert "set_jaccard does not match" in refused(finished)


def test_record_of_another_benchmark_is_refused(refused, finished, tmp_path, small_config):
    other = tmp_path / "other"
    cfg = small_config(targets=3)
    run_benchmark(type(cfg)(**{**cfg.__dict__, "seed": 12}), other, workers=1)
    (finished / "records" / "target-00000.json").write_bytes(
        (other / "records" / "target-00000.json").read_bytes()
    )
    assert "record of another benchmark" in refused(finished)


@pytest.mark.parametrize("name", ["notes.txt", "records/target-00099.json", "records/x.json"])
def test_foreign_files_are_refused(refused, finished, name):
    (finished / name).write_text("{}")
    err = refused(finished)
    assert "does not write" in err or "not a target of this benchmark" in err


def test_a_folder_of_other_files_is_refused(refused, tmp_path):
    (tmp_path / "thesis.tex").write_text("precious")
    assert "does not write" in refused(tmp_path)


def test_a_corrupted_manifest_is_refused(refused, finished):
    (finished / "manifest.json").write_text("[]")
    assert "not a swarmrules benchmark manifest" in refused(finished)


def test_a_file_as_output_is_refused(tmp_path, small_config):
    path = tmp_path / "file"
    path.write_text("x")
    with pytest.raises(InputError, match="not a folder"):
        run_benchmark(small_config(targets=1), path, workers=1)
