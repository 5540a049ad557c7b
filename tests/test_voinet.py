"""The deep VOI estimator: the paper's encoding, the shared computation against the plain network,
training that learns and reproduces, checkpoints that round-trip or fail in one line, and the cnn
scheduler in the closed loop."""

from __future__ import annotations

import math
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import torch

from planning.errors import ModelError
from planning.learned.data import DatasetError, combine, load_dataset
from planning.learned.encoding import (
    ACTION_ROWS,
    N_CLASSES,
    PADDING_ROWS,
    action_maps,
    belief_images,
    question_images,
    voi_bin_edges,
    voi_classes,
)
from planning.learned.model import CNNVOI, TrainedModel, load_checkpoint, save_checkpoint
from planning.learned.network import NetConfig, VOINet
from planning.learned.scoreboard import choice_quality
from planning.learned.training import Trainer, TrainSettings
from sim.dataset import main as make_dataset
from sim.environments.episode import Episode
from sim.environments.scenarios import SCENARIOS
from sim.environments.settings import EpisodeSettings
from sim.evaluate import main as evaluate_main
from sim.run import main as run_main

ROOT = Path(__file__).resolve().parent.parent
RNG = np.random.default_rng(7)


def _beliefs(n: int, shape: tuple[int, int] = (72, 136)) -> np.ndarray:
    b = RNG.random((n, *shape)) ** 8  # peaked, as beliefs are
    return b / b.sum(axis=(1, 2), keepdims=True)


@pytest.fixture(scope="module")
def data_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("cnn") / "voi.npz"
    args = [
        "--episodes",
        "4",
        "--steps",
        "30",
        "--depth",
        "1",
        "--schedulers",
        "exact,random",
        "--workers",
        "1",
        "--questions",
        "paper",
    ]
    assert make_dataset([*args, "--out", str(out), "--quiet"]) == 0
    return out


@pytest.fixture(scope="module")
def trained(data_file: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[Trainer, Path]:
    trainer = Trainer(
        load_dataset(data_file), TrainSettings(formulation="regression", max_epochs=4, hidden=16)
    )
    summary = trainer.fit()
    path = tmp_path_factory.mktemp("ckpt") / "model.pt"
    with path.open("wb") as f:
        save_checkpoint(f, trainer.model(summary, str(data_file)))
    return trainer, path


def test_the_encoding_is_the_papers() -> None:
    beliefs = _beliefs(2)
    images = question_images(beliefs, 16)
    assert images.shape == (2, 16, 72 + PADDING_ROWS + ACTION_ROWS, 136) == (2, 16, 90, 136)
    assert np.allclose(images[:, :, :72].max(axis=(2, 3)), 1.0)  # the belief scaled to its maximum
    assert np.allclose(images[:, 3, :72], beliefs / beliefs.max(axis=(1, 2), keepdims=True))
    assert not images[:, :, 72:82].any()  # the padding
    density = belief_images(beliefs, "density")  # probability per cell relative to the uniform belief
    assert np.allclose(density.mean(axis=(1, 2)), 1.0) and np.allclose(density[1], beliefs[1] * 72 * 136)
    maps = action_maps(16, 136)
    for q in range(16):
        lit = np.flatnonzero(maps[q].all(axis=0))
        assert maps[q].sum() == 8 * len(lit) and len(lit) == 6  # whole columns of the 8 rows
        assert abs(lit.mean() + 0.5 - (q + 0.5) * 136 / 16) <= 0.5  # equally spaced node centres
        assert np.array_equal(images[0, q, 82:], maps[q])
    assert (maps.sum(axis=0) <= 1).all()  # nodes do not overlap


def test_bin_edges_and_classes() -> None:
    edges = voi_bin_edges(1)
    assert len(edges) == N_CLASSES + 1 and edges[0] == 0.0 and math.isclose(edges[-1], math.log(2))
    assert math.isclose(edges[1], math.log(2) / N_CLASSES**2)
    classes = voi_classes(np.array([0.0, edges[1] * 0.99, edges[1], edges[30] + 1e-9, math.log(2), 5.0]), 1)
    assert classes.tolist() == [0, 0, 1, 30, N_CLASSES - 1, N_CLASSES - 1]


@pytest.mark.parametrize("formulation", ["reward", "regression"])
@pytest.mark.parametrize(("shape", "n"), [((72, 136), 16), ((30, 50), 5)])
def test_the_shared_belief_computation_is_the_network_on_each_image(
    formulation: str, shape: tuple[int, int], n: int
) -> None:
    torch.manual_seed(3)
    net = VOINet(NetConfig(formulation, shape, n, depth=2, hidden=12)).eval()
    beliefs = _beliefs(3, shape)
    images = torch.from_numpy(question_images(beliefs, n)).flatten(0, 1).unsqueeze(1)
    with torch.no_grad():
        plain = net.forward_images(images).view(3, n, -1)
        shared = net(torch.from_numpy(belief_images(beliefs)))
        some = net(torch.from_numpy(belief_images(beliefs)), torch.tensor([[n - 1], [0], [2]]))
    assert torch.allclose(shared, plain, atol=1e-6, rtol=1e-5)
    assert torch.allclose(some[:, 0], plain[[0, 1, 2], [n - 1, 0, 2]], atol=1e-6, rtol=1e-5)


def test_choice_quality_against_a_hand_computed_case() -> None:
    exact = np.array(
        [[0.1, 0.3, 0.3, 0.0], [0.2, 0.1, 0.05, 0.0], [0.0, 0.0, 0.0, 0.0], [0.4, 0.1, 0.2, 0.3]]
    )
    scores = np.array(
        [[0.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.5, 0.9], [1.0, 0.0, 0.0, 0.0], [0.0, 3.0, 2.0, 1.0]]
    )
    q = choice_quality(scores, exact)
    # row 0: a tied best; row 1: picks 0.1 of 0.2, the best is 4th in the ranking; row 2: nothing to
    # gain (agrees, no regret counted); row 3: picks 0.1 of 0.4, the best is 4th
    assert q["decisions"] == 4
    assert q["top1_agreement"] == 0.5 and q["top3_agreement"] == 0.5 and q["within_1pct"] == 0.5
    assert math.isclose(q["regret"], (0.0 + 0.5 + 0.75) / 3)
    # normalised by each belief's spread (best - worst): row 1 (0.2 - 0.1) / 0.2, row 3 (0.4 - 0.1) / 0.3;
    # row 2 has no spread and is left out
    assert math.isclose(q["normalised_regret"], (0.0 + 0.5 + 1.0) / 3)


@pytest.mark.slow
def test_training_lowers_the_loss_and_reproduces(data_file: Path, trained: tuple[Trainer, Path]) -> None:
    trainer, _ = trained
    losses = [h["train_loss"] for h in trainer.history]
    assert losses[-1] < 0.5 * losses[0]
    again = Trainer(load_dataset(data_file), TrainSettings(formulation="regression", max_epochs=4, hidden=16))
    again.fit()
    assert [h["train_loss"] for h in again.history] == losses
    for name, value in trainer.net.state_dict().items():
        assert torch.equal(value, again.net.state_dict()[name]), name
    assert set(trainer.model({}, "x").metadata["training_seeds"]).isdisjoint(range(1000))


@pytest.mark.parametrize("formulation", ["reward", "policy"])
def test_the_other_formulations_train(data_file: Path, formulation: str) -> None:
    trainer = Trainer(
        load_dataset(data_file), TrainSettings(formulation=formulation, max_epochs=3, hidden=16)
    )
    trainer.fit()
    losses = [h["train_loss"] for h in trainer.history]
    assert losses[-1] < losses[0]
    scores = trainer.scores(trainer.val_idx)
    assert scores.shape == (len(trainer.val_idx), 16) and np.isfinite(scores).all()


def test_a_checkpoint_round_trip_gives_identical_outputs(trained: tuple[Trainer, Path]) -> None:
    trainer, path = trained
    model = load_checkpoint(path)
    beliefs = trainer.dataset.beliefs[:5]
    original = CNNVOI(TrainedModel(trainer.net, {})).scores(beliefs)
    assert np.array_equal(CNNVOI(model).scores(beliefs), original)
    assert np.allclose(original, trainer.scores(np.arange(5)), rtol=1e-4, atol=1e-6)  # other thread count
    m = model.metadata
    assert m["scene"] == "fleming" and len(m["questions"]) == 16 and model.config.depth == 1
    with Episode("fleming", EpisodeSettings(steps=1, scheduler="none", questions="paper")) as env:
        model.check_fits("fleming", env.grid.shape, env.queries.texts, 1)
        with pytest.raises(ModelError, match="depth 1, not 3"):
            model.check_fits("fleming", env.grid.shape, env.queries.texts, 3)
        with pytest.raises(ModelError, match="another question list"):
            model.check_fits("fleming", env.grid.shape, env.queries.texts[::-1], 1)


def _one_line_exit_2(
    main: Callable[[list[str]], int], argv: list[str], capsys: pytest.CaptureFixture[str]
) -> str:
    """A command run in this process (the shipped models and motion models stay loaded): exit status 2
    and one line on stderr."""
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1, err
    return err


@pytest.mark.slow
def test_a_mismatched_or_corrupted_checkpoint_is_one_line_and_exit_2(
    trained: tuple[Trainer, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _, path = trained
    args = ["--steps", "2", "--scheduler", "cnn", "--horizon", "3", "--model", str(path)]
    err = _one_line_exit_2(run_main, args, capsys)
    assert "depth 1, not 3" in err
    broken = tmp_path / "broken.pt"
    broken.write_bytes(path.read_bytes()[: len(path.read_bytes()) // 2])
    assert "cannot read model file" in _one_line_exit_2(
        evaluate_main, ["--horizon", "1", "--model", str(broken)], capsys
    )
    noise = tmp_path / "noise.pt"
    noise.write_bytes(np.random.default_rng(1).bytes(4096))
    cnn = ["--scheduler", "cnn", "--horizon", "1"]
    assert "model file" in _one_line_exit_2(run_main, [*cnn, "--model", str(noise)], capsys)
    pickled = tmp_path / "object.pt"
    torch.save({"format": "deepvoi-cnn", "thing": Path("x")}, pickled)
    assert "weights-only" in _one_line_exit_2(run_main, [*cnn, "--model", str(pickled)], capsys)
    missing = [*cnn, "--model", str(tmp_path / "none.pt")]
    assert "does not exist" in _one_line_exit_2(run_main, missing, capsys)
    wrong = ["--scheduler", "exact", "--model", str(path)]
    assert "--scheduler cnn" in _one_line_exit_2(run_main, wrong, capsys)
    # the same through a real process: the command's exit status and its one line
    done = subprocess.run(
        [sys.executable, "-m", "sim.run", "--scheduler", "cnn", "--model", str(noise), "--horizon", "1"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1 and "Traceback" not in done.stderr


def test_the_cnn_scheduler_drives_a_short_episode(trained: tuple[Trainer, Path]) -> None:
    _, path = trained
    settings = EpisodeSettings(steps=12, scheduler="cnn", voi_depth=1, model=str(path))
    with Episode("fleming", settings) as env:
        result = env.run(3)
        again = env.run(3)
    assert (
        result.scheduler == "cnn"
        and [q.step for q in result.questions] == [0, 5, 10][: len(result.questions)]
    )
    assert len(result.questions) >= 2 and all(math.isfinite(q.voi) and q.voi > 0 for q in result.questions)
    assert result.metrics()["questions"] == again.metrics()["questions"]


def test_dataset_files_combine_only_when_they_fit(data_file: Path, tmp_path: Path) -> None:
    other = tmp_path / "other.npz"
    args = ["--episodes", "1", "--steps", "10", "--depth", "1", "--schedulers", "none", "--seed", "2000"]
    args += ["--questions", "paper"]
    assert make_dataset([*args, "--workers", "1", "--out", str(other), "--quiet"]) == 0
    a, b = load_dataset(data_file), load_dataset(other)
    both = combine([a, b], [str(data_file), str(other)])
    assert len(both) == len(a) + len(b) and both.episode_seeds() == [1000, 1001, 1002, 1003, 2000]
    assert [both.metadata["schedulers"][i] for i in both.scheduler[-len(b) :]] == ["none"] * len(b)
    assert [both.metadata["schedulers"][i] for i in both.scheduler[: len(a)]] == [
        a.metadata["schedulers"][i] for i in a.scheduler
    ]
    with pytest.raises(DatasetError, match="share episode seeds"):
        combine([a, a], ["x", "y"])
    deeper = tmp_path / "deeper.npz"
    args = ["--episodes", "1", "--steps", "10", "--depth", "2", "--schedulers", "none", "--seed", "3000"]
    args += ["--questions", "paper"]
    assert make_dataset([*args, "--workers", "1", "--out", str(deeper), "--quiet"]) == 0
    with pytest.raises(DatasetError, match="depth differ"):
        combine([a, load_dataset(deeper)], ["x", "y"])


@pytest.mark.parametrize(("questions", "depth"), [("paper", 1), ("paper", 3), ("testbed", 1), ("testbed", 2)])
def test_the_shipped_models_fit_their_scene(questions: str, depth: int) -> None:
    """Their file, scene, grid, questions and seeds; how well they choose is tests/test_science.py's
    (on held-out beliefs, and failing for shuffled weights)."""
    path = SCENARIOS["fleming"].model_for(depth, questions)
    assert path.stat().st_size < 5 * 2**20
    model = load_checkpoint(path)
    with Episode("fleming", EpisodeSettings(steps=1, scheduler="none", questions=questions)) as env:
        model.check_fits("fleming", env.grid.shape, env.queries.texts, depth)
    assert set(model.metadata["training_seeds"] + model.metadata["validation_seeds"]).isdisjoint(range(1000))
