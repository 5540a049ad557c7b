"""A sweep's results folder: a header naming the format and the sweep's settings, one file per episode.

    FOLDER/sweep.json          {"format": "deepvoi-sweep", "format_version": 1, "settings": {...}}
    FOLDER/episodes/KEY.npz    one finished episode: its job, its result (JSON values and arrays)

An episode file is written through a temporary name once the episode is finished, so it is whole or
absent; its zip members carry CRC-32 checksums, and its record names the sweep (a digest of the
header) and the job, so a corrupted file, a file of another sweep or of another job is refused in
one line (ResultsError) instead of being mixed in.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from world.files import NPZ_READ_ERRORS, exists, write_atomic, write_json_atomic

FORMAT = "deepvoi-sweep"
FORMAT_VERSION = 1
HEADER = "sweep.json"
EPISODES = "episodes"


class ResultsError(Exception):
    """A results folder that cannot be used: reported in one line, exit status 2."""


def _plain(value: Any) -> Any:
    """JSON's view of a value (numpy scalars as Python numbers, tuples as lists)."""
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"{type(value).__name__} is not a JSON value")


def to_json(value: Any) -> str:
    return json.dumps(value, sort_keys=True, default=_plain)


def job_record(job: Any) -> dict:
    """A job (a frozen dataclass) as JSON values, with its type's name."""
    if not dataclasses.is_dataclass(job) or isinstance(job, type):
        raise TypeError(f"a sweep job must be a dataclass instance, got {type(job).__name__}")
    return {"type": type(job).__qualname__, "fields": json.loads(to_json(dataclasses.asdict(job)))}


def job_key(job: Any) -> str:
    """The name of a job's episode file: a digest of the job, the same in every process."""
    return hashlib.sha256(to_json(job_record(job)).encode()).hexdigest()[:24]


def split(result: dict) -> tuple[dict, dict[str, np.ndarray]]:
    """A result's JSON part and its array part (arrays only at the top level)."""
    if not isinstance(result, dict):
        raise TypeError(f"an episode result must be a dict, got {type(result).__name__}")
    arrays = {k: v for k, v in result.items() if isinstance(v, np.ndarray)}
    plain = json.loads(to_json({k: v for k, v in result.items() if k not in arrays}))
    return plain, arrays


def normalised(result: dict) -> dict:
    """The result as it reads back from its file (JSON values round-tripped, arrays as they are), so a
    resumed sweep returns exactly what a fresh one does."""
    plain, arrays = split(result)
    return {k: arrays.get(k, plain.get(k)) for k in result}


class ResultsFolder:
    """The results of one sweep (its `settings`, JSON values) in `folder`: created when absent (its
    parent must exist), checked against the header when present."""

    def __init__(self, folder: Path, settings: dict) -> None:
        self.folder = folder
        self.episodes = folder / EPISODES
        self.settings = settings = json.loads(to_json(settings))
        self.header = {"format": FORMAT, "format_version": FORMAT_VERSION, "settings": settings}
        self.sweep_id = hashlib.sha256(to_json(self.header).encode()).hexdigest()[:24]
        parent = folder.parent if str(folder.parent) else Path(".")
        if not parent.is_dir():
            raise ResultsError(f"results folder {folder}: its parent folder {parent} does not exist")
        if exists(folder) and not folder.is_dir():
            raise ResultsError(f"results folder {folder} is a file, not a folder")
        if (folder / HEADER).exists():
            self._check_header(folder / HEADER)
        elif folder.is_dir() and any(
            p.name != EPISODES or not p.is_dir() or any(p.iterdir()) for p in folder.iterdir()
        ):
            raise ResultsError(f"{folder} is not an empty folder nor a sweep's results folder")
        try:
            self.episodes.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryFile(dir=self.episodes):
                pass
        except OSError as err:
            raise ResultsError(f"results folder {folder} is not writable: {err.strerror or err}") from None
        for stale in self.episodes.glob(".*.npz.*"):  # temporary files of a killed run
            stale.unlink(missing_ok=True)
        if not (folder / HEADER).exists():
            write_json_atomic(folder / HEADER, self.header)

    def _check_header(self, path: Path) -> None:
        try:
            found = json.loads(path.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError):
            raise ResultsError(f"{path} is corrupted (not JSON); remove the folder or use another") from None
        if not isinstance(found, dict) or found.get("format") != FORMAT:
            raise ResultsError(f"{path} is not a {FORMAT} file")
        if found.get("format_version") != FORMAT_VERSION:
            raise ResultsError(
                f"{path} is sweep format version {found.get('format_version')}; this program reads "
                f"version {FORMAT_VERSION}: use another folder"
            )
        if found.get("settings") != self.settings:
            other = found.get("settings")
            theirs: dict = other if isinstance(other, dict) else {}
            mine = self.settings
            differ = sorted(k for k in {*theirs, *mine} if theirs.get(k) != mine.get(k))
            raise ResultsError(
                f"{self.folder} holds a sweep with other settings (differing: {', '.join(differ)}); "
                "use another folder"
            )

    def path(self, job: Any) -> Path:
        return self.episodes / f"{job_key(job)}.npz"

    def load(self, job: Any) -> dict | None:
        """The finished result of `job`, or None when it has not run; ResultsError for a bad file."""
        path = self.path(job)
        if not path.exists():
            return None
        try:
            with np.load(path, allow_pickle=False) as data:
                record = json.loads(str(data["record"]))
                arrays = {k[2:]: data[k] for k in data.files if k.startswith("a_")}
        except NPZ_READ_ERRORS:  # json.JSONDecodeError is a ValueError
            raise ResultsError(
                f"episode file {path} is corrupted; remove it to run that episode again"
            ) from None
        if not isinstance(record, dict) or record.get("format") != FORMAT:
            raise ResultsError(f"episode file {path} is not a {FORMAT} episode file")
        if record.get("sweep") != self.sweep_id or record.get("job") != job_record(job):
            raise ResultsError(f"episode file {path} belongs to another sweep or job; use another folder")
        plain, keys = record.get("result"), record.get("keys")
        if (
            not isinstance(plain, dict)
            or not isinstance(keys, list)
            or not all(isinstance(k, str) and (k in arrays or k in plain) for k in keys)
        ):
            raise ResultsError(
                f"episode file {path} does not hold a whole result; remove it to run that episode again"
            )
        return {k: arrays[k] if k in arrays else plain[k] for k in keys}

    def save(self, job: Any, result: dict) -> None:
        """Write the finished episode's file (whole or not at all)."""
        plain, arrays = split(result)
        record = {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "sweep": self.sweep_id,
            "job": job_record(job),
            "keys": list(result),
            "result": plain,
        }
        members: dict[str, Any] = {"record": np.array(to_json(record))}
        members.update({f"a_{k}": v for k, v in arrays.items()})
        write_atomic(self.path(job), lambda f: np.savez(f, **members))
