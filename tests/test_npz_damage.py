"""A compressed archive whose deflate stream is damaged raises zlib's own error, and only when the member
is read: every reader of an .npz file says so in one line (the fuzzer found sim.train's traceback)."""

from __future__ import annotations

import shutil
import zlib
from pathlib import Path

import numpy as np
import pytest

from benchmarks.fuzz import FuzzCase, run_case
from planning.learned.data import DatasetError, load_dataset
from planning.planners.amdp import PolicyError, load_policy
from sim.environments.scenarios import MODELS


def zlib_damaged(path: Path) -> None:
    """Flip one byte of `path` (a compressed .npz) where reading its members then raises zlib.error."""
    whole = path.read_bytes()
    for offset in range(len(whole) // 4, len(whole)):
        damaged = bytearray(whole)
        damaged[offset] ^= 0xFF
        path.write_bytes(bytes(damaged))
        try:
            with np.load(path, allow_pickle=False) as data:
                for name in data.files:
                    data[name]
        except zlib.error:
            return
        except Exception:  # another kind of damage: try the next byte
            continue
    raise AssertionError(f"no single byte of {path} gives a zlib error")


def test_a_dataset_with_a_damaged_stream_is_one_line(tmp_path: Path) -> None:
    from benchmarks.fuzz import write_tiny_dataset

    path = tmp_path / "data.npz"
    write_tiny_dataset(path)
    load_dataset(path)  # whole, it reads
    zlib_damaged(path)
    with pytest.raises(DatasetError, match=f"cannot read dataset file {path}: Error -3"):
        load_dataset(path)


def test_a_policy_with_a_damaged_stream_is_one_line(tmp_path: Path) -> None:
    path = tmp_path / "policy.npz"
    shutil.copy(MODELS / "gridworld_amdp.npz", path)
    zlib_damaged(path)
    with pytest.raises(PolicyError, match=f"cannot read AMDP policy file {path}: Error -3"):
        load_policy(path, 1, 1)


@pytest.mark.parametrize("seed", [226, 701, 817])
def test_the_fuzz_cases_that_found_it_are_one_line_now(seed: int) -> None:
    case = run_case(FuzzCase(seed))  # sim.train on a flipped dataset whose stream zlib refuses
    assert case["status"] == 2 and not case["traceback"] and case["lines"] == 1, case
    assert "cannot read dataset file" in case["first_line"]
