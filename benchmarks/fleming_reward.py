"""The paper's Fleming comparison, like for like: reward learning over the belief and the action map
beside policy learning, on one depth-1 dataset.

Reward learning is the paper's Fleming network: the belief (72 x 136, scaled to its maximum), 10 rows
of padding and the action map (8 x 136, the asked question's node lit) make one 90 x 136 image per
belief and question; the network maps it to 62 classes of VOI. It is given a fair chance: its class
edges, its loss and its capacity are varied (`REWARD_RUNS`), and the run with the best validation
figures (top-1 agreement, then regret) is the one reported. Policy learning (the belief alone to the
best question) is trained on the same split and chosen the same way. Every figure counts each
distinct belief of a split once (the prior that every episode starts from is one decision); the
baselines `constant` (the question most often best on the training episodes), `most-mass` and
`uncertain`, and the shipped depth-1 network, are scored on the same validation and test beliefs.

`python -m benchmarks fleming_reward --data FILE.npz[,FILE2.npz ...] --json`: depth-1 datasets of
`python -m sim.dataset` (several are combined, as `python -m sim.train` combines them) whose seeds
the shipped network was not trained on. Each run's checkpoint and figures are
kept under `build/fleming_reward/`, keyed by the dataset's content, so an interrupted study goes on
where it stopped, and runs may be trained in parallel processes first (`train_one`).
`--quick` makes a tiny dataset and trains one epoch of the paper's reward run and one policy run.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from benchmarks.cnn import data_digest, inference_ms
from world.cli import UsageError

if TYPE_CHECKING:
    from planning.learned.data import VOIDataset

ROOT = Path(__file__).resolve().parent.parent
STUDY = ROOT / "build" / "fleming_reward"
SHIPPED = ROOT / "assets" / "models" / "fleming_depth1.pt"
MAX_EPOCHS, PATIENCE = 10, 3  # the 2-core machine's budget: a reward epoch costs 0.2 s a belief there
QUALITY = ("top1_agreement", "top3_agreement", "within_1pct", "regret", "normalised_regret")


@dataclass(frozen=True)
class Run:
    """One training run's settings beyond the defaults (Adam, learning rate 0.001, batch 32 beliefs)."""

    formulation: str
    encoding: str = "max"
    hidden: int = 64
    class_edges: str = "square"
    reward_loss: str = "nll"
    rank_weight: float = 0.0
    optimiser: str = "adam"

    @property
    def name(self) -> str:
        parts = [self.formulation, self.optimiser, self.encoding, f"h{self.hidden}"]
        if self.formulation == "reward":
            parts += [self.class_edges, self.reward_loss]
        if self.rank_weight > 0.0:
            parts.append(f"rank{self.rank_weight:g}")
        return " ".join(parts)


PAPER = Run("reward")  # the paper's formulation: 62 classes of square edges, their likelihood, grayscale
# reward learning's chance: class edges that share the training labels equally (most depth-1 VOI lies
# below the square edges' first class), with a two-hot target (its mean the VOI) and twice the hidden
# units (the same with 64 units did not finish its training in the time the shared machine left)
REWARD_RUNS = (
    PAPER,
    Run("reward", class_edges="quantile"),
    Run("reward", class_edges="quantile", reward_loss="two-hot", hidden=128),
)
POLICY_RUNS = (Run("policy", encoding="log"),)  # the shipped depth-1 network's settings


def _data_key(files: list[Path]) -> str:
    return "+".join(data_digest(f) for f in files)


def load(files: list[Path]) -> VOIDataset:
    """The dataset of the files, combined."""
    from planning.learned.data import combine, load_dataset

    return combine([load_dataset(f) for f in files], [str(f) for f in files])


def _scored(scores: np.ndarray, exact: np.ndarray) -> dict:
    from planning.learned.scoreboard import choice_quality

    q = choice_quality(scores, exact)
    return {"beliefs": int(q["decisions"]), **{k: round(float(q[k]), 4) for k in QUALITY}}


def train_one(files: list[Path], run: Run, epochs: int | None) -> dict:
    """Train (or read back) one run; its validation and test figures, time and size."""
    import torch

    from planning.learned.model import save_checkpoint
    from planning.learned.training import Trainer, TrainSettings

    key = f"{_data_key(files)}-{run.name.replace(' ', '-')}-e{epochs}"
    figures_file, checkpoint = STUDY / f"{key}.json", STUDY / f"{key}.pt"
    if figures_file.is_file() and checkpoint.is_file():
        return json.loads(figures_file.read_text())
    torch.set_num_threads(1)  # a shared 2-core machine: more threads wait on each other
    dataset = load(files)
    settings = TrainSettings(
        formulation=run.formulation,
        depth=1,
        optimiser=run.optimiser,
        encoding=run.encoding,
        hidden=run.hidden,
        class_edges=run.class_edges,
        reward_loss=run.reward_loss,
        rank_weight=run.rank_weight,
        max_epochs=epochs or MAX_EPOCHS,
        patience=PATIENCE,
    )
    trainer = Trainer(dataset, settings)
    summary = trainer.fit()
    test = trainer.test()
    model = trainer.model({**summary, "test": test}, " ".join(str(f) for f in files))
    STUDY.mkdir(parents=True, exist_ok=True)
    partial = checkpoint.with_suffix(".part")
    with partial.open("wb") as f:
        save_checkpoint(f, model)
    partial.replace(checkpoint)
    figures = {
        "run": run.name,
        "settings": asdict(run),
        "train_beliefs": len(trainer.train_idx),
        "epochs_run": summary["epochs_run"],
        "best_epoch": summary["epoch"],
        "train_s": round(summary["train_s"], 1),
        "validation": _scored(trainer.scores(trainer.val_idx), trainer.labels[trainer.val_idx]),
        "test": _scored(trainer.scores(trainer.test_idx), trainer.labels[trainer.test_idx]),
        "cnn_ms": round(inference_ms(checkpoint, dataset.beliefs[trainer.test_idx]), 3),
        "checkpoint": str(checkpoint.relative_to(ROOT)),
        "checkpoint_mb": round(checkpoint.stat().st_size / 2**20, 2),
    }
    figures_file.write_text(json.dumps(figures))
    return figures


def _rank(figures: dict) -> tuple[float, float]:
    """Chosen on validation: the highest top-1 agreement, then the lowest regret."""
    return (-figures["validation"]["top1_agreement"], figures["validation"]["regret"])


def reference(files: list[Path]) -> dict:
    """The split (its seeds and distinct beliefs), the baselines' and the shipped network's figures on
    the validation and test beliefs of the same split as every run."""
    from planning.learned.model import CNNVOI, load_checkpoint
    from planning.learned.scoreboard import constant_scores, most_often_best
    from planning.learned.training import Trainer, TrainSettings, distinct
    from planning.questions.baselines import most_mass_scores, uncertain_scores
    from sim.environments.settings import EpisodeSettings
    from sim.sweeps.runner import episode

    dataset = load(files)
    trainer = Trainer(dataset, TrainSettings(formulation="policy", depth=1, hidden=1))  # the split only
    queries = episode(
        EpisodeSettings(steps=1, scheduler="none", voi_depth=1, questions="paper"), "fleming"
    ).queries
    labels = trainer.labels
    constant = most_often_best(labels[distinct(dataset, trainer.train_idx)])  # fitted on training only
    seeds = dataset.episode_seeds()
    shipped = CNNVOI(load_checkpoint(SHIPPED)) if SHIPPED.is_file() else None
    shipped_seen = set()
    if shipped is not None:
        meta = shipped.model.metadata
        shipped_seen = {int(s) for k in ("training_seeds", "validation_seeds") for s in meta.get(k, [])}
    out: dict = {"constant_question": list(queries.texts)[constant]}
    for split, idx in (("validation", trainer.val_idx), ("test", trainer.test_idx)):
        beliefs, exact = dataset.beliefs[idx], labels[idx]
        split_seeds = sorted({seeds[int(e)] for e in dataset.episode[idx]})
        board = {
            "constant": _scored(constant_scores(len(idx), exact.shape[1], constant), exact),
            "most-mass": _scored(np.stack([most_mass_scores(b, queries) for b in beliefs]), exact),
            "uncertain": _scored(np.stack([uncertain_scores(b, queries) for b in beliefs]), exact),
        }
        entry = {"seeds": split_seeds, "beliefs": len(idx), "baselines": board}
        if shipped is not None and not shipped_seen & set(split_seeds):
            entry["shipped"] = _scored(shipped.scores(beliefs), exact)
        out[split] = entry
    out["train_seeds"] = sorted({seeds[int(e)] for e in dataset.episode[trainer.train_idx]})
    out["train_beliefs"] = len(trainer.train_idx)
    return out


def _quick_data() -> Path:
    from sim.dataset import main as make_dataset

    out = STUDY / "quick.npz"
    STUDY.mkdir(parents=True, exist_ok=True)
    args = ["--episodes", "8", "--steps", "20", "--depth", "1", "--seed", "5000", "--workers", "1"]
    if make_dataset([*args, "--quiet", "--out", str(out)]) != 0:
        raise RuntimeError("the quick dataset could not be made")
    return out


def run(quick: bool = False, data: str | None = None) -> dict:
    if data is None and not quick:
        raise UsageError("the fleming_reward study needs --data FILE.npz (python -m sim.dataset), or --quick")
    files = [_quick_data()] if quick else [Path(f) for f in (data or "").split(",")]
    dataset = load(files)
    if dataset.metadata["scene"] != "fleming":
        raise UsageError(
            f"the fleming_reward study needs a Fleming dataset, not {dataset.metadata['scene']!r}"
        )
    epochs = 1 if quick else None
    rewards = [train_one(files, r, epochs) for r in (REWARD_RUNS[:1] if quick else REWARD_RUNS)]
    policy = [train_one(files, r, epochs) for r in (POLICY_RUNS[:1] if quick else POLICY_RUNS)]
    best, best_policy = min(rewards, key=_rank), min(policy, key=_rank)
    return {
        "data": [str(f) for f in files],
        "dataset_seeds": dataset.metadata["seeds"],
        "beliefs": len(dataset),
        "split": reference(files),
        "reward_runs": rewards,
        "policy_runs": policy,
        "best_on_validation": {"reward": best["run"], "policy": best_policy["run"]},
        "best_reward": best,
        "best_policy": best_policy,
        "paper_top1": 0.9133,
    }
