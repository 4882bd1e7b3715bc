import py_trees
import pytest

from swarmrules.cli.main import main


@pytest.fixture(autouse=True)
def clean_blackboard():
    """py_trees keeps one global blackboard: start and end every test with it empty."""
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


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
