"""`python -m sim.train` on broken datasets and nonsense sizes: one line and exit 2, no traceback."""

from __future__ import annotations

import io
import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from planning.learned.data import FORMAT, FORMAT_VERSION, DatasetError, VOIDataset, load_dataset
from sim.train import main

SHAPE = (6, 8)


def metadata(**changes: object) -> dict:
    base = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "scene": "fleming",
        "grid_shape": list(SHAPE),
        "questions": ["q0", "q1", "q2"],
        "depth": 1,
        "question_period": 5,
        "schedulers": ["exact"],
        "seeds": [1000, 1001],
    }
    return {**base, **changes}


def write(path: Path, meta: object, n: int = 4, shape: tuple[int, int] = SHAPE, **arrays: np.ndarray) -> Path:
    """A dataset file written as sim.dataset writes one, with any metadata and arrays."""
    rng = np.random.default_rng(0)
    beliefs = rng.random((n, *shape)).astype(np.float32)
    content = {
        "beliefs": beliefs / beliefs.sum(axis=(1, 2), keepdims=True),
        "voi_myopic": rng.random((n, 3)),
        "voi_deep": rng.random((n, 3)),
        "episode": np.arange(n, dtype=np.int32) % 2,
        "step": np.zeros(n, dtype=np.int32),
        "scheduler": np.zeros(n, dtype=np.int8),
        **arrays,
    }
    buffer = io.BytesIO()
    np.savez_compressed(buffer, metadata=np.array(json.dumps(meta)), **content)
    path.write_bytes(buffer.getvalue())
    return path


CASES: dict[str, tuple[Callable[[Path], Path], str]] = {
    "empty": (lambda p: write(p, metadata(), n=0), "holds no beliefs"),
    "metadata-a-list": (lambda p: write(p, [1, 2, 3]), "metadata must be a JSON object"),
    "no-depth": (lambda p: write(p, {k: v for k, v in metadata().items() if k != "depth"}), "lacks depth"),
    "depth-a-word": (lambda p: write(p, metadata(depth="deep")), "depth must be a positive whole number"),
    "episode-out-of-range": (
        lambda p: write(p, metadata(), episode=np.array([0, 1, 2, 7], dtype=np.int32)),
        "episode indices must lie in [0, 2)",
    ),
    "scheduler-out-of-range": (
        lambda p: write(p, metadata(), scheduler=np.array([0, 0, 3, 0], dtype=np.int8)),
        "scheduler indices must lie in [0, 1)",
    ),
    "nan-labels": (
        lambda p: write(p, metadata(), voi_deep=np.full((4, 3), np.nan)),
        "voi_deep hold values that are not finite",
    ),
}


@pytest.mark.parametrize("case", sorted(CASES), ids=str)
def test_a_broken_dataset_is_refused_when_read(case: str, tmp_path: Path) -> None:
    make, expected = CASES[case]
    path = make(tmp_path / f"{case}.npz")
    with pytest.raises(DatasetError, match=expected.replace("[", r"\[").replace(")", r"\)")):
        load_dataset(path)


def test_a_sound_dataset_still_reads(tmp_path: Path) -> None:
    data = load_dataset(write(tmp_path / "sound.npz", metadata()))
    assert isinstance(data, VOIDataset) and len(data) == 4 and data.depth == 1


@pytest.mark.parametrize(
    "case, extra, expected",
    [
        ("nan-labels", [], "not finite"),
        ("empty", [], "holds no beliefs"),
        ("sound", ["--hidden", "100000000"], "hidden size must be at most 4096"),
    ],
    ids=["nan-labels", "empty", "huge-hidden-layer"],
)
def test_train_refuses_in_one_line(
    case: str, extra: list[str], expected: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sound = case == "sound"
    path = write(tmp_path / "sound.npz", metadata()) if sound else CASES[case][0](tmp_path / "d.npz")
    out = tmp_path / "model.pt"
    assert main(["--data", str(path), "--out", str(out), "--quiet", *extra]) == 2
    _, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("python -m sim.train: error: ")
    assert expected in lines[0]
    assert not out.exists()


def test_init_starts_from_the_checkpoints_weights_and_a_foreign_one_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`--init`: the network starts from the checkpoint's weights (not seeded random ones), the new
    checkpoint names it, and one of another shape or question list is one line and exit 2."""
    import torch

    from planning.learned.model import load_checkpoint
    from planning.learned.training import Trainer, TrainSettings

    grid = (24, 32)  # big enough for the network's filters
    data = write(tmp_path / "sound.npz", metadata(grid_shape=list(grid)), n=8, shape=grid)
    first = tmp_path / "first.pt"
    assert main(["--data", str(data), "--out", str(first), "--quiet", "--epochs", "1", "--hidden", "8"]) == 0
    model = load_checkpoint(first)
    settings = TrainSettings(formulation="regression", hidden=8, seed=5)
    started = Trainer(load_dataset(data), settings, model).net.state_dict()
    fresh = Trainer(load_dataset(data), settings).net.state_dict()
    for name, value in model.net.state_dict().items():
        assert torch.equal(started[name], value)
    assert any(not torch.equal(fresh[n], v) for n, v in model.net.state_dict().items())
    tuned = tmp_path / "tuned.pt"
    argv = ["--data", str(data), "--quiet", "--epochs", "1", "--hidden", "8", "--init", str(first)]
    assert main([*argv, "--out", str(tuned)]) == 0
    assert load_checkpoint(tuned).metadata["init"] == str(first)
    capsys.readouterr()
    other = write(
        tmp_path / "other.npz", metadata(grid_shape=list(grid), questions=["a", "b", "c"]), n=8, shape=grid
    )
    cases = [
        ([*argv[:-4], "--hidden", "16", "--init", str(first)], str(data), "its hidden is 8, not 16"),
        (argv, str(other), "another question list"),
        ([*argv[:-1], str(tmp_path / "missing.pt")], str(data), "does not exist"),
    ]
    for args, path, expected in cases:
        out = tmp_path / "refused.pt"
        assert main([*args[:1], path, *args[2:], "--out", str(out)]) == 2
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and expected in lines[0], lines
        assert not out.exists()
