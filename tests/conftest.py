"""Fixtures shared by every test folder."""

import pytest

from swarmrules.cli.main import main


@pytest.fixture
def cli(capsys):
    """Run the CLI in-process: (exit status, stdout, stderr)."""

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
