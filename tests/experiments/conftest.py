"""Small benchmarks: few targets, a small world and a small GA, so tests take seconds."""

import json
from pathlib import Path

import pytest

from swarmrules.config import SearchConfig, SimConfig
from swarmrules.experiments.targets import BenchmarkConfig

SMALL_SIM = SimConfig(agents=8, ticks=20)
SMALL_SEARCH = SearchConfig(population=10, generations=3)


def _small_config(targets: int = 5, **search) -> BenchmarkConfig:
    return BenchmarkConfig(
        targets=targets,
        seed=11,
        search=SearchConfig(**{**SMALL_SEARCH.__dict__, **search}),
        sim=SMALL_SIM,
    )


_SMALL_CLI = ["--agents", 8, "--ticks", 20, "--population", 10, "--generations", 3, "--seed", 11]


def _folder_state(root: Path) -> dict[str, bytes]:
    """Every file under root with its bytes: to check that nothing was touched."""
    return {
        str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()
    }


def _read_records(root: Path) -> dict[str, dict]:
    """Records of a folder less their timing fields, by file name."""
    from swarmrules.experiments.records import without_timing

    return {
        p.name: without_timing(json.loads(p.read_text()))
        for p in sorted((root / "records").glob("target-*.json"))
    }


# Test modules cannot import this file (pytest runs with --import-mode=importlib), so the
# helpers are handed out as fixtures.
@pytest.fixture(scope="session")
def small_config():
    """Factory of small BenchmarkConfigs: small_config(targets=5, **search fields)."""
    return _small_config


@pytest.fixture(scope="session")
def small_cli():
    """CLI options of the same small world and GA."""
    return list(_SMALL_CLI)


@pytest.fixture(scope="session")
def folder_state():
    return _folder_state


@pytest.fixture(scope="session")
def read_records():
    return _read_records
