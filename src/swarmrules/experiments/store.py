"""The benchmark folder: a manifest, one record file per target, and the outputs.

Layout of DIR::

    manifest.json            the configuration (BenchmarkConfig.to_dict) and versions
    records/target-00007.json   one record per finished target, written atomically
    summary.json, records.csv   the summary and a table of the records
    *.png                       the figures (``OUTPUTS``)

Opening a folder checks everything before anything is written: a manifest of another
configuration, an unreadable or inconsistent record, or any file the benchmark does not
write is an ``InputError`` naming it, and the folder is left untouched. Left-over
temporary files of an interrupted atomic write (``.name.XXXX.tmp.json``) are ignored by
the checks and removed by the next run that writes the folder (``prepare``).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

from swarmrules import __version__
from swarmrules.errors import InputError
from swarmrules.experiments.records import check_record
from swarmrules.experiments.targets import BenchmarkConfig, TargetSpec, target_specs
from swarmrules.observation import atomic_write

__all__ = ["ResultStore", "MANIFEST_FORMAT", "OUTPUTS", "OUTPUT_FILES", "record_name"]

MANIFEST_FORMAT = "swarmrules-benchmark-1"
MANIFEST = "manifest.json"
RECORDS = "records"
OUTPUTS = (
    "summary.json",
    "records.csv",
    "jaccard_histogram.png",
    "learning_curves.png",
    "confusion_matrix.png",
    "action_recovery.png",
)
OUTPUT_FILES = (MANIFEST, *OUTPUTS)  # the files a run writes at the folder's top
_RECORD_NAME = re.compile(r"^target-(\d{5,})\.json$")
_TEMPORARY = re.compile(r"^\..+\.tmp(\.[A-Za-z0-9]+)?$")  # atomic_path's temporary names


def record_name(index: int) -> str:
    return f"target-{index:05d}.json"


def _read_json(path: Path, what: str) -> object:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"{path} is not a readable {what}: {exc}") from None
    except RecursionError:  # json recurses once per level of nesting
        raise InputError(f"{path} is not a readable {what}: nested too deeply") from None


def _foreign(names: list[str], folder: Path) -> InputError:
    shown = ", ".join(sorted(names)[:5]) + (", ..." if len(names) > 5 else "")
    return InputError(
        f"{folder} holds files a swarmrules benchmark does not write ({shown}); "
        "use a new or empty folder, or remove them"
    )


def _write_json(path: Path, data: object) -> None:
    text = json.dumps(data, indent=1) + "\n"
    atomic_write(path, lambda f: f.write(text.encode()))


@dataclass
class ResultStore:
    """An opened, checked benchmark folder. ``records`` maps index -> record."""

    root: Path
    config: BenchmarkConfig
    specs: list[TargetSpec]
    records: dict[int, dict]
    exists: bool  # the folder already held this benchmark's manifest

    @classmethod
    def open(cls, root: str | Path, config: BenchmarkConfig, *, strict: bool = True) -> ResultStore:
        """Check ``root`` against ``config`` and read its records; writes nothing.

        strict=False skips comparing the manifest with ``config`` (records are still
        checked against their targets): for reading a folder, not for adding to it."""
        root = Path(root)
        if root.exists() and not root.is_dir():
            raise InputError(f"output {root} exists and is not a folder")
        specs = target_specs(config)
        exists = root.is_dir() and (root / MANIFEST).exists()
        if root.is_dir():
            _check_names(root, exists)
        if exists and strict:
            _check_manifest(root / MANIFEST, config)
        records = _read_records(root / RECORDS, specs) if exists else {}
        return cls(root, config, specs, records, exists)

    @classmethod
    def load(cls, root: str | Path) -> ResultStore:
        """Open an existing benchmark folder, read-only, with its manifest's configuration
        (fields a newer version added take their defaults)."""
        path = Path(root) / MANIFEST
        if not path.is_file():
            raise InputError(f"{root} is not a benchmark folder (no {MANIFEST})")
        data = _read_json(path, "benchmark manifest")
        if not isinstance(data, dict) or data.get("format") != MANIFEST_FORMAT:
            raise InputError(f"{path} is not a swarmrules benchmark manifest")
        return cls.open(root, BenchmarkConfig.from_dict(data.get("config", {})), strict=False)

    @property
    def pending(self) -> list[TargetSpec]:
        """Targets without a record, in index order."""
        return [s for s in self.specs if s.index not in self.records]

    @property
    def complete(self) -> bool:
        return not self.pending

    def sorted_records(self) -> list[dict]:
        return [self.records[i] for i in sorted(self.records)]

    def prepare(self) -> None:
        """Create the folder and its manifest (the first write of a run), and remove the
        temporary files an interrupted run left (kill -9 during an atomic write). Call it
        holding the folder's lock: another run's temporary files would be in use."""
        (self.root / RECORDS).mkdir(parents=True, exist_ok=True)
        for folder in (self.root, self.root / RECORDS):
            for path in folder.iterdir():
                if _TEMPORARY.match(path.name) and path.is_file():
                    path.unlink(missing_ok=True)
        if not self.exists:
            manifest = {
                "format": MANIFEST_FORMAT,
                "config": self.config.to_dict(),
                "versions": {"swarmrules": __version__},
            }
            _write_json(self.root / MANIFEST, manifest)
            self.exists = True

    def add(self, record: dict) -> None:
        """Write one record atomically (whole or not at all) and keep it."""
        index = record["index"]
        _write_json(self.root / RECORDS / record_name(index), record)
        self.records[index] = record

    def write_output(self, name: str, data: object) -> Path:
        """Write an output file (``OUTPUTS``): JSON for a dict/list, else text."""
        if name not in OUTPUTS:
            raise ValueError(f"{name} is not a benchmark output")
        path = self.root / name
        if isinstance(data, dict | list):
            _write_json(path, data)
        else:
            atomic_write(path, lambda f: f.write(str(data).encode()))
        return path


def _check_names(root: Path, has_manifest: bool) -> None:
    """Every entry of root (and of root/records) is one the benchmark writes."""
    allowed = {MANIFEST, RECORDS, *OUTPUTS}
    names = [p.name for p in root.iterdir() if not _TEMPORARY.match(p.name)]
    foreign = [n for n in names if n not in allowed]
    if names and not has_manifest:
        # a folder with files but no manifest is not ours, whatever the names
        foreign = names
    if foreign:
        raise _foreign(foreign, root)
    records = root / RECORDS
    if records.exists():
        if not records.is_dir():
            raise _foreign([RECORDS], root)
        bad = [
            p.name
            for p in records.iterdir()
            if not (_TEMPORARY.match(p.name) or (_RECORD_NAME.match(p.name) and p.is_file()))
        ]
        if bad:
            raise _foreign(bad, records)


def _check_manifest(path: Path, config: BenchmarkConfig) -> None:
    data = _read_json(path, "benchmark manifest")
    if not isinstance(data, dict) or data.get("format") != MANIFEST_FORMAT:
        raise InputError(f"{path} is not a swarmrules benchmark manifest")
    theirs, mine = data.get("config"), config.to_dict()
    if theirs != mine:
        diff = _differences(theirs if isinstance(theirs, dict) else {}, mine)
        raise InputError(
            f"{path.parent} holds a benchmark with another configuration ({diff}); "
            "use another folder, or repeat the options it was run with"
        )


def _differences(theirs: dict, mine: dict, prefix: str = "") -> str:
    """'key: folder X, asked Y' for the first few keys that differ."""
    out = []
    for key in sorted(set(theirs) | set(mine)):
        a, b = theirs.get(key), mine.get(key)
        if isinstance(a, dict) and isinstance(b, dict):
            inner = _differences(a, b, f"{prefix}{key}.")
            out += [inner] if inner else []
        elif a != b:
            out.append(f"{prefix}{key}: folder {a!r}, asked {b!r}")
    return "; ".join(out[:4])


def _read_records(folder: Path, specs: list[TargetSpec]) -> dict[int, dict]:
    records = {}
    if not folder.is_dir():
        return records
    for path in sorted(folder.iterdir()):
        match = _RECORD_NAME.match(path.name)
        if not match:
            continue  # a temporary file (the others were refused by _check_names)
        index = int(match.group(1))
        if index >= len(specs) or path.name != record_name(index):
            raise InputError(
                f"{path} is not a target of this benchmark ({len(specs)} targets); remove it"
            )
        data = _read_json(path, "benchmark record")
        records[index] = check_record(data, specs[index], str(path))
    return records
