"""The shipped networks against exact VOI on held-out beliefs (`tests/data/science_*.npz`, made by
`python -m tests.data.make_science_set` from evaluation seeds the networks never saw): each network
reaches its documented figure within a margin, the cheap baselines do not, and a copy of the network
with its weights shuffled fails the same check. `python -m pytest -m science` runs these alone."""

from __future__ import annotations

import json
import operator
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np
import pytest
import torch

from planning.learned.model import CNNVOI, TrainedModel, load_checkpoint
from planning.learned.scoreboard import BASELINES, choice_quality, constant_scores, most_often_best
from planning.questions.baselines import most_mass_scores, uncertain_scores
from sim.environments.scenarios import scenario
from sim.environments.settings import EpisodeSettings
from sim.sweeps.runner import episode
from tests.data.make_science_set import SETS, belief_of, path_of

pytestmark = pytest.mark.science

ROOT = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class Check:
    """A network passes when `figure` on the set is no worse than its documented value (read from
    `source` at `key`) by more than `margin`."""

    figure: str  # a key of planning.learned.scoreboard.choice_quality
    source: str  # a JSON file of docs/, relative to the repository
    key: tuple[str, ...]
    margin: float
    higher_is_better: bool

    def documented(self) -> float:
        value = json.loads((ROOT / self.source).read_text())
        for k in self.key:
            value = value[k]
        return float(value)

    def threshold(self) -> float:
        return self.documented() - self.margin if self.higher_is_better else self.documented() + self.margin

    def passes(self, value: float) -> bool:
        better: Callable[[float, float], bool] = operator.ge if self.higher_is_better else operator.le
        return better(value, self.threshold())


D1, D3 = "docs/benchmarks/evaluate_depth1.json", "docs/benchmarks/evaluate_depth3.json"
GRIDWORLD = "docs/gridworld/results.json"
E1, E2 = "docs/benchmarks/evaluate68_depth1.json", "docs/benchmarks/evaluate68_depth2.json"  # the 68
CHECKS = {
    "fleming_depth1": (
        Check("top1_agreement", D1, ("top1_agreement",), 0.1, True),
        Check("normalised_regret", D1, ("normalised_regret",), 0.03, False),
    ),
    "fleming_depth3": (Check("normalised_regret", D3, ("normalised_regret",), 0.03, False),),
    "gridworld_depth4": (Check("top1_agreement", GRIDWORLD, ("policy_accuracy",), 0.1, True),),
    "fleming68_depth1": (
        Check("top1_agreement", E1, ("top1_agreement",), 0.1, True),
        Check("normalised_regret", E1, ("normalised_regret",), 0.03, False),
    ),
    "fleming68_depth2": (Check("normalised_regret", E2, ("normalised_regret",), 0.03, False),),
}


@dataclass(frozen=True)
class ScienceSet:
    beliefs: np.ndarray  # (N, rows, cols), normalised
    voi: np.ndarray  # (N, n) exact VOI at the set's depth
    scene: str
    depth: int


@cache
def science_set(name: str) -> ScienceSet:
    with np.load(path_of(name), allow_pickle=False) as data:
        metadata = json.loads(str(data["metadata"]))
        return ScienceSet(belief_of(data["log_beliefs"]), data["voi"], metadata["scene"], metadata["depth"])


@cache
def shipped(name: str) -> TrainedModel:
    spec = SETS[name]
    return load_checkpoint(scenario(spec.scene).model_for(spec.depth, spec.questions))


def network_quality(model: TrainedModel, data: ScienceSet) -> dict:
    return choice_quality(CNNVOI(model).scores(data.beliefs), data.voi)


@cache
def baseline_quality(name: str) -> dict[str, dict]:
    """Each baseline's choice figures on the set (`constant`: the question most often best on the set
    itself, so no fixed question does better on it)."""
    data = science_set(name)
    spec = SETS[name]
    queries = episode(
        EpisodeSettings(steps=1, scheduler="none", questions=spec.questions), data.scene
    ).queries
    scores = {
        "constant": constant_scores(*data.voi.shape, most_often_best(data.voi)),
        "most-mass": np.stack([most_mass_scores(b, queries) for b in data.beliefs]),
        "uncertain": np.stack([uncertain_scores(b, queries) for b in data.beliefs]),
    }
    assert tuple(scores) == BASELINES
    return {k: choice_quality(s, data.voi) for k, s in scores.items()}


def meets(name: str, quality: dict) -> bool:
    return all(check.passes(quality[check.figure]) for check in CHECKS[name])


def shuffled(model: TrainedModel, seed: int = 0) -> TrainedModel:
    """A copy of the network with the entries of every weight tensor permuted (seeded)."""
    rng = np.random.default_rng(seed)
    copy = load_checkpoint(model.metadata["path"])
    with torch.no_grad():
        for p in copy.net.parameters():
            flat = p.detach().flatten()
            p.copy_(flat[torch.from_numpy(rng.permutation(flat.numel()))].view_as(p))
    return copy


NAMES = sorted(CHECKS)


@pytest.mark.parametrize("name", NAMES)
def test_the_set_is_held_out_small_and_labelled(name: str) -> None:
    data = science_set(name)
    with np.load(path_of(name), allow_pickle=False) as f:
        seeds = f["seed"]
    assert seeds.max() < 1000  # the networks were trained on seeds from 1000 up
    assert not set(shipped(name).metadata["training_seeds"]).intersection(seeds.tolist())
    assert np.allclose(data.beliefs.sum(axis=(1, 2)), 1.0) and data.voi.shape[0] == len(data.beliefs)
    assert sum(path_of(n).stat().st_size for n in NAMES) < 2 * 2**20


@pytest.mark.parametrize("name", NAMES)
def test_the_shipped_network_reaches_its_documented_figure(name: str) -> None:
    quality = network_quality(shipped(name), science_set(name))
    for check in CHECKS[name]:
        assert check.passes(quality[check.figure]), (check.figure, quality[check.figure], check.threshold())


@pytest.mark.parametrize("name", NAMES)
def test_the_baselines_fall_short_of_the_same_check(name: str) -> None:
    for baseline, quality in baseline_quality(name).items():
        assert not meets(name, quality), (baseline, quality)


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_a_network_with_shuffled_weights_fails_the_same_check(name: str) -> None:
    model = shipped(name)
    assert meets(name, network_quality(model, science_set(name)))
    for seed in range(3):
        assert not meets(name, network_quality(shuffled(model, seed), science_set(name))), seed
