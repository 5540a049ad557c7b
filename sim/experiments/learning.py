"""Stage 2, policy and reward learning: the CNN trained on half of the episodes (early stopping on a
quarter) at each fraction of the data, its best-camera accuracy on the last quarter and its confusions."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.experiments.data import DATA_FILE
from sim.experiments.design import (
    FRACTIONS,
    HIDDEN,
    LABEL_TEMPERATURE,
    SPLIT_SEED,
    TEST,
    VALIDATION,
    VOI_TOP,
)
from sim.experiments.study import Study
from world.files import write_atomic


@dataclass(frozen=True)
class TrainJob:
    data: str
    formulation: str
    fraction: float
    max_epochs: int
    patience: int
    checkpoint: str | None  # where the model goes (the whole data's models only)


def train_model(job: TrainJob) -> dict:
    """Train one network on half of the episodes (early stopping on a quarter) and score it on the last
    quarter, with one torch thread: on a busy 2-core machine more threads wait on each other."""
    import torch

    from planning.learned.data import load_dataset
    from planning.learned.model import save_checkpoint
    from planning.learned.training import Trainer, TrainSettings

    torch.set_num_threads(1)
    data = load_dataset(job.data)
    settings = TrainSettings(
        formulation=job.formulation,
        optimiser="adam",
        validation=VALIDATION,
        test=TEST,
        fraction=job.fraction,
        max_epochs=job.max_epochs,
        patience=job.patience,
        hidden=HIDDEN,
        label_temperature=LABEL_TEMPERATURE if job.formulation == "policy" else 0.0,
        voi_top=VOI_TOP if job.formulation == "reward" else None,
        seed=SPLIT_SEED,
    )
    trainer = Trainer(data, settings)
    fitted = trainer.fit()
    test = trainer.test()
    summary = {
        "accuracy": test["top1_agreement"],
        "within_1pct": test["within_1pct"],
        "regret": test["regret"],
        "training_beliefs": len(trainer.train_idx),
        "epochs": fitted["epochs_run"],
    }
    if job.checkpoint is not None:
        model = trainer.model(fitted, Path(job.data).name)
        write_atomic(Path(job.checkpoint), functools.partial(save_checkpoint, model=model))
    scores = trainer.scores(trainer.test_idx)
    details = {
        "decisions": int(test["decisions"]),
        "accuracy": test["top1_agreement"],
        "top3": test["top3_agreement"],
        "within_1pct": test["within_1pct"],
        "regret": test["regret"],
        "confusions": confusions(scores, trainer.labels[trainer.test_idx]),
        "split_beliefs": {"train": len(trainer.train_idx), "validation": len(trainer.val_idx),
                          "test": len(trainer.test_idx)},
    }  # fmt: skip
    return {"summary": summary, "test": details}


def confusions(scores: np.ndarray, exact: np.ndarray) -> dict[str, object]:
    """Where the picks go wrong: counts of (best camera, picked camera) pairs over the wrong picks
    (cameras numbered from 1), and the share of them between cameras 5 and 6."""
    from planning.learned.scoreboard import TIE_TOLERANCE

    best = exact.max(axis=1)
    pick = scores.argmax(axis=1)
    wrong = exact[np.arange(len(exact)), pick] < best - TIE_TOLERANCE * np.abs(best)
    pairs: dict[str, int] = {}
    for truth, picked in zip(exact[wrong].argmax(axis=1), pick[wrong], strict=True):
        key = f"{truth + 1}->{picked + 1}"
        pairs[key] = pairs.get(key, 0) + 1
    between = sum(n for k, n in pairs.items() if set(k.split("->")) == {"5", "6"})
    errors = int(wrong.sum())
    return {
        "errors": errors,
        "pairs": dict(sorted(pairs.items(), key=lambda kv: -kv[1])),
        "share_5_6": between / errors if errors else 0.0,
    }


def _checkpoint(study: Study, formulation: str, fraction: float) -> str | None:
    """Where the network trained on the whole data goes (the closed loop runs it); None for the others."""
    return str(study.work / f"gridworld_{formulation}.pt") if fraction == 1.0 else None


def learning(study: Study) -> dict:
    """Policy and reward learning at every data fraction, one training per worker process."""
    data_file, s = str(study.work / DATA_FILE), study.sizes
    jobs = [
        TrainJob(
            data_file,
            formulation,
            fraction,
            s.max_epochs,
            s.patience,
            _checkpoint(study, formulation, fraction),
        )
        for formulation in ("policy", "reward")
        for fraction in FRACTIONS
    ]
    trained = study.sweep(train_model, jobs, "training", log=False)
    results: dict = {"degradation": {"policy": {}, "reward": {}}}
    for job, row in zip(jobs, trained, strict=True):
        results["degradation"][job.formulation][str(job.fraction)] = row["summary"]
        study.log(f"{job.formulation} {job.fraction}: held-out accuracy {row['summary']['accuracy']:.3f}")
        if job.fraction == 1.0:
            results[f"{job.formulation}_accuracy"] = row["summary"]["accuracy"]
            results[f"{job.formulation}_test"] = row["test"]
    return results
