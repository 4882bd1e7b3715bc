"""All-or-nothing writes (SPEC §8)."""

import os
import stat

import pytest

from swarmrules.errors import InputError
from swarmrules.observation import atomic_path, atomic_write


def test_atomic_write_binary_and_text(tmp_path):
    b = atomic_write(tmp_path / "b.bin", lambda fh: fh.write(b"\x00\x01"))
    assert b.read_bytes() == b"\x00\x01"
    t = atomic_write(tmp_path / "t.txt", lambda fh: fh.write("héllo\n"), text=True)
    assert t.read_text(encoding="utf-8") == "héllo\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.bin", "t.txt"]


def test_atomic_write_failure_leaves_nothing(tmp_path):
    def fail(fh):
        fh.write("half a file")
        raise ValueError("stop")

    with pytest.raises(ValueError, match="stop"):
        atomic_write(tmp_path / "x.txt", fail, text=True)
    assert list(tmp_path.iterdir()) == []


def test_atomic_write_replaces_whole_and_keeps_mode(tmp_path):
    path = tmp_path / "x.txt"
    path.write_text("old")
    os.chmod(path, 0o640)
    atomic_write(path, lambda fh: fh.write("new"), text=True)
    assert path.read_text() == "new"
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o640


def test_atomic_path_keeps_suffix_and_replaces_on_success(tmp_path):
    target = tmp_path / "video.mp4"
    with atomic_path(target) as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".mp4" and tmp != target
        tmp.write_bytes(b"data")
        assert not target.exists()
    assert target.read_bytes() == b"data"
    assert [p.name for p in tmp_path.iterdir()] == ["video.mp4"]


def test_atomic_path_failure_removes_temporary(tmp_path):
    target = tmp_path / "video.mp4"
    with pytest.raises(KeyboardInterrupt), atomic_path(target) as tmp:
        tmp.write_bytes(b"partial")
        raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


def test_atomic_destination_errors(tmp_path):
    with pytest.raises(InputError, match="folder .* does not exist"):
        atomic_write(tmp_path / "missing" / "x", lambda fh: None)
    with pytest.raises(InputError, match="it is a folder"):
        atomic_write(tmp_path, lambda fh: None)
    f = tmp_path / "file"
    f.write_text("")
    with pytest.raises(InputError, match="is not a folder"):
        atomic_write(f / "x", lambda fh: None)
