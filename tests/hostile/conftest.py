"""The hostile-input contract, checked the same way for every case.

``refused(argv, status=2)`` runs the CLI in-process (capfd: what the process writes on
file descriptor 2 too, e.g. OpenCV's own lines) and asserts the exit status, exactly
one stderr line and that it starts with ``error:``, no traceback, and that no file under
the test's folder was created, changed or removed (hashes before and after).
"""

import hashlib
import os
import sys
from pathlib import Path

import pytest

from swarmrules.cli.main import main


def folder_hashes(root: Path) -> dict[str, str]:
    """Every entry under root (hidden ones too): relative path -> content hash or 'dir'."""
    out = {}
    for folder, dirs, files in os.walk(root):
        for d in dirs:
            out[os.path.relpath(os.path.join(folder, d), root)] = "dir"
        for f in files:
            path = os.path.join(folder, f)
            if os.path.islink(path) or not os.path.isfile(path):
                out[os.path.relpath(path, root)] = "special"
                continue
            with open(path, "rb") as fh:
                out[os.path.relpath(path, root)] = hashlib.sha256(fh.read()).hexdigest()
    return out


def assert_contract(code, err, status, before, after, match=""):
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == status, err
    assert len(lines) == 1, err
    assert lines[0].startswith("error:"), err
    assert "Traceback" not in err
    assert match.lower() in lines[0].lower(), err
    assert after == before, f"files changed: {set(after.items()) ^ set(before.items())}"


@pytest.fixture
def refused(tmp_path, capfd):
    """Run argv in-process and check the contract; returns the error line."""

    def run(*argv, status=2, match="", root=None):
        root = Path(root or tmp_path)
        capfd.readouterr()
        before = folder_hashes(root)
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exc:
            code = exc.code
        _, err = capfd.readouterr()
        assert_contract(code, err, status, before, folder_hashes(root), match)
        return err.strip()

    return run


@pytest.fixture(scope="session")
def obs_file(tmp_path_factory):
    """A small valid observation (8 agents, 20 ticks), outside every test's folder."""
    path = tmp_path_factory.mktemp("obs") / "obs.npz"
    assert main(["simulate", "A NE R", "--agents", "8", "--ticks", "20", "-o", str(path)]) == 0
    return path


@pytest.fixture
def obs(tmp_path, obs_file):
    """A copy of the observation inside the test's folder (so it is hashed too)."""
    path = tmp_path / "obs.npz"
    path.write_bytes(obs_file.read_bytes())
    return path


@pytest.fixture
def cli_subprocess():
    """argv for the CLI in a fresh interpreter (for FIFOs, kills and signals)."""
    return [
        sys.executable,
        "-c",
        "import sys; from swarmrules.cli.main import main; sys.exit(main(sys.argv[1:]))",
    ]
