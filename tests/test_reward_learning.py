"""Reward learning as the paper's Fleming network: its input image built by hand, its class edges and
two-hot targets against hand-computed cases, validation and test splits that count each distinct
belief once, and `python -m sim.train` training it end to end on a tiny dataset."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from planning.learned.data import FORMAT, FORMAT_VERSION, VOIDataset, load_dataset
from planning.learned.encoding import N_CLASSES, belief_images, quantile_edges, question_images, two_hot
from planning.learned.model import CNNVOI, load_checkpoint
from planning.learned.network import NetConfig, VOINet
from planning.learned.scoreboard import belief_key
from planning.learned.training import Trainer, TrainSettings
from sim.dataset import main as make_dataset
from sim.train import main as train_main


@pytest.fixture(scope="module")
def data_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("reward") / "voi.npz"
    args = [
        "--episodes",
        "3",
        "--steps",
        "20",
        "--depth",
        "1",
        "--seed",
        "5000",
        "--schedulers",
        "exact,random",
        "--questions",
        "paper",
    ]
    assert make_dataset([*args, "--workers", "1", "--out", str(out), "--quiet"]) == 0
    return out


def _hand_image(belief: np.ndarray, lit: range) -> np.ndarray:
    """The paper's 90 x 136 input, cell by cell: the belief over its maximum (rows 0-71), 10 rows of
    zeros, then 8 rows with the question's node (the columns `lit`) at 1."""
    image = np.zeros((90, 136), dtype=np.float32)
    top = max(float(v) for v in belief.ravel())
    for r in range(72):
        for c in range(136):
            image[r, c] = belief[r, c] / top
    for r in range(82, 90):
        for c in lit:
            image[r, c] = 1.0
    return image


# the node of question q is the 6 columns from round((q + 0.5) * 136 / 16 - 3): worked out by hand
NODES = {0: range(1, 7), 5: range(44, 50), 15: range(129, 135)}


def test_the_reward_input_is_the_belief_over_padding_over_the_action_map() -> None:
    rng = np.random.default_rng(11)
    belief = rng.random((72, 136)) ** 8
    belief /= belief.sum()
    images = question_images(belief[None], 16)[0]
    torch.manual_seed(0)
    net = VOINet(NetConfig("reward", (72, 136), 16, depth=1, hidden=8)).eval()
    with torch.no_grad():
        # what training and the scheduler compute: the belief image alone, the action part inside the net
        outputs = net(torch.from_numpy(belief_images(belief[None])))[0]
        for q, lit in NODES.items():
            hand = _hand_image(belief, lit)
            assert np.allclose(images[q], hand, rtol=1e-6, atol=0.0)
            plain = net.forward_images(torch.from_numpy(hand)[None, None])[0]
            assert torch.allclose(outputs[q], plain, rtol=1e-5, atol=1e-6)
        # the action map matters: another question's node gives that question's output, not q's
        assert not torch.allclose(outputs[0], outputs[15], rtol=1e-3, atol=1e-4)


def test_two_hot_targets_and_quantile_edges_against_hand_cases() -> None:
    edges = np.array([0.0, 1.0, 2.0, 4.0])  # centres 0.5, 1.5, 3.0
    targets = two_hot(np.array([0.1, 1.0, 2.25, 3.0, 9.0]), edges)
    expected = [[1, 0, 0], [0.5, 0.5, 0], [0, 0.5, 0.5], [0, 0, 1], [0, 0, 1]]
    assert np.allclose(targets, expected)
    centres = np.array([0.5, 1.5, 3.0])
    assert np.allclose(targets[1:4] @ centres, [1.0, 2.25, 3.0])  # the target's mean is the VOI
    values = np.arange(1.0, 9.0)  # 1 .. 8, numpy's linear quantiles at 1/4, 1/2, 3/4
    assert np.allclose(quantile_edges(values, 4), [0.0, 2.75, 4.5, 6.25, 8.0])
    equal = quantile_edges(np.array([0.0] * 90 + [0.5] * 10))  # ties: still increasing, 62 classes
    assert len(equal) == N_CLASSES + 1 and np.all(np.diff(equal) > 0) and equal[-1] == pytest.approx(0.5)
    with pytest.raises(ValueError, match="positive"):
        quantile_edges(np.zeros(5))


def _shared_prior_dataset(episodes: int = 6, per_episode: int = 4) -> VOIDataset:
    """Every episode starts from the same prior, then beliefs of its own."""
    rng = np.random.default_rng(3)
    shape = (24, 24)
    prior = rng.random(shape)
    beliefs = []
    for _ in range(episodes):
        beliefs += [prior] + [rng.random(shape) for _ in range(per_episode - 1)]
    b = np.asarray(beliefs, dtype=np.float32)
    n = len(b)
    metadata = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "scene": "test",
        "grid_shape": list(shape),
        "questions": ["q0", "q1", "q2"],
        "depth": 1,
        "question_period": 5,
        "schedulers": ["exact"],
        "seeds": [5000, 5000 + episodes - 1],
    }
    return VOIDataset(
        beliefs=b / b.sum(axis=(1, 2), keepdims=True),
        voi_myopic=rng.random((n, 3)),
        voi_deep=rng.random((n, 3)),
        episode=np.repeat(np.arange(episodes, dtype=np.int32), per_episode),
        step=np.tile(np.arange(per_episode, dtype=np.int32) * 5, episodes),
        scheduler=np.zeros(n, dtype=np.int8),
        metadata=metadata,
    )


@pytest.mark.slow
def test_validation_and_test_count_the_shared_prior_once() -> None:
    data = _shared_prior_dataset()
    trainer = Trainer(data, TrainSettings(formulation="reward", validation=0.34, test=0.34, hidden=4))
    prior = belief_key(data.beliefs[0])
    for idx in (trainer.val_idx, trainer.test_idx):
        keys = [belief_key(data.beliefs[i]) for i in idx]
        assert len(set(np.unique(data.episode[idx]))) == 2  # two whole episodes each
        assert len(keys) == len(set(keys)) == 1 + 2 * 3  # the prior once, then 3 beliefs per episode
        assert keys.count(prior) == 1
    assert (data.step[trainer.train_idx] == 0).sum() == 2  # training keeps every belief


@pytest.mark.slow
@pytest.mark.parametrize(
    "options",
    [[], ["--class-edges", "quantile", "--reward-loss", "two-hot", "--rank-weight", "0.5"]],
    ids=["paper", "quantile-two-hot-rank"],
)
def test_reward_learning_trains_end_to_end(data_file: Path, tmp_path: Path, options: list[str]) -> None:
    out = tmp_path / "reward.pt"
    args = ["--data", str(data_file), "--formulation", "reward", "--depth", "1", "--epochs", "3"]
    args += ["--hidden", "16", "--validation", "0.34", "--patience", "3", "--out", str(out), "--quiet"]
    assert train_main([*args, *options]) == 0
    model = load_checkpoint(out)
    assert model.config.formulation == "reward" and model.config.depth == 1
    history = model.metadata["history"]
    assert len(history) == 3 and history[-1]["train_loss"] < history[0]["train_loss"]
    data = load_dataset(data_file)
    trainer = Trainer(data, TrainSettings(**model.metadata["settings"]))
    if "quantile" in options:  # the edges are the training episodes' label quantiles, kept in the checkpoint
        assert model.config.class_edges is not None
        assert np.allclose(model.config.class_edges, quantile_edges(trainer.labels[trainer.train_idx]))
    else:
        assert model.config.class_edges is None
    edges = model.config.edges()
    voi = CNNVOI(model).scores(data.beliefs[:4])  # estimated VOI in nats, inside the classes' range
    assert voi.shape == (4, 16) and np.all(voi > 0.0) and np.all(voi < edges[-1])
    json.dumps(model.metadata)  # plain data


def test_class_edges_that_do_not_make_62_increasing_classes_are_refused() -> None:
    with pytest.raises(ValueError, match="class edges"):
        NetConfig("reward", (72, 136), 16, depth=1, class_edges=(0.0, 1.0, 0.5))
    with pytest.raises(ValueError, match="quantile"):
        TrainSettings(formulation="reward", class_edges="quantile", voi_top=0.2)


def test_the_results_tables_of_the_comparison_match_their_json() -> None:
    """docs/RESULTS.md's comparison table is the block made from fleming_reward.json (its shipped-network
    and baseline rows included)."""
    from benchmarks.documents.registry import BLOCKS

    root = Path(__file__).resolve().parent.parent
    (block,) = [b for b in BLOCKS if b.marker == "table:fleming-reward"]
    made = block.render(lambda source: json.loads((root / source).read_text()))
    text = (root / block.document).read_text()
    assert made in text
    assert "| the shipped `fleming_depth1.pt` |" in made and "| baseline: most-mass |" in made
