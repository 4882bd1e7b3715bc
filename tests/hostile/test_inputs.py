"""Hostile input to every subcommand: one `error:` line, exit 2, nothing written."""

import fcntl
import os
import pickle

import numpy as np
import pytest


def write_npz(path, positions, **extra):
    np.savez(path, positions=positions, dt=1.0, arena=np.array([8.0, 8.0]), **extra)
    return path


SECRET = "root:$6$Zq0tXw3Hsecrethash$kP9vW2:19000:0:99999:7:::"


# --------------------------------------------------------------------------- security
def pickled_npy(path):
    np.save(path, {"trajectories": np.ones((5, 3, 2)), "frames_per_second": 10.0})
    os.chmod(path, 0o600)  # the user's own file, writable by nobody else: still refused
    return path


@pytest.mark.parametrize("command", ["metrics", "extract", "render", "snapshots"])
def test_idtracker_dict_needs_the_flag_whoever_owns_it(refused, tmp_path, command):
    path = pickled_npy(tmp_path / "trajectories.npy")
    argv = {
        "metrics": ["metrics", path, "--scale", 10],
        "extract": ["extract", path, "--scale", 10],
        "render": ["render", path, "--scale", 10, "-o", tmp_path / "v.mp4"],
        "snapshots": ["snapshots", path, "A", "--scale", 10, "-o", tmp_path / "s.png"],
    }[command]
    assert "--allow-pickle" in refused(*argv, match="pickled")


def test_pickle_file_never_runs_without_the_flag(refused, tmp_path):
    marker = tmp_path / "ran"

    class Payload:
        def __reduce__(self):
            return (open, (str(marker), "w"))

    path = tmp_path / "t.pkl"
    path.write_bytes(pickle.dumps(Payload()))
    os.chmod(path, 0o600)
    refused("metrics", path, match="--allow-pickle")
    assert not marker.exists()


def test_object_array_in_npz_needs_the_flag(refused, tmp_path):
    path = write_npz(tmp_path / "o.npz", np.zeros((3, 2, 2)), extra=np.array([{}]))
    os.chmod(path, 0o600)
    refused("metrics", path, match="--allow-pickle")


@pytest.mark.parametrize(
    "content",
    [SECRET + "\n", "<root>" + SECRET + "</root>", '{"tree": "' + SECRET + '"}'],
)
def test_messages_never_echo_file_contents(refused, tmp_path, content):
    path = tmp_path / "shadow"
    path.write_text(content)
    line = refused("export", path, "--format", "json")
    assert "secrethash" not in line and "Zq0t" not in line


def test_csv_value_not_echoed(refused, tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("frame,id,x,y\n0,0,1,1\n1,0," + SECRET + ",1\n")
    assert "secrethash" not in refused("metrics", path, match="must be a number")


def test_billion_laughs_refused(refused, tmp_path):
    lol = "".join(f'<!ENTITY l{i} "{("&l" + str(i - 1) + ";") * 10}">' for i in range(1, 10))
    path = tmp_path / "bomb.xml"
    path.write_text(
        f'<?xml version="1.0"?><!DOCTYPE r [<!ENTITY l0 "lol">{lol}]>'
        '<root BTCPP_format="4"><BehaviorTree ID="M"><Sequence>'
        '<Aggregation name="&l9;"/></Sequence></BehaviorTree></root>'
    )
    refused("export", path, "--format", "json", match="xml")


def test_external_entity_refused(refused, tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text(SECRET)
    path = tmp_path / "xxe.xml"
    path.write_text(
        f'<?xml version="1.0"?><!DOCTYPE r [<!ENTITY x SYSTEM "file://{secret}">]>'
        '<root BTCPP_format="4"><BehaviorTree ID="M"><Sequence>'
        '<Aggregation name="&x;"/></Sequence></BehaviorTree></root>'
    )
    assert "secrethash" not in refused("export", path, "--format", "json", match="entity")


# --------------------------------------------------------------------------- resources
def test_zip_bomb_refused_before_decompressing(refused, tmp_path, monkeypatch):
    # 1.6 GB of zeros declared; the budget of 0.5 GB refuses it from the header alone
    path = tmp_path / "bomb.npz"
    np.savez_compressed(path, positions=np.zeros((10_000, 4, 2)), dt=1.0, arena=[8.0, 8.0])
    monkeypatch.setenv("SWARMRULES_MEMORY_GB", "0.0004")
    refused("metrics", path, match="declare")


def test_extraction_too_large_for_the_budget_refused(refused, obs, monkeypatch):
    # 5000 trees x 4 runs x 21 frames of metrics, kept twice: 60 MB over the 300 MB base
    monkeypatch.setenv("SWARMRULES_MEMORY_GB", "0.32")
    argv = ["extract", obs, "--population", 5000, "-o", obs.parent / "res"]
    line = refused(*argv, match="memory")
    assert "about 0.35 GB" in line and "0.32 GB budget" in line  # 300 MiB + 57.7 MiB


def test_benchmark_too_large_for_the_budget_refused(refused, tmp_path):
    refused("benchmark", "--ticks", 1_000_000, "-o", tmp_path / "b", match="memory")


def test_simulation_too_large_refused(refused, tmp_path):
    argv = ["simulate", "A", "--agents", 200, "--world", 100, 100, "--ticks", 1_000_000]
    refused(*argv, "-o", tmp_path / "s.npz", match="memory")


def test_metrics_of_too_many_ids_is_one_line(refused, tmp_path):
    # every other id seen in one frame only: cleaning would warn about dropping them
    rows = [f"{f},{i},1,1" for i in range(20_000) for f in (0, 1) if i % 2 or f == 0]
    path = tmp_path / "many.csv"
    path.write_text("frame,id,x,y\n" + "\n".join(rows) + "\n")
    refused("metrics", path, match="agents")


def test_deeply_nested_json_refused(refused, tmp_path):
    path = tmp_path / "deep.json"
    path.write_text("[" * 100_000 + "]" * 100_000)
    refused("export", path, "--format", "json", match="nested too deeply")


def test_deeply_nested_result_for_snapshots_refused(refused, obs, tmp_path):
    path = tmp_path / "deep.json"
    path.write_text('{"tree": ' + "[" * 100_000 + "]" * 100_000 + "}")
    refused("snapshots", obs, path, "-o", tmp_path / "s.png", match="nested too deeply")


# --------------------------------------------------------------------------- outputs
IMPOSSIBLE = ["/proc/swarmrules-x", "below/a/file"]


def impossible(tmp_path, kind):
    if kind.startswith("/proc"):
        return kind
    (tmp_path / "below").write_text("a regular file")
    return tmp_path / kind


@pytest.mark.parametrize("kind", IMPOSSIBLE)
@pytest.mark.parametrize(
    "command", ["extract", "benchmark", "discriminate", "metrics", "simulate", "export", "track"]
)
def test_impossible_output_refused_before_work(refused, obs, tmp_path, command, kind):
    out = impossible(tmp_path, kind)
    argv = {
        "extract": ["extract", obs, "-o", out],
        "benchmark": ["benchmark", "--targets", 1, "-o", out],
        "discriminate": ["discriminate", "--pairs", 1, "-o", out],
        "metrics": ["metrics", obs, "-o", out],
        "simulate": ["simulate", "A", "-o", out],
        "export": ["export", "A", "--format", "json", "-o", out],
        "track": ["track", obs, "-o", f"{out}.npz"],
    }[command]
    refused(*argv, match="cannot write" if command != "track" else "")


def test_render_into_proc_refused(refused, obs):
    refused("render", obs, "-o", "/proc/swarmrules-x.mp4", match="cannot write")


def test_snapshots_into_proc_refused(refused, obs):
    refused("snapshots", obs, "A", "-o", "/proc/swarmrules-x.png", match="cannot write")


def test_metrics_refuses_to_overwrite_its_input(refused, obs):
    refused("metrics", obs, "-o", obs, match="it is the input")


def test_export_refuses_to_overwrite_its_input(refused, tmp_path):
    path = tmp_path / "r.json"
    path.write_text('{"tree": "sequence(aggregation)", "fitness": 0.5}')
    refused("export", path, "-o", path, match="it is the input")


def test_simulate_refuses_one_file_for_trajectory_and_video(refused, tmp_path):
    refused("simulate", "A", "-o", tmp_path / "x.mp4", "--video", tmp_path / "x.mp4")


def test_simulate_refuses_the_video_calibration_as_trajectory(refused, tmp_path):
    argv = ["simulate", "A", "-o", tmp_path / "x.mp4.json", "--video", tmp_path / "x.mp4"]
    refused(*argv, match="same file")


def test_render_refuses_to_overwrite_its_input(refused, obs, tmp_path):
    fake = tmp_path / "v.mp4"
    fake.write_bytes(obs.read_bytes())
    refused("render", fake, "-o", fake)


def test_extract_refuses_an_input_it_would_replace(refused, obs, tmp_path):
    out = tmp_path / "res"
    out.mkdir()
    inside = out / "observation.npz"
    inside.write_bytes(obs.read_bytes())
    refused("extract", inside, "-o", out, match="it is the input")


@pytest.mark.parametrize(
    ("command", "name"),
    [("extract", "result.json"), ("discriminate", "discrimination.json")],
)
def test_output_file_that_is_a_folder_refused(refused, obs, tmp_path, command, name):
    out = tmp_path / "res"
    (out / name).mkdir(parents=True)
    argv = ["extract", obs] if command == "extract" else ["discriminate", "--pairs", 1]
    refused(*argv, "-o", out, match="it is a folder")


@pytest.mark.parametrize("command", ["extract", "benchmark", "discriminate"])
def test_a_second_writer_of_a_folder_is_refused(refused, obs, tmp_path, command):
    out = tmp_path / "res"
    out.mkdir()
    fd = os.open(out, os.O_RDONLY)
    fcntl.flock(fd, fcntl.LOCK_EX)  # as another run holding the folder would
    try:
        argv = {
            "extract": ["extract", obs],
            "benchmark": ["benchmark", "--targets", 1],
            "discriminate": ["discriminate", "--pairs", 1],
        }[command]
        refused(*argv, "-o", out, match="another swarmrules run")
    finally:
        os.close(fd)


def test_benchmark_bad_scheduler_leaves_no_manifest(refused, tmp_path, monkeypatch):
    monkeypatch.setenv("SWARMRULES_DASK_TIMEOUT", "1")
    refused("benchmark", "--targets", 1, "--scheduler", "tcp://127.0.0.1:1", "-o", tmp_path / "b")


def test_simulate_leaves_no_trajectory_when_the_video_fails(refused, tmp_path):
    argv = ["simulate", "A", "--ticks", 3, "-o", tmp_path / "a.npz", "--video", tmp_path / "a.mp4"]
    refused(*argv, "--px-per-m", 100000, match="px")


@pytest.mark.parametrize("codec", ["ZZZZ", "QQQQ"])
def test_unknown_codec_is_one_line_and_no_file(refused, obs, tmp_path, codec):
    refused("render", obs, "-o", tmp_path / "v.mp4", "--codec", codec, match="encoder")
    argv = ["simulate", "A", "--ticks", 3, "-o", tmp_path / "a.npz", "--video", tmp_path / "a.mp4"]
    refused(*argv, "--codec", codec, match="encoder")


# --------------------------------------------------------------------------- smaller
@pytest.mark.parametrize("times", [["nan"], ["inf"], ["-1"], ["0", "x"]])
def test_snapshots_bad_times(refused, obs, tmp_path, times):
    refused("snapshots", obs, "A", "--times", *times, "-o", tmp_path / "s.png")


@pytest.mark.parametrize("value", ["nan", "-1", "0", "inf"])
def test_metrics_bad_sensing_distance(refused, obs, value):
    refused("metrics", obs, "--sensing-distance", value)


def test_track_count_the_video_cannot_hold(refused, small_video):
    refused("track", small_video, "--count", 100000, match="count")


def test_track_count_far_above_what_is_seen(refused, small_video):
    # the count-driven segmentation finds no frame with that many agents
    refused("track", small_video, "--count", 40, match="40")


@pytest.mark.parametrize(
    "argv",
    [
        ["export", "A", "-o", "{tmp}/t.unknown"],
        ["export", "{tmp}/missing.json", "--format", "json"],
        ["render", "{obs}", "-o", "{tmp}/v.webm"],
        ["track", "{obs}"],
        ["snapshots", "{obs}", "A", "-o", "{tmp}/s.jpg"],
        ["benchmark", "--targets", "0", "-o", "{tmp}/b"],
        ["discriminate", "--pairs", "-1", "-o", "{tmp}/d"],
        ["extract", "{tmp}", "-o", "{tmp}/r"],
        ["metrics", "{tmp}/missing.npz"],
        ["simulate", "flocking", "-o", "{tmp}/s.npz"],
    ],
)
def test_every_subcommand_bad_argument(refused, obs, tmp_path, argv):
    refused(*(a.format(tmp=tmp_path, obs=obs) for a in argv))


@pytest.fixture(scope="session")
def small_video_file(tmp_path_factory):
    from swarmrules.cli.main import main

    folder = tmp_path_factory.mktemp("video")
    path = folder / "v.avi"
    argv = ["simulate", "A R", "--agents", "6", "--ticks", "3", "-o", str(folder / "v.npz")]
    assert main([*argv, "--video", str(path), "--px-per-m", "16"]) == 0
    return path


@pytest.fixture
def small_video(tmp_path, small_video_file):
    path = tmp_path / "v.avi"
    path.write_bytes(small_video_file.read_bytes())
    sidecar = small_video_file.with_name("v.avi.json")  # its calibration
    (tmp_path / sidecar.name).write_bytes(sidecar.read_bytes())
    return path
