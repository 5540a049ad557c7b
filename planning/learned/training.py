"""Supervised training of the deep VOI estimator on exact VOI, and how well a scorer picks questions."""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch.nn import functional as F

from planning.learned.data import VOIDataset
from planning.learned.encoding import ENCODINGS, input_images, quantile_edges, two_hot, voi_classes
from planning.learned.model import TrainedModel
from planning.learned.network import BELIEF_ONLY, FORMULATIONS, LABELS, NetConfig, VOINet, trunk_for
from planning.learned.scoreboard import belief_key, choice_quality, first_of_each

OPTIMISERS = ("sgd", "adam")
CLASS_EDGES = ("square", "quantile")  # reward: top (k / n)^2 (the default), or the training labels' quantiles
REWARD_LOSSES = (
    "nll",
    "two-hot",
)  # reward: the paper's class likelihood, or a two-hot target (its mean the VOI)


MAX_HIDDEN = 4096  # units a hidden layer: the paper's networks use 64-128; more is a typo, not a model
MAX_EPOCHS = 10_000  # the default is 30 and early stopping ends most runs within 20: more is a typo


class TrainingDiverged(ValueError):
    """Training met a loss or a weight that is not a finite number: it stops there, and no model of
    it is kept (a network of NaN weights would be refused by every reader)."""


@dataclass(frozen=True)
class TrainSettings:
    """How one model is trained. The paper's baseline is SGD with learning rate 0.01 and batch 10; a
    batch here is of beliefs, each with all its questions for the reward and regression formulations.
    Adam (learning rate 0.001, batch 32) is the better optimiser where it wins on validation."""

    formulation: str = "regression"
    depth: int | None = None  # the label depth: 1 or the dataset's depth (None: the dataset's)
    optimiser: str = "adam"
    learning_rate: float | None = None  # None: 0.01 for SGD, 0.001 for Adam
    batch_size: int | None = None  # None: 10 for SGD (the paper's), 32 for Adam
    max_epochs: int = 30
    patience: int = 4  # epochs without a better validation regret before stopping
    validation: float = 0.15  # share of the episodes held out for validation and early stopping
    test: float = 0.15  # share held out for the final figures, never seen in training or validation
    fraction: float = 1.0  # share of the training and validation episodes used (the data-size study)
    hidden: int = 64
    encoding: str = "max"  # how a belief becomes an image (planning.learned.network.ENCODINGS)
    rank_weight: float = 0.0  # weight of the listwise ranking term (reward, regression and vector)
    rank_temperature: float = 0.02  # its softmax temperature, in units of depth ln 2
    label_temperature: float = 0.0  # policy: 0 for the best question as the label, else softmax(VOI / t)
    voi_top: float | None = None  # reward: the top class edge in nats (None: depth ln 2)
    labels: str = "entropy"  # "decision": the dataset's decision VOI, with the cop map as input
    class_edges: str = "square"  # reward: CLASS_EDGES
    reward_loss: str = "nll"  # reward: REWARD_LOSSES
    seed: int = 0

    def __post_init__(self) -> None:
        if self.formulation not in FORMULATIONS:
            raise ValueError(f"unknown formulation {self.formulation!r}; known: {', '.join(FORMULATIONS)}")
        if self.encoding not in ENCODINGS:
            raise ValueError(f"unknown encoding {self.encoding!r}; known: {', '.join(ENCODINGS)}")
        if self.optimiser not in OPTIMISERS:
            raise ValueError(f"unknown optimiser {self.optimiser!r}; known: {', '.join(OPTIMISERS)}")
        if self.class_edges not in CLASS_EDGES:
            raise ValueError(f"unknown class edges {self.class_edges!r}; known: {', '.join(CLASS_EDGES)}")
        if self.reward_loss not in REWARD_LOSSES:
            raise ValueError(f"unknown reward loss {self.reward_loss!r}; known: {', '.join(REWARD_LOSSES)}")
        if self.class_edges == "quantile" and self.voi_top is not None:
            raise ValueError("quantile class edges take no top edge (voi_top)")
        if not self.rank_weight >= 0.0 or not self.rank_temperature > 0.0:
            raise ValueError("the ranking weight must be non-negative and its temperature positive")
        if self.learning_rate is not None and not (
            math.isfinite(self.learning_rate) and self.learning_rate > 0
        ):
            raise ValueError(f"learning rate must be a positive number, got {self.learning_rate}")
        if self.voi_top is not None and not (math.isfinite(self.voi_top) and self.voi_top > 0.0):
            raise ValueError(f"the top VOI class edge must be a positive number of nats, got {self.voi_top}")
        if not (math.isfinite(self.rank_weight) and math.isfinite(self.label_temperature)):
            raise ValueError("the ranking weight and the label temperature must be finite numbers")
        if self.max_epochs > MAX_EPOCHS or self.patience > MAX_EPOCHS:
            raise ValueError(
                f"epochs and patience must be at most {MAX_EPOCHS:,} (early stopping ends most runs "
                f"within 20 epochs), got {self.max_epochs} and {self.patience}"
            )
        if (
            (self.batch_size is not None and self.batch_size < 1)
            or self.max_epochs < 1
            or self.patience < 1
            or self.hidden < 1
        ):
            raise ValueError("batch, epochs, patience and hidden size must be positive")
        if not (0.0 < self.validation and 0.0 <= self.test and self.validation + self.test < 1.0):
            raise ValueError("validation and test shares must be positive and leave episodes to train on")
        if not 0.0 < self.fraction <= 1.0:
            raise ValueError(f"fraction must lie in (0, 1], got {self.fraction}")
        if self.labels not in LABELS:
            raise ValueError(f"unknown labels {self.labels!r}; known: {', '.join(LABELS)}")
        if self.labels == "decision" and self.formulation not in BELIEF_ONLY:
            raise ValueError(f"decision labels train a belief-only formulation ({', '.join(BELIEF_ONLY)})")
        if self.hidden > MAX_HIDDEN:
            raise ValueError(f"hidden size must be at most {MAX_HIDDEN} units a layer, got {self.hidden}")

    @property
    def batch(self) -> int:
        if self.batch_size is not None:
            return self.batch_size
        return 10 if self.optimiser == "sgd" else 32

    @property
    def lr(self) -> float:
        if self.learning_rate is not None:
            return self.learning_rate
        return 0.01 if self.optimiser == "sgd" else 0.001


def distinct(dataset: VOIDataset, idx: np.ndarray) -> np.ndarray:
    """The first of each distinct belief among `idx`: a belief seen in several episodes (the prior
    every episode starts from, and the beliefs after it while the episodes agree) is one decision."""
    return idx[first_of_each([belief_key(dataset.beliefs[i]) for i in idx])]


def split_episodes(dataset: VOIDataset, settings: TrainSettings) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Belief indices of the training, validation and test splits: whole episodes drawn with the seed.
    The test split does not depend on `fraction`; the other two keep their first `fraction` of episodes.
    Validation and test hold each distinct belief once (`distinct`); training holds every belief."""
    episodes = np.unique(dataset.episode)
    order = np.random.default_rng([settings.seed, 1]).permutation(episodes)
    n_test = round(settings.test * len(episodes))
    n_val = max(1, round(settings.validation * len(episodes)))
    if n_test + n_val >= len(episodes):
        raise ValueError(f"{len(episodes)} episodes are too few for training, validation and test splits")
    test, val, train = order[:n_test], order[n_test : n_test + n_val], order[n_test + n_val :]
    val = val[: max(1, round(settings.fraction * len(val)))]
    train = train[: max(1, round(settings.fraction * len(train)))]
    train_idx, val_idx, test_idx = (np.flatnonzero(np.isin(dataset.episode, p)) for p in (train, val, test))
    return train_idx, distinct(dataset, val_idx), distinct(dataset, test_idx)


class Trainer:
    """Trains one network on a dataset with early stopping on the validation regret."""

    def __init__(
        self, dataset: VOIDataset, settings: TrainSettings, init: TrainedModel | None = None
    ) -> None:
        """`init`: a checkpoint of the same network (shape, formulation, questions) whose weights
        training starts from (fine-tuning) instead of seeded random ones."""
        depth = settings.depth or dataset.depth
        if depth not in {1, dataset.depth}:
            raise ValueError(f"the dataset holds VOI labels of depth 1 and {dataset.depth}, not {depth}")
        self.dataset, self.settings, self.depth = dataset, settings, depth
        decision = settings.labels == "decision"
        if decision and not dataset.has_decision_labels:
            raise ValueError("the dataset holds no decision labels (sim.dataset --labels decision)")
        if decision:
            self.labels = np.asarray(dataset.voi_decision, dtype=np.float64)
        else:
            self.labels = (dataset.voi_myopic if depth == 1 else dataset.voi_deep).astype(np.float64)
        cop_maps = dataset.cop_maps if decision else None
        self.images = torch.from_numpy(input_images(dataset.beliefs, settings.encoding, cop_maps))
        self.train_idx, self.val_idx, self.test_idx = split_episodes(dataset, settings)
        if settings.formulation == "policy":  # a belief with no informative question teaches no choice
            self.train_idx = self.train_idx[self.labels[self.train_idx].max(axis=1) > 0.0]
        grid_shape = tuple(dataset.metadata["grid_shape"])
        conv1, conv2 = trunk_for(grid_shape)  # type: ignore[arg-type]
        edges = None
        if settings.formulation == "reward" and settings.class_edges == "quantile":
            edges = tuple(float(e) for e in quantile_edges(self.labels[self.train_idx]))
        config = NetConfig(
            formulation=settings.formulation,
            grid_shape=grid_shape,  # type: ignore[arg-type]
            n_questions=len(dataset.metadata["questions"]),
            depth=depth,
            hidden=settings.hidden,
            encoding=settings.encoding,
            conv1=conv1,
            conv2=conv2,
            action_map="nodes" if dataset.question_maps is None else "sensor",  # the dataset's sensor maps
            voi_top=settings.voi_top,
            cop_map=decision,
            labels=settings.labels,
            class_edges=edges,
        )
        with torch.random.fork_rng(devices=[]):  # seeded initial weights, the global generator untouched
            torch.manual_seed(settings.seed)
            self.net = VOINet(config, dataset.question_maps)
        self.init = init
        if init is not None:
            self._start_from(init)
        params = self.net.parameters()
        self.optimiser = (
            torch.optim.SGD(params, lr=settings.lr)
            if settings.optimiser == "sgd"
            else torch.optim.Adam(params, lr=settings.lr)
        )
        self.rng = np.random.default_rng([settings.seed, 2])
        self.history: list[dict[str, float]] = []

    def _start_from(self, init: TrainedModel) -> None:
        """Copy `init`'s weights into the new network; ModelError (its scene, grid, questions or depth)
        or ValueError (its shape or settings), one line each, unless it is the same one."""
        config = self.net.config
        questions = tuple(self.dataset.metadata["questions"])
        init.check_fits(self.dataset.metadata["scene"], config.grid_shape, questions, self.depth)
        path = init.metadata.get("path", "the checkpoint")
        mine, theirs = (json.loads(json.dumps(asdict(c))) for c in (config, init.config))
        differ = [k for k in mine if mine[k] != theirs.get(k)]
        if differ:
            k = differ[0]
            theirs_k, mine_k = theirs.get(k), mine[k]
            raise ValueError(f"--init {path} is another network: its {k} is {theirs_k!r}, not {mine_k!r}")
        self.net.load_state_dict(init.net.state_dict())

    def loss(self, idx: np.ndarray) -> torch.Tensor:
        out = self.net(self.images[idx])
        labels = self.labels[idx]
        formulation = self.settings.formulation
        if formulation == "policy":
            t = self.settings.label_temperature
            if t > 0.0:  # soft labels: near-ties share the probability
                scaled = torch.from_numpy((labels / (self.net.config.voi_scale * t)).astype(np.float32))
                return F.cross_entropy(out, torch.softmax(scaled, -1))
            return F.cross_entropy(out, torch.from_numpy(labels.argmax(axis=1)))
        target = torch.from_numpy((labels / self.net.config.voi_scale).astype(np.float32))
        if formulation == "reward":
            edges = self.net.config.edges()
            if self.settings.reward_loss == "two-hot":
                soft = torch.from_numpy(two_hot(labels, edges).astype(np.float32))
                loss = F.cross_entropy(out.flatten(0, 1), soft.flatten(0, 1))
            else:
                classes = torch.from_numpy(voi_classes(labels, self.depth, edges=edges).astype(np.int64))
                loss = F.cross_entropy(out.flatten(0, 1), classes.flatten())
            predicted = self.net.voi(out) / self.net.config.voi_scale
        else:
            predicted = out.squeeze(-1) if formulation == "regression" else out
            loss = F.mse_loss(predicted, target)
        if self.settings.rank_weight > 0.0:  # listwise: the softmax of the predictions against the truth's
            t = self.settings.rank_temperature
            loss = loss + self.settings.rank_weight * F.cross_entropy(
                predicted / t, torch.softmax(target / t, -1)
            )
        return loss

    def train_epoch(self) -> float:
        """One pass over the training split; TrainingDiverged at the first batch whose loss, or whose
        step's weights, are not finite numbers."""
        self.net.train()
        order = self.rng.permutation(self.train_idx)
        total = 0.0
        epoch = len(self.history) + 1
        for batch, start in enumerate(range(0, len(order), self.settings.batch), start=1):
            idx = np.sort(order[start : start + self.settings.batch])
            self.optimiser.zero_grad(set_to_none=True)
            loss = self.loss(idx)
            value = float(loss.detach())
            if not math.isfinite(value):
                raise TrainingDiverged(self._diverged(epoch, f"batch {batch}", f"the loss is {value}"))
            loss.backward()
            self.optimiser.step()
            broken = next((n for n, w in self.net.named_parameters() if not torch.isfinite(w).all()), None)
            if broken is not None:
                raise TrainingDiverged(
                    self._diverged(epoch, f"batch {batch}", f"weights {broken} not finite")
                )
            total += value * len(idx)
        return total / len(order)

    def _diverged(self, epoch: int, where: str, what: str) -> str:
        return (
            f"training diverged at epoch {epoch}, {where}: {what} (learning rate "
            f"{self.settings.lr:g}; a smaller one may converge); no model was kept"
        )

    def scores(self, idx: np.ndarray, batch: int = 64) -> np.ndarray:
        """The network's scores (VOI or policy probabilities) of every question for beliefs `idx`."""
        self.net.eval()
        out = []
        with torch.inference_mode():
            for start in range(0, len(idx), batch):
                out.append(self.net.scores(self.net(self.images[idx[start : start + batch]])))
        return torch.cat(out).double().numpy()

    def validate(self, idx: np.ndarray | None = None) -> dict[str, float]:
        """Loss and choice quality on beliefs `idx` (default: the validation split)."""
        idx = self.val_idx if idx is None else idx
        with torch.inference_mode():
            losses = [float(self.loss(idx[s : s + 64])) for s in range(0, len(idx), 64)]
        quality = choice_quality(self.scores(idx), self.labels[idx])
        return {"loss": float(np.mean(losses)), **{k: float(v) for k, v in quality.items()}}

    def test(self) -> dict[str, float]:
        """The trained network on the test split (empty dict without one)."""
        return self.validate(self.test_idx) if len(self.test_idx) else {}

    def fit(self, on_epoch: Callable[[dict[str, float]], None] | None = None) -> dict[str, float]:
        """Train until the validation regret has not improved for `patience` epochs; the best state stays.
        Deterministic algorithms are on meanwhile: without them, two CPU threads' gradient sums
        differ in their last bits from run to run."""
        previous = torch.are_deterministic_algorithms_enabled()
        torch.use_deterministic_algorithms(True)
        try:
            return self._fit(on_epoch)
        finally:
            torch.use_deterministic_algorithms(previous)

    def _fit(self, on_epoch: Callable[[dict[str, float]], None] | None) -> dict[str, float]:
        # entropy VOI: the mean relative regret; decision VOI: the seconds a pick loses on average,
        # since the relative regret of a belief on which every question saves a millisecond would
        # weigh as much as one on which the right question saves ten seconds
        key = "mean_loss" if self.settings.labels == "decision" else "regret"
        best: dict[str, float] | None = None
        best_state: dict[str, torch.Tensor] = {}
        started = time.perf_counter()
        for epoch in range(1, self.settings.max_epochs + 1):
            train_loss = self.train_epoch()
            record = {"epoch": epoch, "train_loss": train_loss, **self.validate()}
            if not math.isfinite(record["loss"]):
                raise TrainingDiverged(self._diverged(epoch, "validation", f"the loss is {record['loss']}"))
            self.history.append(record)
            if best is None or (record[key], record["loss"]) < (best[key], best["loss"]):
                best = record
                best_state = {k: v.detach().clone() for k, v in self.net.state_dict().items()}
            if on_epoch is not None:
                on_epoch(record)
            if epoch - int(best["epoch"]) >= self.settings.patience:
                break
        assert best is not None
        self.net.load_state_dict(best_state)
        self.net.eval()
        return {**best, "epochs_run": len(self.history), "train_s": time.perf_counter() - started}

    def model(self, summary: dict, data_file: str) -> TrainedModel:
        """The trained network with the metadata a checkpoint carries."""
        m = self.dataset.metadata
        seeds = self.dataset.episode_seeds()
        train_seeds = sorted(seeds[int(e)] for e in np.unique(self.dataset.episode[self.train_idx]))
        val_seeds = sorted(seeds[int(e)] for e in np.unique(self.dataset.episode[self.val_idx]))
        test_seeds = sorted(seeds[int(e)] for e in np.unique(self.dataset.episode[self.test_idx]))
        metadata = {
            "scene": m["scene"],
            "labels": self.settings.labels,
            "questions": list(m["questions"]),
            "question_period": m["question_period"],
            "data": {"files": data_file, "beliefs": len(self.dataset), "seeds": m["seeds"]},
            "training_seeds": train_seeds,
            "validation_seeds": val_seeds,
            "test_seeds": test_seeds,
            "settings": asdict(self.settings),
            "init": None if self.init is None else self.init.metadata.get("path"),
            "validation": summary,
            "history": self.history,
            "torch": torch.__version__,
        }
        return TrainedModel(self.net, metadata)
