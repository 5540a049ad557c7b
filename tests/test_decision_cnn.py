"""The deep estimator of decision VOI: its labels are the decision VOI where the cop stood and at the
places drawn for it, its input carries the cop's reach, it trains end to end, and the schedulers
refuse each other's networks in one line."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import torch

from planning.errors import ModelError
from planning.learned.data import DatasetError, load_dataset
from planning.learned.encoding import input_images
from planning.learned.model import CNNVOI, load_checkpoint, save_checkpoint
from planning.learned.network import NetConfig, VOINet
from planning.learned.training import Trainer, TrainSettings
from planning.questions.interface import SchedulerInputs
from planning.registry import make_scheduler
from planning.voi.tour import SearchTour, tour_values
from sim.dataset import main as dataset_main
from sim.environments.episode import Episode
from sim.environments.scenarios import SCENARIOS
from sim.environments.settings import EpisodeSettings

ARGS = ["--episodes", "2", "--steps", "10", "--depth", "1", "--seed", "5000", "--workers", "1"]
ARGS += ["--labels", "decision", "--cop-samples", "1", "--schedulers", "none,uncertain"]


@pytest.fixture(scope="module")
def env() -> Episode:
    with Episode("fleming", EpisodeSettings(steps=10, scheduler="none")) as e:
        yield e


@pytest.fixture(scope="module")
def decision_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("decision") / "decision.npz"
    assert dataset_main([*ARGS, "--out", str(out), "--quiet"]) == 0
    return out


@pytest.mark.slow
def test_tour_values_at_a_place_are_those_of_the_cop_standing_there(env: Episode) -> None:
    env.reset(3)
    belief = env.belief.p
    here = SearchTour(env.search_context)
    place = (12.0, 4.0)
    standing = dataclasses.replace(env.search_context, cop_pose=lambda: (*place, 0.0))
    there = SearchTour(standing)
    given = tour_values(belief, env.queries.p_yes, here, place)
    assert np.array_equal(given, tour_values(belief, env.queries.p_yes, there))
    assert not np.allclose(given, tour_values(belief, env.queries.p_yes, here))  # the place matters


@pytest.mark.slow
def test_decision_labels_are_the_decision_voi_where_the_cop_stood_and_at_the_drawn_places(
    decision_file: Path, env: Episode
) -> None:
    data = load_dataset(decision_file)
    assert data.metadata["labels"] == "decision" and data.metadata["cop_samples"] == 1
    assert data.pose_sample.tolist() == [0, 1] * (len(data) // 2)  # one drawn place per belief
    assert data.step.tolist() == [0, 0, 5, 5, 0, 0, 5, 5]
    tour = SearchTour(env.search_context)
    chooser = env.search_context.chooser
    for i in range(len(data)):
        xy = (float(data.cop_xy[i, 0]), float(data.cop_xy[i, 1]))
        reach = chooser.reach(xy)
        assert np.allclose(data.cop_maps[i], reach, atol=1e-3)
        assert reach[env.grid.cell_of(np.asarray(xy))] > 0.0  # a reachable goal cell
        expected = np.maximum(tour_values(data.beliefs[i].astype(np.float64), env.queries.p_yes, tour, xy), 0)
        assert np.allclose(data.voi_decision[i], expected, rtol=1e-3, atol=1e-4)  # s; float32 beliefs
    start = env.task.cop_start
    assert np.allclose(data.cop_xy[0], start[:2], atol=0.05)  # step 0: the cop at its start
    assert np.array_equal(data.beliefs[0], data.beliefs[1])  # a drawn place repeats the belief


@pytest.mark.parametrize(
    ("args", "message"),
    [(["--cop-samples", "2"], "--cop-samples goes with --labels decision"),
     (["--labels", "decision", "--cop-samples", "-1"], "--cop-samples must be between 0 and 64"),
     (["--labels", "costs"], "invalid choice")],
    ids=["samples-without-labels", "negative-samples", "unknown-labels"],
)  # fmt: skip
def test_decision_label_options_are_checked_up_front(
    args: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "x.npz"
    assert dataset_main(["--episodes", "1", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and not out.exists()


@pytest.mark.slow
def test_a_partial_set_of_decision_arrays_is_refused(decision_file: Path) -> None:
    data = load_dataset(decision_file)
    with pytest.raises(DatasetError, match="decision labels need all of"):
        dataclasses.replace(data, cop_xy=None)


def test_the_cop_map_is_a_second_channel_that_changes_the_scores() -> None:
    config = NetConfig("policy", (72, 136), 16, 1, cop_map=True, labels="decision")
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(0)
        net = VOINet(config).eval()
    belief = np.full((1, 72, 136), 1.0 / (72 * 136))
    near, far = np.zeros((1, 72, 136)), np.zeros((1, 72, 136))
    near[0, 10:20, 10:20], far[0, 50:60, 100:120] = 1.0, 1.0
    a, b = (torch.from_numpy(input_images(belief, "log", m)) for m in (near, far))
    assert a.shape == (1, 2, 72, 136) and torch.equal(a[:, 1], torch.from_numpy(near.astype(np.float32)))
    with torch.inference_mode():
        assert not torch.allclose(net(a), net(b))
        with pytest.raises(ValueError, match="takes 2 input channel"):
            net(a[:, 0])
    with pytest.raises(ValueError, match="needs the cop map"):
        NetConfig("policy", (72, 136), 16, 1, labels="decision")
    with pytest.raises(ValueError, match="belief-only formulation"):
        NetConfig("reward", (72, 136), 16, 1, cop_map=True, labels="decision")


@pytest.mark.slow
def test_a_decision_network_trains_and_drives_the_cnn_decision_scheduler(
    decision_file: Path, env: Episode, tmp_path: Path
) -> None:
    data = load_dataset(decision_file)
    settings = TrainSettings(
        formulation="policy", labels="decision", encoding="log", max_epochs=2, validation=0.5, test=0.0
    )
    trainer = Trainer(data, settings)
    assert trainer.images.shape == (len(data), 2, 72, 136)
    summary = trainer.fit()
    assert summary["epochs_run"] >= 1 and np.isfinite(summary["mean_loss"])
    model = trainer.model(summary, str(decision_file))
    path = tmp_path / "decision.pt"
    with path.open("wb") as f:
        save_checkpoint(f, model)
    loaded = load_checkpoint(path)
    assert loaded.config.cop_map and loaded.config.labels == "decision"
    inputs = SchedulerInputs(
        queries=env.queries, depth=3, scene="fleming", model=str(path), search=env.search_context
    )
    scheduler = make_scheduler("cnn-decision", inputs)
    env.reset(0)
    decision = scheduler.select(env.belief.p)
    assert decision is not None and 0 <= decision.index < len(env.queries) == 68  # the default set
    reach = env.search_context.chooser.reach(env.search_context.cop_pose()[:2])
    expected = CNNVOI(loaded).scores(env.belief.p, reach)  # the cop's reach where it stands now
    assert np.array_equal(decision.scores, expected)
    expected_index = int(np.argmax(expected))
    assert decision.index == expected_index
    with pytest.raises(ModelError, match="trained on decision VOI: it is the cnn-decision"):
        make_scheduler("cnn", inputs)
    entropy = SCENARIOS["fleming"].model_for(1)
    with pytest.raises(ModelError, match="trained on entropy VOI: it is the cnn scheduler's"):
        make_scheduler("cnn-decision", dataclasses.replace(inputs, model=str(entropy)))
    with pytest.raises(ValueError, match="needs a search scenario with a cop"):
        make_scheduler("cnn-decision", dataclasses.replace(inputs, search=None))


@pytest.mark.slow
def test_entropy_training_refuses_decision_options(decision_file: Path) -> None:
    with pytest.raises(ValueError, match="belief-only formulation"):
        TrainSettings(formulation="reward", labels="decision")
    data = load_dataset(decision_file)
    plain = dataclasses.replace(data, voi_decision=None, cop_maps=None, cop_xy=None, pose_sample=None)
    with pytest.raises(ValueError, match="no decision labels"):
        Trainer(plain, TrainSettings(formulation="policy", labels="decision", validation=0.5, test=0.0))
