"""The deep estimator of decision VOI: networks trained on a decision-labelled dataset, chosen on
validation, scored on the held-out test episodes beside the cheap baselines.

`python -m benchmarks decision_cnn --data FILE.npz --json` (a dataset of `python -m sim.dataset
--labels decision`). Every run is a belief-only network with the cop's reach as a second input
channel; the one with the fewest seconds lost on the validation episodes (where the cop stood) is
kept as `build/decision_cnn/chosen.pt`, the file `assets/models/fleming_decision.pt` is a copy of.
The figures count the rows where the cop stood (pose sample 0), each distinct belief once:
`seconds_lost` is the mean of the best question's decision VOI minus the pick's, in seconds.
`--quick` makes a tiny dataset and trains one epoch of each run: a smoke test of the study.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from world.cli import UsageError

if TYPE_CHECKING:
    from planning.learned.data import VOIDataset
    from planning.learned.model import TrainedModel
    from planning.learned.training import Trainer

ROOT = Path(__file__).resolve().parent.parent
STUDY = ROOT / "build" / "decision_cnn"
# name -> (formulation, label temperature in units of DECISION_SCALE_S, encoding)
RUNS = {
    "policy log": ("policy", 0.0, "log"),
    "policy log soft": ("policy", 0.05, "log"),
    "vector log": ("vector", 0.0, "log"),
}
MAX_EPOCHS, PATIENCE = 20, 4
QUALITY = ("top1_agreement", "top3_agreement", "mean_loss", "regret", "normalised_regret")


def _quality(scores: np.ndarray, labels: np.ndarray) -> dict[str, float]:
    from planning.learned.scoreboard import choice_quality

    q = choice_quality(scores, labels)
    return {("seconds_lost" if k == "mean_loss" else k): float(q[k]) for k in QUALITY} | {
        "decisions": int(q["decisions"])
    }


def _where_the_cop_stood(data: VOIDataset, idx: np.ndarray) -> np.ndarray:
    """The rows of `idx` where the cop stood in the episode, each distinct belief once."""
    from planning.learned.scoreboard import belief_key, first_of_each

    assert data.pose_sample is not None
    idx = idx[data.pose_sample[idx] == 0]
    keys = [belief_key(data.beliefs[i]) for i in idx]
    return idx[first_of_each(keys)]


def _quick_data() -> Path:
    from sim.dataset import main as dataset_main

    out = STUDY / "quick.npz"
    STUDY.mkdir(parents=True, exist_ok=True)
    args = ["--episodes", "4", "--steps", "10", "--depth", "1", "--seed", "5000", "--workers", "1"]
    args += [
        "--labels",
        "decision",
        "--cop-samples",
        "1",
        "--schedulers",
        "none,uncertain",
        "--questions",
        "paper",
    ]
    if dataset_main([*args, "--out", str(out), "--quiet"]) != 0:
        raise RuntimeError("the quick dataset could not be made")
    return out


def _train_runs(dataset: VOIDataset, quick: bool) -> tuple[dict[str, dict], dict[str, tuple[Trainer, dict]]]:
    """Every run of RUNS trained on the dataset: its figures on the validation episodes, and its trainer
    with the summary of its fit."""
    from planning.learned.training import Trainer, TrainSettings

    runs: dict[str, dict] = {}
    trainers: dict[str, tuple[Trainer, dict]] = {}
    for name, (formulation, temperature, encoding) in RUNS.items():
        settings = TrainSettings(
            formulation=formulation,
            labels="decision",
            encoding=encoding,
            label_temperature=temperature,
            max_epochs=1 if quick else MAX_EPOCHS,
            patience=PATIENCE,
            validation=0.15 if not quick else 0.25,
            test=0.15 if not quick else 0.25,
        )
        trainer = Trainer(dataset, settings)
        summary = trainer.fit()
        val = _where_the_cop_stood(dataset, trainer.val_idx)
        runs[name] = {
            "formulation": formulation,
            "label_temperature": temperature,
            "encoding": encoding,
            "epochs_run": summary["epochs_run"],
            "best_epoch": summary["epoch"],
            "train_s": round(summary["train_s"], 1),
            "validation": _quality(trainer.scores(val), trainer.labels[val]),
        }
        trainers[name] = (trainer, summary)
    return runs, trainers


def _baselines(
    dataset: VOIDataset, labels: np.ndarray, train: np.ndarray, test: np.ndarray
) -> tuple[dict[str, dict], str]:
    """The cheap baselines' figures on the test rows, and the question the constant baseline always asks
    (the one most often best on the training rows)."""
    from planning.learned.scoreboard import constant_scores, most_often_best
    from planning.questions.baselines import most_mass_scores, uncertain_scores
    from sim.environments.episode import Episode
    from sim.environments.settings import EpisodeSettings

    with Episode("fleming", EpisodeSettings(steps=1, scheduler="none", questions="paper")) as env:
        queries = env.queries
        beliefs = dataset.beliefs[test].astype(np.float64)
        constant = most_often_best(labels[train])
        baselines = {
            "constant": constant_scores(len(test), len(queries), constant),
            "most-mass": np.stack([most_mass_scores(b, queries) for b in beliefs]),
            "uncertain": np.stack([uncertain_scores(b, queries) for b in beliefs]),
        }
    board = {name: _quality(scores, labels[test]) for name, scores in baselines.items()}
    return board, queries.texts[constant]


def _decision_ms(checkpoint: TrainedModel, dataset: VOIDataset, test: np.ndarray) -> float:
    """The median time of one decision of the network (every question of one test belief), in ms."""
    from planning.learned.model import CNNVOI

    cnn = CNNVOI(checkpoint)
    maps = dataset.cop_maps
    assert maps is not None
    times = []
    for i in range(min(200, 20 * len(test))):
        k = test[i % len(test)]
        started = time.perf_counter()
        cnn.scores(dataset.beliefs[k], maps[k].astype(np.float32))
        times.append(time.perf_counter() - started)
    return round(1000.0 * float(np.median(times)), 3)


def _data_figures(dataset: VOIDataset, path: Path, trainer: Trainer, test: np.ndarray) -> dict:
    """What the figures were measured on: the dataset file and the seeds of its split."""
    seeds = dataset.episode_seeds()
    return {
        "data": {
            "file": str(path),
            "rows": len(dataset),
            "beliefs_where_the_cop_stood": int(np.count_nonzero(np.asarray(dataset.pose_sample) == 0)),
            "seeds": dataset.metadata["seeds"],
            "schedulers": dataset.metadata["schedulers"],
            "cop_samples": dataset.metadata.get("cop_samples"),
        },
        "split": {
            "test_seeds": sorted(seeds[int(e)] for e in np.unique(dataset.episode[trainer.test_idx])),
            "validation_seeds": sorted(seeds[int(e)] for e in np.unique(dataset.episode[trainer.val_idx])),
            "test_decisions": len(test),
        },
    }


def run(quick: bool = False, data: str | None = None) -> dict:
    import torch

    from planning.learned.data import load_dataset
    from planning.learned.model import save_checkpoint
    from world.files import write_atomic

    if data is None and not quick:
        raise UsageError(
            "benchmark 'decision_cnn' needs --data FILE.npz (python -m sim.dataset --labels decision)"
        )
    path = _quick_data() if data is None else Path(data)
    dataset = load_dataset(path)
    if not dataset.has_decision_labels:
        raise UsageError(f"--data {path} holds no decision labels (python -m sim.dataset --labels decision)")
    torch.set_num_threads(1)
    STUDY.mkdir(parents=True, exist_ok=True)
    runs, trainers = _train_runs(dataset, quick)
    chosen = min(runs, key=lambda n: runs[n]["validation"]["seconds_lost"])
    trainer, summary = trainers[chosen]
    test = _where_the_cop_stood(dataset, trainer.test_idx)
    train = _where_the_cop_stood(dataset, trainer.train_idx)
    labels = trainer.labels
    for name, (other, _) in trainers.items():
        runs[name]["test"] = _quality(other.scores(test), labels[test])
    board, constant_question = _baselines(dataset, labels, train, test)
    model = trainer.model({**summary, "test": runs[chosen]["test"]}, str(path))
    out = STUDY / "chosen.pt"
    write_atomic(out, lambda f: save_checkpoint(f, model))
    return {
        **_data_figures(dataset, path, trainer, test),
        "runs": runs,
        "chosen": chosen,
        "checkpoint": str(out.relative_to(ROOT)),
        "test": runs[chosen]["test"],
        "baselines": board,
        "constant_question": constant_question,
        "decision_ms_median": _decision_ms(model, dataset, test),
    }
